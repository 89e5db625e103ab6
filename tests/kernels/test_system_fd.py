"""Whole-system tangent: the assembled K (ck=1) and C (cc=1) against finite differences of
the residual, for a state where every mechanism is active (latch engaged and damping,
spring, controller, drive, thermal, tip load) and for both joint kinds."""
import math

import numpy as np
import pytest

from tisolar.sim.engine import get_engine
from tisolar import preset


def _perturbed_state(eng, rng, n_active, latch_side):
    st, nq = eng.state, eng.dims.q_count
    eng.integrator.initialize()
    q = st.q.to_numpy()
    v = st.v.to_numpy()
    lam = st.lam.to_numpy()
    for i in range(n_active):
        q[i] += 1e-3 * rng.standard_normal(nq)
        # rotate the root slope so that φ sits inside the latch's damping ramp
        q[i, 2] = 0.01
        ang = q[i, 2] + latch_side * (0.5 + 0.05) * math.pi / 180   # φ − π/2 = ±0.55°
        q[i, 5], q[i, 6] = math.cos(ang), math.sin(ang)
        v[i] = 1e-2 * rng.standard_normal(nq)
        v[i, [2, 5, 6]] *= 1e-2   # slow hinge rate: the stop force dominates its damping
        lam[i] = rng.standard_normal(3)
    st.q.from_numpy(q)
    st.v.from_numpy(v)
    st.lam.from_numpy(lam)
    return q, v


def _residual(eng, t):
    # cm = cc = ck = 0 keeps only the right-hand side: rhs = −r(q, v)
    _, rhs = eng.statics.assemble_all(t, 0.0, 0.0, 0.0, 1.0)
    return -rhs


@pytest.mark.parametrize("latch_side", [+1, -1])
def test_system_tangents_match_finite_differences(rng, latch_side):
    base = {"thermal.load": "prescribed", "drive.enabled": True, "tip_load.force_y": 3.0}
    params = [preset("IJ-T-M", base), preset("I", {**base})]
    eng = get_engine(params)
    q, v = _perturbed_state(eng, rng, len(params), latch_side)
    t = 12.0 if latch_side > 0 else 0.5   # thermal active / drive ramping
    eng.state.t.from_numpy(np.full(eng.dims.instance_count, t))
    out = eng.integrator.record()
    from tisolar.sim.dims import OUTPUT_NAMES
    phi = out[0, OUTPUT_NAMES.index("deploy_angle")]
    assert 0.5 < abs(math.degrees(phi) - 90) < 0.6          # inside the damping ramp
    assert out[0, OUTPUT_NAMES.index("latch_torque")] * latch_side < 0
    mat_k, _ = eng.statics.assemble_all(t, 0.0, 0.0, 1.0, 1.0)
    mat_c, _ = eng.statics.assemble_all(t, 0.0, 1.0, 0.0, 1.0)
    nq = eng.dims.q_count
    h = 1e-7
    for which, field, mat, cols in (("q", eng.state.q, mat_k, range(nq)),
                                    ("v", eng.state.v, mat_c, range(nq))):
        x = (q if which == "q" else v).copy()
        fd = np.zeros((len(params), eng.dims.system_size, nq))
        for j in cols:
            xp, xm = x.copy(), x.copy()
            xp[:, j] += h
            xm[:, j] -= h
            field.from_numpy(xp)
            rp = _residual(eng, t)
            field.from_numpy(xm)
            rm = _residual(eng, t)
            fd[:, :, j] = (rp - rm) / (2 * h)
        field.from_numpy(x)
        # constraint rows hold Φ_q whatever the factors, so for C compare dynamic rows only
        rows = slice(None) if which == "q" else slice(0, nq)
        for i in range(len(params)):
            a = mat[i][rows, :nq]
            scale = np.max(np.abs(a[:nq]))
            err = np.max(np.abs(fd[i][rows] - a))
            assert err <= 2e-6 * scale, (which, i, err, scale, np.unravel_index(np.argmax(np.abs(fd[i][rows] - a)), a.shape))


def test_constraint_columns_are_jacobian_transpose(rng):
    params = [preset("III"), preset("I")]
    eng = get_engine(params)
    _perturbed_state(eng, rng, 2, +1)
    mat, _ = eng.statics.assemble_all(0.0, 0.0, 0.0, 1.0, 1.0)
    nq = eng.dims.q_count
    for i, kind in enumerate(("ideal", "fixed")):
        rows = mat[i][nq:, :nq]
        cols = mat[i][:nq, nq:]
        n_used = 2 if kind == "ideal" else 3
        assert np.array_equal(rows[:n_used], cols[:, :n_used].T)
        if kind == "ideal":   # the unused row is an identity row
            assert mat[i][nq + 2, nq + 2] == 1.0 and not np.any(rows[2])


