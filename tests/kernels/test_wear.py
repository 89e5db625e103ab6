"""Archard wear with the force law's own pressure (issue 24): the strip profile's integral, the
bins' shares, and the volume a real run deposits against K_W/H · ∫F_N ds."""
import math

import numpy as np
import pytest
import taichi as ti
from scipy.integrate import quad

from tisolar.sim.kernels.wear import archard_deposit, strip_cumulative

BINS = 360
WIDTH = 2 * math.pi / BINS


@pytest.fixture(scope="module")
def probe():
    from tisolar.sim import backend
    backend.init(backend.current_arch() or "cpu")
    wear = ti.field(ti.f64, shape=(1, BINS))
    prof = ti.field(ti.f64, shape=(1, BINS))
    g = ti.field(ti.f64, shape=64)
    ts = ti.field(ti.f64, shape=64)

    @ti.kernel
    def cumulative(n: ti.i32, m: ti.f64):
        for j in range(n):
            g[j] = strip_cumulative(ts[j], m)

    @ti.kernel
    def deposit(centre: ti.f64, half: ti.f64, fn: ti.f64, slip: ti.f64, m: ti.f64, worn: ti.i32) -> ti.f64:
        v = 0.0
        for _ in range(1):
            v = archard_deposit(wear, 0, BINS, centre, half, fn, slip, 1e-12, 0.05, m, 0.0102, prof, worn)
        return v

    class Probe:
        def G(self, t, m):
            ts.from_numpy(np.pad(np.asarray(t, float), (0, 64 - len(t))))
            cumulative(len(t), m)
            return g.to_numpy()[:len(t)]

        def deposit(self, centre, half, *, fn=10.0, slip=1e-3, m=1.0, profile=None):
            wear.fill(0.0)
            prof.from_numpy(np.zeros((1, BINS)) if profile is None else profile[None])
            v = deposit(centre, half, fn, slip, m, int(profile is not None))
            return v, wear.to_numpy()[0]
    return Probe()


@pytest.mark.parametrize("m, tol", [(0.5, 1e-10), (1.0, 1e-15), (2.5, 1e-10), (1.7, 1e-8)])
def test_strip_cumulative_is_the_integral_of_the_profile(probe, m, tol):
    # Gauss–Legendre on cos^(2m+1): analytic for integer 2m + 1, a (π/2 − θ)^4.4 end for m = 1.7
    t = np.linspace(-1, 1, 41)
    ref = np.array([quad(lambda x: (1 - x * x) ** m, 0, v, epsabs=1e-15)[0] for v in t])
    assert np.max(np.abs(probe.G(t, m) - ref)) < tol


@pytest.mark.parametrize("bins_wide", [0.1, 0.9, 3.0, 17.0])
@pytest.mark.parametrize("m", [1.0, 2.0])
def test_deposit_keeps_archard_volume_and_shape(probe, bins_wide, m):
    centre = -math.pi + 123.3 * WIDTH
    half = 0.5 * bins_wide * WIDTH
    vol, w = probe.deposit(centre, half, m=m)
    assert vol == pytest.approx(1e-12 * 10.0 * 1e-3, rel=1e-15)
    assert 0.05 * 0.0102 * WIDTH * w.sum() == pytest.approx(vol, rel=1e-13)
    assert np.all(w >= 0)
    touched = np.flatnonzero(w)
    assert len(touched) <= math.ceil(bins_wide) + 1
    # each bin holds the profile's integral over it: its depth × arc × length over the volume
    share = w * 0.05 * 0.0102 * WIDTH / vol
    for k in touched:
        a = (-math.pi + k * WIDTH - centre) / half
        b = a + WIDTH / half
        lo, hi = max(a, -1.0), min(b, 1.0)
        ref = quad(lambda x: (1 - x * x) ** m, lo, hi)[0] / quad(lambda x: (1 - x * x) ** m, -1, 1)[0]
        # closed form for m = 1; Gauss–Legendre's ~1e-10 on G otherwise (test above)
        assert share[k] == pytest.approx(ref, abs=1e-13 if m == 1.0 else 1e-9)


def test_deposit_wraps_around_the_sleeve(probe):
    vol, w = probe.deposit(math.pi - 0.2 * WIDTH, 2.5 * WIDTH)
    assert w[0] > 0 and w[-1] > 0 and w[BINS // 2] == 0
    assert 0.05 * 0.0102 * WIDTH * w.sum() == pytest.approx(vol, rel=1e-13)


def test_deposit_on_a_worn_sleeve_spreads_over_its_local_radius(probe):
    profile = np.full(BINS, 50e-6)
    vol, w = probe.deposit(0.3, 4 * WIDTH, profile=profile)
    assert 0.05 * (0.0102 + 50e-6) * WIDTH * w.sum() == pytest.approx(vol, rel=1e-13)


def test_a_run_wears_exactly_archards_volume():
    # CJ-T's light contacts (peaks of a few N: strips a bin or two wide, where the earlier
    # scheme deposited 2.7× the volume) and CJ-M's harder ones, on a new and a worn sleeve
    from tisolar import preset
    from tisolar import simulate
    params = [preset("CJ-T", {"thermal.sunrise_time": 0.0}), preset("CJ-M"), preset("CJ-M")]
    worn = np.zeros((3, BINS))
    worn[2] = 5e-6 * np.exp(-0.5 * ((np.arange(BINS) - 90) / 12.0) ** 2)
    s = simulate(params, t_end=1.5, output_dt=0.05, sleeve_wear=worn).summary
    kh = 6e-4 / 0.93e9
    assert (s["normal_work"] > 0).all() and (s["impacts"] > 0).all()
    assert np.allclose(s["wear_volume"], kh * s["normal_work"], rtol=1e-12, atol=0)
    assert s.loc[0, "max_abs_contact_force"] < 20          # the light-contact regime is covered


def test_the_ledger_observes_without_changing_the_run():
    from tisolar import preset
    from tisolar import simulate
    p = preset("CJ-T-M", {"thermal.sunrise_time": 0.0})
    on, off = simulate([p.replace({"metrics.energy_balance": True}), p], t_end=1.0, output_dt=0.1).summary.to_dict("records")
    for col in ("steps", "rejected_steps", "max_abs_contact_force", "max_wear_depth", "final_body_theta",
                "normal_work", "friction_work", "contact_damping_work"):
        assert on[col] == off[col], col
    assert math.isnan(off["drive_work"]) and math.isnan(off["max_abs_energy_residual"])
    assert on["drive_work"] > 0 and on["controller_work"] < 0 and on["thermal_work"] != 0
    assert on["friction_work"] < 0 and on["contact_damping_work"] < 0
    assert abs(on["final_energy_residual"]) < 1e-6 * on["drive_work"]
