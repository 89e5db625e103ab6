"""The worn sleeve (issue 16): the profile spline's derivatives, the worn contact force as
the gradient of its energy, its rates as time derivatives, and its power balance."""
import math

import numpy as np
import pytest
import taichi as ti

from tisolar.sim.kernels.worn import profile_value
from tisolar.validation.wear_cases import (bin_centres, eccentric_profile, local_coordinates,
                                           worn_contact)

RS, RP = 0.0102, 0.01
C = RS - RP


def _groove(bins=360, depth=20e-6, centre=0.9, width=0.15):
    """A wear groove: Gaussian in angle (width in rad), like the profile one manoeuvre leaves."""
    ph = bin_centres(bins) - centre
    ph -= 2 * math.pi * np.round(ph / (2 * math.pi))
    return depth * np.exp(-0.5 * (ph / width) ** 2)


@pytest.fixture(scope="module")
def spline_probe():
    from tisolar.sim import backend
    backend.init(backend.current_arch() or "cpu")
    prof = ti.field(ti.f64, shape=(1, 360))
    out = ti.field(ti.f64, shape=(64, 3))
    phis = ti.field(ti.f64, shape=64)

    @ti.kernel
    def run(n: ti.i32):
        for j in range(n):
            w, w1, w2 = profile_value(prof, 0, 360, phis[j])
            out[j, 0] = w
            out[j, 1] = w1
            out[j, 2] = w2

    def evaluate(profile, phi):
        prof.from_numpy(np.asarray(profile, float)[None])
        buf = np.zeros(64)
        buf[:len(phi)] = phi
        phis.from_numpy(buf)
        run(len(phi))
        return out.to_numpy()[:len(phi)]
    return evaluate


def test_profile_spline_derivatives_bounds_and_area(spline_probe, rng):
    prof = rng.random(360) * 1e-5
    phi = rng.uniform(-math.pi, math.pi, 20)
    h = 1e-6
    v = spline_probe(prof, phi)
    vp = spline_probe(prof, phi + h)
    vm = spline_probe(prof, phi - h)
    scale1 = np.max(np.abs(v[:, 1]))
    assert np.max(np.abs((vp[:, 0] - vm[:, 0]) / (2 * h) - v[:, 1])) <= 1e-6 * scale1
    assert np.max(np.abs((vp[:, 1] - vm[:, 1]) / (2 * h) - v[:, 2])) <= 1e-5 * np.max(np.abs(v[:, 2]))
    # convex hull: never negative, never deeper than the deepest bin
    dense = spline_probe(prof, np.linspace(-math.pi, math.pi, 64, endpoint=False))
    assert dense[:, 0].min() >= 0.0 and dense[:, 0].max() <= prof.max()
    # periodic: the same value across ±π, and C² there
    ends = spline_probe(prof, np.array([-math.pi + 1e-12, math.pi - 1e-12]))
    assert np.allclose(ends[0], ends[1], rtol=1e-6, atol=1e-12 * np.abs(ends).max())
    # the worn area: each basis integrates to one bin width
    fine = np.linspace(-math.pi, math.pi, 64 * 90, endpoint=False)
    vals = np.concatenate([spline_probe(prof, chunk)[:, 0] for chunk in fine.reshape(-1, 64)])
    area = vals.mean() * 2 * math.pi
    assert abs(area - prof.sum() * 2 * math.pi / 360) <= 1e-6 * area


POSITIONS = [(0.9, 4e-6), (1.05, 3e-6), (0.6, 6e-6), (-2.0, 5e-6)]   # groove centre, flanks, unworn side


@pytest.mark.parametrize("ang,pen", POSITIONS)
def test_worn_normal_force_is_energy_gradient(ang, pen):
    prof = _groove()
    k, n_exp = 7.39e10, 1.5
    d = (C + pen + prof.max() * (abs(ang - 0.9) < 0.3)) * np.array([math.cos(ang), math.sin(ang)])
    x = local_coordinates(d)
    r = worn_contact(prof, x, k=k, n_exp=n_exp, ce=1.0)      # c_e = 1: elastic, no friction
    assert r["delta"] > 0 and r["fn"] > 0
    grad = np.zeros(7)
    for a in range(5):                                        # the energy K δⁿ⁺¹/(n + 1) in x
        step = 1e-11
        xp, xm = x.copy(), x.copy()
        xp[a] += step
        xm[a] -= step
        grad[a] = (worn_contact(prof, xp, k=k, n_exp=n_exp, ce=1.0)["delta"]
                   - worn_contact(prof, xm, k=k, n_exp=n_exp, ce=1.0)["delta"]) / (2 * step)
    expected = -r["fn"] * grad[:5]
    assert np.max(np.abs(r["q"][:5] - expected)) <= 2e-5 * np.max(np.abs(expected))
    assert not np.any(r["q"][5:])                   # the slope takes only the friction moment
    if abs(ang - 0.9) < 0.3 and ang != 0.9:
        assert abs(r["arm_slope"]) > 1e-6            # on a flank the contact point is off the radial line


@pytest.mark.parametrize("ang,pen", POSITIONS)
def test_worn_rates_are_time_derivatives_and_power_balances(ang, pen, rng):
    prof = _groove()
    d = (C + pen + prof.max() * (abs(ang - 0.9) < 0.3)) * np.array([math.cos(ang), math.sin(ang)])
    x = local_coordinates(d)
    xd = 1e-3 * rng.standard_normal(7)
    xd[2] = 0.05                                             # the body turns: the worn profile turns with it
    r = worn_contact(prof, x, xd, friction=0.15)
    tau = 1e-7                                               # round-off of δ from 0.1 m coordinates ≈ 1e-17 m
    dp = worn_contact(prof, x + tau * xd, xd)["delta"]
    dm = worn_contact(prof, x - tau * xd, xd)["delta"]
    assert abs((dp - dm) / (2 * tau) - r["delta_dot"]) <= 1e-6 * max(abs(r["delta_dot"]), 1e-6)
    # the power of the generalized forces is the contact's: −F_N δ̇ + F_T v_t
    s2 = x[5] ** 2 + x[6] ** 2
    assert abs(r["ft"]) > 0
    power = r["q"] @ xd
    assert abs(power - (-r["fn"] * r["delta_dot"] + r["ft"] * r["vt"])) <= 1e-9 * abs(r["fn"] * 1e-3) + 1e-12 * s2


def test_eccentric_worn_sleeve_gap_by_geometry():
    a, phi_a = 40e-6, -0.5
    prof = eccentric_profile(360, a, phi_a, RS)
    centre = a * np.array([math.cos(phi_a), math.sin(phi_a)])
    for ang in (phi_a, phi_a + 1.0, phi_a + 2.5):
        u = np.array([math.cos(ang), math.sin(ang)])
        d = centre + (RS + a - RP + 5e-6) * u
        r = worn_contact(prof, local_coordinates(d))
        assert abs(r["delta"] - 5e-6) <= a * (1 - math.cos(2 * math.pi / 360)) / 3 * 1.2
        assert abs(math.atan2(r["normal"][1], r["normal"][0]) - 0.3 - ang) < 1e-4   # world = body + θ
