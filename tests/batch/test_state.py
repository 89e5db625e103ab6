"""State is complete and Model is static: snapshot → restore → continue is bit-identical to an
uninterrupted run, a run leaves the Model as it was loaded, and every way an instance stops
is reported with its own reason (each provoked here)."""
import numpy as np
import pytest

from tisolar import preset
from tisolar.sim.engine import get_engine
from tisolar.sim.enums import FailReason, Status


def _batch():
    # clearance (adaptive step, contact memory, wear), thermal FEM, Jacobian reuse, fixed joint
    return [preset("CJ-T-M", {"thermal.sunrise_time": 0.0}), preset("IJ-T-M", {"thermal.sunrise_time": 0.0}),
            preset("I", {"thermal.sunrise_time": 0.0}), preset("CJ-M", {"integrator.jacobian_reuse": False})]


def _model_snapshot(model):
    return {k: v.copy() for k, v in model.par.to_numpy().items()}


def test_snapshot_restore_continue_is_bit_identical():
    eng = get_engine(_batch())
    ig, st = eng.integrator, eng.state
    ig.initialize()
    ig.advance(0.4)
    snap = st.snapshot()
    ig.advance(0.9)
    straight = st.snapshot()
    out_straight = ig.record()
    st.restore(snap)            # back to t = 0.4, the stored factors included
    ig.advance(0.9)
    again = st.snapshot()
    assert set(again) == set(straight)
    for k in straight:
        assert np.array_equal(again[k], straight[k], equal_nan=True), f"state field {k!r} differs after restore"
    assert np.array_equal(ig.record(), out_straight, equal_nan=True)
    n = len(_batch())
    assert (st.step_count.to_numpy()[:n] > 100).all() and st.impact_count.to_numpy()[0] >= 0


def test_the_segment_frame_is_the_outputs_of_the_current_state():
    # record_segment's frame is the outputs of each instance's last accepted step, kept from
    # the step loop, not computed again: bit for bit what record() computes afresh, at every
    # output time (steps landing on it and steps past it, multirate thermal columns that ran
    # ahead, contact memory and wear updated after the step)
    eng = get_engine(_batch())
    ig = eng.integrator
    ig.initialize()
    for t in (0.0, 0.013, 0.05, 0.2, 0.31, 0.6):
        if t > 0:
            ig.advance(t)
        fresh = ig.record()
        frame, row, failed = ig.record_segment(t)
        assert np.array_equal(frame, fresh, equal_nan=True), f"frame at t = {t} differs from record()"
        assert (row[:, 0] == t).all() and failed == 0
    assert (eng.state.status.to_numpy()[:len(_batch())] == Status.RUNNING).all()


def test_output_times_in_one_launch_record_what_a_launch_per_output_time_records():
    # advance_recording steps through a block of output times in one launch; each segment's
    # end must be bit for bit what advance + record_segment give, a failure inside the block
    # included (its frame computed afresh at every later output time)
    doomed = preset("IJ-T", {"thermal.sunrise_time": 0.0, "thermal.penumbra_duration": 0.0,
                             "thermal.solar_flux": 1e12, "integrator.dt_min": 1e-3})
    params = _batch() + [doomed]
    times = [0.013, 0.05, 0.2, 0.31, 0.6]
    eng = get_engine(params)
    ig = eng.integrator
    ig.initialize()
    one_by_one = []
    for t in times:
        ig.advance(t)
        one_by_one.append(ig.record_segment(t))
    before = eng.state.snapshot()
    ig.initialize()
    frames, rows, failed = ig.advance_recording(times)
    after = eng.state.snapshot()
    for k, (frame, row, failed_k) in enumerate(one_by_one):
        assert np.array_equal(frames[:, k], frame, equal_nan=True), f"frame at t = {times[k]}"
        assert np.array_equal(rows[:, k], row, equal_nan=True), f"grid row at t = {times[k]}"
    assert failed == failed_k == 1
    for name in before:
        assert np.array_equal(before[name], after[name], equal_nan=True), f"state field {name!r}"


def test_a_run_leaves_the_model_unchanged():
    eng = get_engine(_batch())
    before = _model_snapshot(eng.model)
    eng.integrator.initialize()
    eng.integrator.advance(0.3)
    eng.integrator.record()
    eng.integrator.invariants()
    eng.statics.assemble_all(0.3, 1.0, 0.0, 0.0, 1.0)
    after = _model_snapshot(eng.model)
    for k in before:
        assert np.array_equal(before[k], after[k]), f"Model.par.{k} was written by a run"


