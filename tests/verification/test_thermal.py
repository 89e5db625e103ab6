"""Thermal column: incidence coupling, flux schedule, and a 256-instance sunrise batch."""
import math

import numpy as np
import pytest

from tisolar.sim.engine import get_engine
from tisolar import preset, simulate
from tisolar.sim.thermal import steady_state
from tisolar.validation.ladder import thermal_panel


@pytest.mark.parametrize("sun_deg, cos_inc", [(30.0, 0.5), (0.0, 0.0), (-90.0, 0.0)])
def test_incidence_angle_scales_absorbed_flux(sun_deg, cos_inc):
    # steady state of a flat panel with the sun at an angle: α S₀ cos θ_s is absorbed
    # (cos θ_s clipped at 0 when the sun is behind the upper face)
    p = thermal_panel(**{"thermal.sun_angle": math.radians(sun_deg), "thermal.theta": 1.0})
    eng = get_engine([p])
    eng.integrator.initialize()
    eng.statics.thermal_only(40000.0, 5.0)
    temp = eng.state.temp.to_numpy()[0, 0]
    if cos_inc > 0:
        ss = steady_state(p.panel, p.thermal, cos_incidence=cos_inc)
        assert temp[-1] - temp[0] == pytest.approx(ss.delta_t, rel=1e-9)
        assert temp[-1] == pytest.approx(ss.t_up, rel=1e-12)
    else:
        # no sun: the panel radiates towards 0 K; after 40000 s it is far below T₀
        assert temp[-1] < 120.0 and abs(temp[-1] - temp[0]) < 0.05


def test_deformed_slope_changes_the_incidence():
    # a panel bent by a tip load sees the sun at a different angle along its length:
    # the tip element (steeper) absorbs less than the root element
    p = thermal_panel(**{"tip_load.force_y": -400.0})
    eng = get_engine([p])
    ig = eng.integrator
    ig.initialize()
    eng.statics.static_solve(load_steps=5, require=True)
    eng.statics.thermal_only(60.0, 1e-2)
    temp = eng.state.temp.to_numpy()[0]
    dt_elem = temp[:, -1] - temp[:, 0]
    assert np.all(np.diff(dt_elem) < 0)          # monotonically less sun towards the tip
    assert dt_elem[-1] < 0.9 * dt_elem[0]


def test_sunrise_batch_of_256_shifts_each_history():
    sunrise = np.repeat(np.linspace(2.0, 12.0, 16), 16)
    penumbra = np.tile(np.linspace(2.0, 12.0, 16), 16)
    params = [preset("I", {"body.fixed": True, "integrator.dt": 1e-2, "thermal.sunrise_time": ts,
                           "thermal.penumbra_duration": tp})
              for ts, tp in zip(sunrise, penumbra)]
    res = simulate(params, t_end=26.0, output_dt=0.05)
    assert res.all_finished
    ts = res.timeseries

    def crossing(i, level):
        d = ts[ts["instance"] == i]
        t, dT = d["t"].to_numpy(), d["dT_root"].to_numpy()
        k = int(np.argmax(dT >= level))
        return np.interp(level, dT[k - 1:k + 1], t[k - 1:k + 1])

    t5 = np.array([crossing(i, 5.0) for i in range(256)]).reshape(16, 16)
    # same penumbra: the history moves with the sunrise. Its shape is not exactly invariant:
    # a longer shadow leaves a colder panel at sunrise (radiative cooling ≈ 0.3 K/s at
    # first), which changes the delay to 5 K by 0.03–0.07 s over the 10 s range of sunrise
    # times, so the delay may vary by at most 1 % of the imposed shift
    delay = t5 - sunrise.reshape(16, 16)
    assert np.all(np.ptp(delay, axis=0) < 0.01 * np.ptp(sunrise))
    assert np.all(np.ptp(t5, axis=0) > 0.99 * np.ptp(sunrise))
    # longer penumbra: later crossing
    assert np.all(np.diff(t5, axis=1) > 0)
    # before its sunrise no instance has more than the shadow ΔT (radiative cooling, < 0.3 K)
    for i in (0, 100, 255):
        d = ts[(ts["instance"] == i) & (ts["t"] <= sunrise[i])]
        assert d["dT_root"].abs().max() < 0.3


def test_temperature_columns_are_nan_without_fem():
    res = simulate([preset("IJ-M"), preset("IJ-T")], t_end=0.2, output_dt=0.1)
    assert res.instance(0)["dT_root"].isna().all()
    assert res.instance(1)["T_up_root"].notna().all()
    assert np.isnan(res.summary.loc[0, "final_dT_root"])


def test_multirate_thermal_agrees_with_single_rate():
    # the columns on their own step H, the loads interpolated for the mechanical steps in
    # between, against the single-rate reference (columns advanced with every 1 ms step).
    # A sharp sunrise (1 s penumbra, at t = 0) while the manoeuvre bends the panel is the
    # hardest case for the staggered incidence and the interpolation
    sharp = {"thermal.sunrise_time": 0.0, "thermal.penumbra_duration": 1.0}
    steps = (0.0, 0.005, 0.01, 0.05)
    params = [preset("IJ-T-M", {**sharp, "thermal.step": h}) for h in steps]
    # a mechanical step longer than H: several thermal steps per mechanical step
    slow = {**sharp, "body.fixed": True, "integrator.dt": 2e-2}
    params += [preset("I", {**slow, "thermal.step": 0.0}), preset("I", {**slow, "thermal.step": 0.005})]
    res = simulate(params, t_end=2.0, output_dt=0.05)
    assert res.all_finished
    ts = res.timeseries
    run = [ts[ts["instance"] == k].sort_values("t") for k in range(len(params))]

    def err(k, col, ref=0):
        return float(np.max(np.abs(run[k][col].to_numpy() - run[ref][col].to_numpy())))

    assert run[0]["dT_root"].max() > 1.5 and run[0]["thermal_curvature"].abs().max() > 1e-4  # the sun acts
    # at the default H = 10 ms: far inside the accuracy the peer benchmark asks of a step
    # (1e-5 rad, 1e-4 m) and the thermal records' 1e-3 K
    assert err(2, "body_theta") < 1e-6
    assert err(2, "tip_y_rel") < 1e-5
    assert err(2, "T_up_root") < 1e-3
    assert err(2, "thermal_curvature") < 1e-4 * run[0]["thermal_curvature"].abs().max()
    # and the difference shrinks with H (it is the multirate error, not another model)
    for col in ("T_up_root", "dT_mean", "tip_y_rel"):
        assert err(1, col) < err(2, col) < err(3, col), col
    assert err(5, "T_up_root", ref=4) < 1e-3
    assert err(5, "thermal_curvature", ref=4) < 1e-4 * run[4]["thermal_curvature"].abs().max()
