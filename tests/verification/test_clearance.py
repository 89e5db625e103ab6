"""Clearance joint: validation records, adaptive stepping across a clearance sweep, outputs."""
import numpy as np
import pytest

from tisolar import ParamError, preset, simulate
from tisolar.validation.contact_cases import CONTACT_CASES


@pytest.mark.parametrize("case", ["ln_restitution", "archard_constant_load", "pin_static_penetration",
                                  "clearance_zero_limit"])
def test_clearance_record(case):
    for r in CONTACT_CASES[case]({}):
        assert r.passed, (r.name, r.value, r.reference, r.rel_error, r.tolerance)


def test_64_clearances_adapt_their_own_steps():
    radii = 0.01 + np.linspace(0.05e-3, 1.0e-3, 64)        # clearances 0.05 … 1 mm
    params = [preset("CJ-M", {"joint.sleeve_radius": r}) for r in radii]
    res = simulate(params, t_end=3.0, output_dt=0.05)
    s = res.summary
    assert set(s["status"]) <= {"finished", "failed"}
    assert (s.loc[s["status"] == "failed", "fail_reason"] != "none").all()
    assert (s["status"] == "finished").mean() > 0.9
    # adaptivity: the instances take different numbers of steps, at least the 3000 of dt_max
    assert s["steps"].nunique() > 32 and s["steps"].min() >= 3000
    assert (s["impacts"] > 0).all() and (s["max_wear_depth"] > 0).all()
    # the profile is there for every instance, and its peak angle is reported
    assert res.wear_profiles.groupby("instance").size().eq(360).all()
    assert s["wear_peak_angle_deg"].notna().all()


def test_adaptive_steps_on_the_ladder_repeat_and_reuse_the_factors():
    # the controller's proposals are rounded down to dt·2^-k (integrator.step_ratio = 2): the
    # steps repeat, a repeated step reuses the factorised matrix, and a rounded-down step is
    # rejected less often; step_ratio = 1 is the continuous controller
    from tisolar.sim.engine import get_engine
    members = [preset("CJ-M", {"joint.friction_coefficient": 0.15 * (1 + 1e-6 * k)}) for k in range(4)]
    ladder = members + [p.replace({"integrator.step_ratio": 1.0}) for p in members]
    eng = get_engine(ladder)
    ig, st = eng.integrator, eng.state
    ig.initialize()
    rungs = []
    for t in np.arange(0.05, 1.5, 0.05):
        ig.advance(float(t))
        rungs.append(np.log2(1e-3 / st.dt.to_numpy()[:8]))
    rungs = np.array(rungs)
    assert np.allclose(rungs[:, :4], np.round(rungs[:, :4]), rtol=0, atol=1e-9)     # on the ladder
    assert rungs[:, :4].max() >= 2                                                  # and it moves on it
    assert not np.allclose(rungs[:, 4:], np.round(rungs[:, 4:]), rtol=0, atol=1e-6)  # continuous
    facts = st.jac_count.to_numpy()[:8].reshape(2, 4).sum(axis=1)
    rejected = st.reject_count.to_numpy()[:8].reshape(2, 4).sum(axis=1)
    assert facts[0] < 0.6 * facts[1] and rejected[0] < 0.7 * rejected[1], (facts, rejected)


def test_output_schedule_does_not_change_the_integration():
    a = simulate(preset("CJ-M"), t_end=1.0, output_dt=0.01).summary
    b = simulate(preset("CJ-M"), t_end=1.0, output_dt=0.1).summary
    for col in ("steps", "rejected_steps", "max_abs_contact_force", "max_wear_depth", "final_body_theta"):
        assert a.loc[0, col] == b.loc[0, col], col


def test_clearance_parameters_are_checked():
    with pytest.raises(ParamError, match="friction_v1"):
        preset("CJ-M", {"joint.friction_v1": 1e-5})
    with pytest.raises(ParamError, match="needs joint.sleeve_radius > joint.pin_radius"):
        preset("CJ-M", {"joint.sleeve_radius": 0.01})
    assert preset("CJ-T-M").joint.hertz_stiffness == pytest.approx(7.0e10, rel=1e-2)   # eq (56)