def _reason(eng, i=0):
    st = eng.state
    return Status(st.status.to_numpy()[i]), FailReason(st.reason.to_numpy()[i])


def test_thermal_non_convergence_is_a_reason():
    # an absurd flux on a cold column: Newton on T⁴ from 290 K overshoots by orders of
    # magnitude and comes back by ¾ per iteration, far more than the 20 allowed iterations
    p = preset("IJ-T", {"thermal.sunrise_time": 0.0, "thermal.penumbra_duration": 0.0,
                        "thermal.solar_flux": 1e12})
    eng = get_engine([p])
    eng.integrator.initialize()
    eng.statics.thermal_only(1.0, 1.0)
    assert _reason(eng) == (Status.FAILED, FailReason.THERMAL_NOT_CONVERGED)
    # in a run, the step is retried shorter, and fails once no shorter step is allowed:
    # single-rate (the columns on the structural step), and multirate, where a column step
    # H = 10 s is split down to 16 sub-steps before it counts as not converged
    for thermal_step in (0.0, 10.0):
        q = p.replace({"integrator.dt": 1.0, "integrator.dt_min": 1.0, "thermal.step": thermal_step})
        eng = get_engine([q])
        eng.integrator.initialize()
        eng.integrator.advance(1.0)
        assert _reason(eng) == (Status.FAILED, FailReason.THERMAL_NOT_CONVERGED), thermal_step
        assert eng.state.fail_time.to_numpy()[0] == 0.0
        # the segment's record counts it (the progress line) and computes its frame afresh
        frame, _row, failed = eng.integrator.record_segment(1.0)
        assert failed == 1 and np.array_equal(frame, eng.integrator.record(), equal_nan=True)


def test_static_non_convergence_and_non_finite_are_reasons():
    from tisolar.validation.instances import cantilever_params
    p = cantilever_params(**{"tip_load.force_y": 2e4})    # a large deflection: Newton needs many iterations
    eng = get_engine([p])
    eng.integrator.initialize()
    eng.statics.static_solve(load_steps=1, max_iter=2)
    assert _reason(eng) == (Status.FAILED, FailReason.STATIC_NOT_CONVERGED)
    eng.integrator.initialize()
    eng.statics.static_solve(load_steps=4, max_iter=50)
    assert _reason(eng) == (Status.RUNNING, FailReason.NONE)
    eng.integrator.initialize()
    q = eng.state.q.to_numpy()
    q[0, 10] = np.nan                                   # a non-finite coordinate
    eng.state.q.from_numpy(q)
    eng.statics.static_solve(load_steps=1, max_iter=5)
    # a NaN state used to be reported as a singular matrix
    assert _reason(eng) == (Status.FAILED, FailReason.NON_FINITE_STATE)


def test_a_non_finite_state_in_a_run_is_its_own_reason():
    eng = get_engine([preset("IJ-M"), preset("IJ-M")])
    ig = eng.integrator
    ig.initialize()
    ig.advance(0.1)
    q = eng.state.q.to_numpy()
    q[0, 10] = np.nan
    eng.state.q.from_numpy(q)
    ig.advance(0.2)
    assert _reason(eng, 0) == (Status.FAILED, FailReason.NON_FINITE_STATE)   # it used to read "singular matrix"
    assert eng.state.fail_time.to_numpy()[0] == 0.1
    assert _reason(eng, 1) == (Status.RUNNING, FailReason.NONE) and eng.state.t.to_numpy()[1] == 0.2


def test_consistent_accelerations_of_a_non_finite_state_fail_with_their_reason():
    # the stepping kernel solves them (init = 1): an instance whose state is not finite stops
    # there, its counters untouched; the others get the accelerations they had — a second solve
    # on a state with accelerations once gave the correction to them (≈ 0) — and step on
    eng = get_engine([preset("IJ-M"), preset("IJ-M")])
    ig = eng.integrator
    ig.initialize()
    acc = eng.state.acc.to_numpy()[:2]
    q = eng.state.q.to_numpy()
    q[0, 10] = np.nan
    eng.state.q.from_numpy(q)
    ig.consistent_accelerations()
    assert _reason(eng, 0) == (Status.FAILED, FailReason.NON_FINITE_STATE)
    assert np.array_equal(eng.state.acc.to_numpy()[1], acc[1])
    counts = [eng.state.jac_count.to_numpy()[:2], eng.state.newton_count.to_numpy()[:2],
              eng.state.step_count.to_numpy()[:2]]
    assert all((c == 0).all() for c in counts)
    ig.advance(0.1)
    assert _reason(eng, 1) == (Status.RUNNING, FailReason.NONE) and eng.state.t.to_numpy()[1] == pytest.approx(0.1)
    assert eng.state.t.to_numpy()[0] == 0.0


