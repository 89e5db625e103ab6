"""Batches: bitwise equivalence, mixed joints/load cases, failure isolation, outputs."""
import math

import numpy as np
import pytest

from tisolar.sim.engine import get_engine
from tisolar import preset, simulate
from tisolar.validation.ladder import case_batch_equivalence


def test_instance_alone_equals_instance_in_mixed_batch_of_64():
    (rec,) = case_batch_equivalence({})
    assert rec.value == 0.0


def test_failed_instance_is_isolated():
    good = [preset("IJ-T-M", {"thermal.sunrise_time": 0.2}), preset("I", {"thermal.sunrise_time": 0.2})]
    # a Newton loop that can never meet its tolerance in one iteration: retried down to dt_min
    impossible = preset("III", {"integrator.newton_tol": 1e-15, "integrator.newton_max_iter": 1,
                                "integrator.dt_min": 1e-4})
    mixed = simulate([good[0], impossible, good[1]], t_end=1.0, output_dt=0.1)
    ref = simulate(good, t_end=1.0, output_dt=0.1)
    s = mixed.summary
    assert list(s["status"]) == ["finished", "failed", "finished"]
    assert s.loc[1, "fail_reason"] == "newton_diverged"
    assert 0.0 <= s.loc[1, "fail_time"] < 1.0
    assert s.loc[1, "rejected_steps"] >= 4       # 1e-3 → 5e-4 → … below 1e-4
    for k_mixed, k_ref in ((0, 0), (2, 1)):
        a = mixed.instance(k_mixed).drop(columns="instance").to_numpy()
        b = ref.instance(k_ref).drop(columns="instance").to_numpy()
        assert np.array_equal(a, b, equal_nan=True)
    # the failed instance's series stops at its failure time
    assert mixed.instance(1)["t"].max() <= s.loc[1, "fail_time"] + 1e-12


def test_summary_and_timeseries_columns():
    res = simulate([preset("III"), preset("IJ-M")], t_end=0.5, output_dt=0.1, names=["III", "IJ-M"])
    ts = res.timeseries
    for col in ("instance", "t", "body_x", "body_y", "body_theta", "deploy_angle", "spring_torque",
                "latch_torque", "tip_x", "tip_y"):
        assert col in ts.columns
    assert np.allclose(res.instance(0)["t"], np.arange(0, 0.51, 0.1))
    s = res.summary
    assert list(s["model"]) == ["III", "IJ-M"]
    assert {"spring.preload_angle", "status", "steps", "newton_per_step",
            "max_abs_body_theta", "final_deploy_angle"} <= set(s.columns)
    assert (s["steps"] == 500).all()            # dt = 1e-3 and no rejections
    # the spring of Model III pushes the panel open: φ grows from π/2
    assert s.loc[0, "final_deploy_angle"] > math.pi / 2
    # the drive force pushes the body along +y
    assert s.loc[1, "final_body_y"] > 0
    # where the wall time went: the launches after the first output interval (which compiles),
    # end to end, each through whole output intervals
    iv = res.interval_walls
    assert iv["t_start"].iloc[0] == pytest.approx(0.1) and iv["t_end"].iloc[-1] == pytest.approx(0.5)
    assert np.array_equal(iv["t_start"].to_numpy()[1:], iv["t_end"].to_numpy()[:-1])
    on_grid = np.round(np.concatenate([iv["t_start"], iv["t_end"]]) / 0.1, 9)
    assert np.array_equal(on_grid, np.round(on_grid))
    assert (iv["chunk"] == 0).all() and (iv["wall"] > 0).all() and iv["wall"].sum() <= res.wall_time
    # and how busy the threads were: the process's CPU time over threads × wall (two instances
    # keep at most two threads busy)
    threads, busy = res.metadata["cpu_threads"], res.metadata["thread_utilisation"]
    assert (iv["cpu"] >= 0).all() and threads >= 1
    assert busy == pytest.approx(iv["cpu"].sum() / (threads * iv["wall"].sum()))
    assert 0 < busy <= min(1.0, 2 / threads) + 0.05


def test_drive_force_follows_eq_62():
    res = simulate(preset("IJ-M"), t_end=1.5, output_dt=0.05)
    d = res.instance(0)
    f = d["drive_force"].to_numpy()
    t = d["t"].to_numpy()
    assert f[0] == 0.0 and np.isclose(f[t == 0.1][0], 1017.5 * 0.5)    # half-way up the ramp
    assert np.allclose(f[(t > 0.2) & (t < 1.0)], 1017.5)
    assert np.allclose(f[t > 1.2 + 1e-9], 0.0)