@pytest.mark.parametrize("worn", [False, True])
@pytest.mark.parametrize("slip", [0.0, 5e-4, 5e-3])   # stick, friction ramp of eq (58), sliding
def test_clearance_contact_tangent(rng, slip, worn):
    p = preset("CJ-T-M")
    eng = get_engine([p])
    ig, st = eng.integrator, eng.state
    ig.initialize()
    ang = 1.1
    depth = 0.0
    if worn:   # the pin on the flank of a 20 µm groove centred 0.1 rad away (body frame = world at θ = 0)
        bins = eng.dims.wear_bin_count
        ph = -math.pi + (np.arange(bins) + 0.5) * 2 * math.pi / bins - (ang + 0.1)
        prof = 20e-6 * np.exp(-0.5 * (ph / 0.15) ** 2)
        eng.model.load_sleeve_wear(prof[None])
        depth = 20e-6 * math.exp(-0.5 * (0.1 / 0.15) ** 2)
        # a contact in progress (δ̇⁻ fixed): the LN damping enters the rate tangent too
        st.contact_on.from_numpy(np.ones(eng.dims.instance_count, np.int32))
        st.contact_vel0.from_numpy(np.full(eng.dims.instance_count, 0.01))
    q = st.q.to_numpy()
    v = st.v.to_numpy()
    nq = eng.dims.q_count
    pen = 1e-5                                     # 10 µm into the sleeve wall
    shift = (p.joint.clearance + depth + pen) * np.array([math.cos(ang), math.sin(ang)])
    for k in range((nq - 3) // 4):
        q[0, 3 + 4 * k: 5 + 4 * k] += shift
    v[0, :] = 1e-3 * rng.standard_normal(nq)
    # a tangential slip of the pin along the wall, plus an approach velocity
    tang = np.array([-math.sin(ang), math.cos(ang)])
    v[0, 3:5] += slip * tang + 2e-3 * np.array([math.cos(ang), math.sin(ang)])
    st.q.from_numpy(q)
    st.v.from_numpy(v)
    mat_k, _ = eng.statics.assemble_all(0.5, 0.0, 0.0, 1.0, 1.0)
    mat_c, _ = eng.statics.assemble_all(0.5, 0.0, 1.0, 0.0, 1.0)
    h = 1e-10   # ≪ the 10 µm penetration: truncation (h/δ)² ~ 1e-10
    for field, x, mat in ((st.q, q, mat_k), (st.v, v, mat_c)):
        fd = np.zeros((nq, 7))
        for j in range(7):
            xp, xm = x.copy(), x.copy()
            xp[0, j] += h
            xm[0, j] -= h
            field.from_numpy(xp)
            rp = _residual(eng, 0.5)[0, :nq]
            field.from_numpy(xm)
            rm = _residual(eng, 0.5)[0, :nq]
            fd[:, j] = (rp - rm) / (2 * h)
        field.from_numpy(x)
        block = mat[0][:7, :7]
        scale = np.max(np.abs(block))
        if field is st.q:
            assert scale > 1e7                      # the contact stiffness is really engaged
        assert np.max(np.abs(fd[:7] - block)) <= 1e-5 * scale, (np.max(np.abs(fd[:7] - block)), scale)


def test_chain_rule_contact_tangent_matches_in_kernel_differences(rng):
    """The unworn sleeve's chain-rule tangent against the central differences the kernel
    takes for a worn one: the same instance flagged worn with a zero profile (the same
    force through the worn code path), 40 random states over penetration 0.1–10 µm, stick,
    ramp and sliding, with and without a recorded contact (δ̇⁻ fixed or moving with δ̇)."""
    p = preset("CJ-T-M")
    eng = get_engine([p, p])
    st = eng.state
    eng.integrator.initialize()
    nq = eng.dims.q_count
    eng.model.load_sleeve_wear(np.zeros((2, eng.dims.wear_bin_count)))
    worn = np.zeros(eng.dims.instance_count, np.int32)
    worn[1] = 1
    eng.model.sleeve_worn.from_numpy(worn)
    q0 = st.q.to_numpy()
    hx, hy = p.body.hinge_x, p.body.hinge_y
    worst = {"K": 0.0, "C": 0.0}
    for trial in range(40):
        ang = rng.uniform(-math.pi, math.pi)
        slip = (0.0, 5e-4, 2e-3, 5e-3)[trial % 4]
        st.contact_on.from_numpy(np.full(eng.dims.instance_count, trial % 2, np.int32))
        st.contact_vel0.from_numpy(np.full(eng.dims.instance_count, 0.01))
        q = np.repeat(q0[:1] + 1e-3 * rng.standard_normal(nq), eng.dims.instance_count, axis=0)
        q[:, 2] += 0.3 * rng.standard_normal()
        c, s = math.cos(q[0, 2]), math.sin(q[0, 2])
        centre = np.array([q[0, 0] + c * hx - s * hy, q[0, 1] + s * hx + c * hy])
        normal = np.array([math.cos(ang), math.sin(ang)])
        q[:, 3:5] = centre + (p.joint.clearance + 10 ** rng.uniform(-7, -5)) * normal
        v = np.repeat(1e-3 * rng.standard_normal((1, nq)), eng.dims.instance_count, axis=0)
        v[:, 3:5] += slip * np.array([-normal[1], normal[0]]) + rng.uniform(-5e-3, 5e-3) * normal
        st.q.from_numpy(q)
        st.v.from_numpy(v)
        for name, (cc, ck) in (("K", (0.0, 1.0)), ("C", (1.0, 0.0))):
            mat, _ = eng.statics.assemble_all(0.5, 0.0, cc, ck, 1.0)
            chain, diff = mat[0][:7, :7], mat[1][:7, :7]
            worst[name] = max(worst[name], np.max(np.abs(chain - diff)) / np.max(np.abs(diff)))
    # the differences' own error: truncation and round-off of steps 1e-9·max(1, |x|)
    assert worst["K"] <= 2e-6 and worst["C"] <= 1e-7, worst