def test_series_on_the_grid_and_envelopes_that_lose_no_peak():
    from tisolar import simulate
    params = [preset("CJ-M"), preset("IJ-M", {"latch.stiffness": 2e5})]
    fine = simulate(params, t_end=0.6, output_dt=0.05)
    coarse = simulate(params, t_end=0.6, output_dt=0.1)
    grid = np.round(np.arange(0, 0.6 + 1e-9, 0.05), 12)
    for i in range(2):
        f = fine.instance(i)
        assert np.array_equal(np.round(f["t"].to_numpy(), 12), grid)     # every instance on the grid
        # the grid value at a time depends only on the two step boundaries around it: the
        # 0.1 s grid is the 0.05 s grid's every other row — to the Newton tolerance, not
        # bitwise: a step that lands on an output time is shortened by ~1e-17 s to end on
        # it, which rebuilds the reused Jacobian and so changes the iterates (converged to
        # 1e-10 relative; the stiff latch grows that to ~4e-8 in the angle and
        # ~2e-6 in its torque by 0.6 s)
        c = coarse.instance(i)
        common = f.iloc[::2].reset_index(drop=True)
        cols = [k for k in c.columns if not k.startswith("peak_") and k != "instance"]
        assert np.allclose(c[cols].to_numpy(), common[cols].to_numpy(), rtol=1e-5, atol=1e-10, equal_nan=True)
        # an interval's envelope is the max over both halves of it
        pk = f["peak_contact_force"].to_numpy() if i == 0 else f["peak_latch_torque"].to_numpy()
        pc = c["peak_contact_force"].to_numpy() if i == 0 else c["peak_latch_torque"].to_numpy()
        assert np.allclose(pc[1:], np.maximum(pk[1:-1:2], pk[2::2]), rtol=1e-5, atol=1e-10)
    # no peak is lost: the envelopes' max is the running max over every step
    s = fine.summary
    assert fine.instance(0)["peak_contact_force"].max() == s.loc[0, "max_abs_contact_force"] > 0
    assert fine.instance(1)["peak_latch_torque"].max() == s.loc[1, "max_abs_latch_torque"]
    assert fine.instance(0)["contact_force"].max() < s.loc[0, "max_abs_contact_force"]   # what sampling misses
    assert fine.instance(1)["peak_contact_force"].isna().all()          # no clearance joint, no channel


def test_a_failed_instances_frame_is_of_its_state_not_of_its_last_attempt():
    """The frame of a failed instance is computed afresh from its last accepted state: its
    thermal curvature too, not the Workspace's loads of the step it last attempted (which the
    recorder used to read as they were)."""
    from tisolar.sim.dims import OUTPUT_NAMES
    p = preset("III", {"thermal.load": "prescribed", "thermal.sunrise_time": 0.0, "thermal.time_constant": 1.0})
    eng = get_engine([p])
    ig, st, ws = eng.integrator, eng.state, eng.workspace
    ig.initialize()
    ig.advance(0.5)
    t = st.t.to_numpy()[0]
    k = OUTPUT_NAMES.index("thermal_curvature")
    good = ig.record()[0]
    # a step attempted from here to some later time left its loads in the scratch space
    loads = ws.elem_load.to_numpy()
    loads[0] *= 3.0
    ws.elem_load.from_numpy(loads)
    status = st.status.to_numpy()
    status[0] = Status.FAILED
    st.status.from_numpy(status)
    frame = ig.record()[0]
    assert frame[k] == good[k] and frame[OUTPUT_NAMES.index("t")] == t
    # and it is the prescribed history's closed form at the state's time, κ_ss (1 − e^{−t/τ})
    kappa_ss = eng.model.par.to_numpy()["kappa_ss"][0]
    assert frame[k] == pytest.approx(kappa_ss * (1 - np.exp(-t / 1.0)), rel=1e-12)