def test_bad_run_arguments():
    with pytest.raises(ValueError, match="t_end"):
        simulate(preset("III"), t_end=0.0)
    with pytest.raises(ValueError, match="elem_count must be equal"):
        simulate([preset("III"), preset("III", {"panel.elem_count": 4})], t_end=0.1)


def test_tip_deflection_is_relative_to_an_offset_hinge():
    # a straight, unloaded panel on a hinge off the body axis shows no deflection
    res = simulate(preset("IJ-M", {"body.hinge_y": 0.2}), t_end=0.1, output_dt=0.1)
    d = res.instance(0)
    assert abs(d["tip_y_rel"].iloc[0]) < 1e-12
    assert d["pin_dy"].isna().all()                 # no clearance: no pin channels


def test_batch_beyond_the_capacity_is_streamed_in_chunks_with_the_same_results():
    # one compiled engine of capacity() slots serves every batch size: a larger batch runs
    # as consecutive chunks, and each instance's results are those it has in any batch
    from tisolar.sim.engine import capacity
    cap = capacity()
    n = cap + 6
    params = [preset("IJ-M", {"spring.preload_angle": 2.3 + 1e-4 * k}) for k in range(n)]
    big = simulate(params, t_end=0.02, output_dt=0.01)
    assert len(big.summary) == n and big.summary["instance"].tolist() == list(range(n))
    assert sorted(big.timeseries["instance"].unique()) == list(range(n))
    assert big.interval_walls["chunk"].tolist() == [0, 1]     # one interval after the first, per chunk
    alone = simulate(params[cap - 4:], t_end=0.02, output_dt=0.01)      # across the chunk boundary
    a = alone.summary.drop(columns="instance").reset_index(drop=True)
    b = big.summary.iloc[cap - 4:].drop(columns="instance").reset_index(drop=True)
    assert a.equals(b)
    ta = alone.timeseries.drop(columns="instance").reset_index(drop=True)
    tb = big.timeseries[big.timeseries["instance"] >= cap - 4].drop(columns="instance").reset_index(drop=True)
    assert ta.equals(tb)


def test_the_output_schedule_does_not_change_the_integration():
    # a step that lands on an output time is shortened by round-off only; its factorised
    # iteration matrix is reused as for the unshortened step, so the Newton iterates — and
    # the trajectory, to round-off — do not depend on the output interval (they used to
    # differ by the Newton tolerance, amplified by the stiff latch: 4.5e-4 N·m here)
    p = preset("IJ-T-M", {"thermal.sunrise_time": 0.0})
    a = simulate(p, t_end=2.0, output_dt=0.01).summary
    b = simulate(p, t_end=2.0, output_dt=0.1).summary
    assert (a["newton_iterations"] == b["newton_iterations"]).all()
    cols = [c for c in a.columns if c.startswith(("final_", "max_abs_")) and np.isfinite(a[c]).all()]
    assert "max_abs_latch_torque" in cols and a["max_abs_latch_torque"].iloc[0] > 1.0
    for c in cols:
        assert np.isclose(a[c].iloc[0], b[c].iloc[0], rtol=1e-8, atol=1e-12), c


def test_every_kernel_parameter_reaches_its_struct_member_exactly():
    """Model.load writes all members in one kernel from an f64 table: each member, integer
    flags and enums included, equals the host encoding bit for bit, per instance, and the
    padding slots repeat the last instance."""
    from tisolar.sim.model import _INTEGER, KERNEL_PARAMS
    params = [preset("CJ-T-M", {"joint.clearance": 1e-4 * (1 + k), "joint.friction_coefficient": 0.1 + 0.01 * k})
              for k in range(3)] + [preset("III", {"integrator.linear_solver": "dense"})]
    eng = get_engine(params)
    loaded = eng.model.par.to_numpy()
    for name in KERNEL_PARAMS:
        got = loaded[name]
        assert (got.dtype == np.int32) == bool(_INTEGER[name]), name
        assert np.array_equal(got[:len(params)], eng.model.encoded(name).astype(got.dtype)), name
        assert np.all(got[len(params):] == got[len(params) - 1]), name
