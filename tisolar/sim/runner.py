"""Run a batch of instances to t_end, recording decimated outputs and running metrics."""
from __future__ import annotations

import sys
import time
from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from ..channels import TABLE
from .dims import ENVELOPE_CHANNELS, METRIC_NAMES, OUTPUT_NAMES, SERIES_NAMES, WORK_NAMES
from ..params.instance import InstanceParams
from ..params.presets import PRESETS, preset
from ..params.table import table_from_instances
from ..io.results import SimulationResult

__all__ = ["simulate", "summary_metric_columns", "Progress"]


def summary_metric_columns() -> list[str]:
    """The columns :func:`simulate` writes into the summary besides the parameters."""
    return ["instance", "model"] + list(TABLE.summary_columns)


NON_NUMERIC_SUMMARY_COLUMNS = ("model", "status", "fail_reason")
"""Summary columns that are words (besides the parameters that are words, such as joint.kind)."""


def _model_has(model) -> dict[str, np.ndarray]:
    """Per :data:`tisolar.channels.NEEDS` key, which instances have it (n_active,) bool, from the
    Model's own encoding of the thermal load, the joint kind and the ledger."""
    from .enums import JointKind, ThermalMode
    return {"fem": model.encoded("thermal_load") == ThermalMode.FEM,
            "clearance": model.encoded("joint_kind") == JointKind.CLEARANCE,
            "ledger": model.encoded("metrics_energy_balance") == 1}


def _channel_available(model) -> np.ndarray:
    """(n, output_count) bool: which output channels an instance's model has (others are NaN)."""
    has = _model_has(model)
    ok = np.ones((model.n_active, len(OUTPUT_NAMES)), bool)
    for k, ch in enumerate(TABLE.channels):
        if ch.needs is not None:
            ok[:, k] = has[ch.needs]
    return ok


class Progress:
    """A one-line progress report on stderr: simulated time, instances, wall time and ETA."""

    def __init__(self, t_end: float, n: int, *, enabled: bool = True, every: float = 1.0, stream=None):
        self.t_end, self.n, self.enabled, self.every = t_end, n, enabled, every
        self.stream = stream or sys.stderr
        self.start = time.perf_counter()
        self.last = -1e9

    def update(self, t: float, failed: int, *, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self.last < self.every:
            return
        self.last = now
        el = now - self.start
        frac = min(t / self.t_end, 1.0) if self.t_end > 0 else 1.0
        eta = el * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r[{bar:<30}] t = {t:8.2f}/{self.t_end:.2f} s  {self.n} instances"
                          f" ({failed} failed)  {el:6.1f} s elapsed, ETA {eta:6.1f} s ")
        self.stream.flush()
        if force:
            self.stream.write("\n")


def _names(params: Sequence[InstanceParams], names: Iterable[str] | None) -> list[str]:
    if names is not None:
        return list(names)
    by_params = {}
    for name in PRESETS:
        by_params.setdefault(preset(name), name)
    return [by_params.get(p, "custom") for p in params]


def simulate(params: "InstanceParams | Sequence[InstanceParams] | pd.DataFrame", *, t_end: float,
             output_dt: float = 0.05, arch: str = "cpu", progress: bool = False,
             names: Iterable[str] | None = None, limits=None, sleeve_wear=None) -> SimulationResult:
    """Simulate a batch from t = 0 to ``t_end`` [s], all instances in parallel (a batch larger
    than the engine capacity, :func:`tisolar.sim.engine.capacity`, is streamed through it in
    chunks; the results do not depend on it).

    Args:
        params: one instance, a list (they may mix joints and load cases), or a parameter
            table (a DataFrame, see :func:`tisolar.instances_from_table`).
        t_end: end time [s].
        output_dt: output interval of the time series [s]; each instance records at the
            first step boundary at or after each output time (exactly on it when the output
            interval is a multiple of its step), so the output schedule never changes the
            integration. The running metrics in the summary see every step.
        arch: Taichi arch (``cpu``, ``cuda``, …).
        progress: print a progress line to stderr.
        names: model label per instance (default: the matching preset name or "custom").
        limits: :class:`tisolar.sim.limits.Limits`; a batch whose recorded outputs would exceed
            the memory limit is refused before anything is allocated.
        sleeve_wear: worn sleeves for clearance-joint instances, (n, wear.bin_count) wear
            depth per bin [m] in the layout of ``wear_profiles`` (e.g. a previous run's
            profile, scaled): the contact meets the worn profile (docs/wear.md). A profile
            more curved than the pin makes the contact point ill-posed and the steps tiny;
            :func:`tisolar.life.mission.limit_curvature` brings it within the pin's curvature. The wear
            this run accumulates starts from zero and is reported apart from it.
    """
    from .engine import ENGINES, capacity
    from .limits import check_job, estimate_job
    from .model import batch_dims
    params = _as_instances(params)
    from ..arguments import ArgumentError, real
    try:
        t_end, output_dt = real(t_end, "t_end", positive=True), real(output_dt, "output_dt", positive=True)
    except ArgumentError as e:
        raise ArgumentError(f"{e} (a finite time > 0 [s])") from None
    labels = _names(params, names)
    n = len(params)
    cap = capacity()
    if sleeve_wear is not None:
        sleeve_wear = np.asarray(sleeve_wear, dtype=np.float64)
        if sleeve_wear.ndim != 2 or sleeve_wear.shape[0] != n:
            raise ValueError(f"sleeve wear profiles: shape {sleeve_wear.shape} given, ({n}, wear.bin_count) "
                             "(instances, wear.bin_count) required")
    clear = sum(p.joint.kind == "clearance" for p in params) / n
    check_job(estimate_job(instances=n, batch=min(n, cap), t_end=t_end, output_dt=output_dt,
                           output_count=len(OUTPUT_NAMES), clearance_fraction=clear), limits,
              what=f"a batch of {n} instances to t = {t_end:g} s")
    t0 = time.perf_counter()
    if progress and not ENGINES.built(batch_dims(params, cap)):
        from .backend import compile_mode, current_compile
        mode = current_compile() or compile_mode(work=n * t_end)
        cold = "1–4 minutes" if mode == "fast" else "2–10 minutes"
        sys.stderr.write(f"[tisolar] building and compiling the batch of {n} instances (the first batch of a mesh "
                         f"compiles its kernels, {mode}: {cold} cold, seconds from Taichi's cache) …\n")
        sys.stderr.flush()
    # one engine capacity for every batch size (one compilation): a larger batch is
    # streamed through it in chunks, each an independent batch, so the results do not
    # depend on the chunking (instances never interact)
    parts, compile_time, wall = [], 0.0, 0.0
    for start in range(0, n, cap):
        stop = min(start + cap, n)
        if progress and n > cap:
            sys.stderr.write(f"[tisolar] instances {start}–{stop - 1} of {n}\n")
        part, ct, w = _run_chunk(params[start:stop], labels[start:stop], t_end, output_dt, arch, progress,
                                 None if sleeve_wear is None else sleeve_wear[start:stop], t0, n * t_end)
        for table in part[:3]:
            table["instance"] += start
        part[3].insert(0, "chunk", len(parts))
        parts.append(part)
        if start == 0:
            compile_time, wall = ct, w
        else:
            wall += ct + w          # a later chunk compiles nothing: its first segment is run time
        t0 = time.perf_counter()
    summary, ts, wear_profiles, intervals = (pd.concat(tables, ignore_index=True) if len(tables) > 1 else tables[0]
                                             for tables in zip(*parts))
    from .provenance import provenance
    meta = dict(provenance(arch=arch), t_end=t_end, output_dt=output_dt, instance_count=n,
                **_thread_use(intervals))
    return SimulationResult(summary=summary, timeseries=ts, wear_profiles=wear_profiles,
                            wall_time=wall, compile_time=compile_time, metadata=meta, interval_walls=intervals)


def _run_chunk(params, labels, t_end, output_dt, arch, progress, sleeve_wear, t0, work):
    """One engine-sized batch: (summary, time series, wear profiles) with instance numbers
    from 0, the compile time (set-up and first segment) and the wall time of the rest.
    ``work``: the whole batch's instance-seconds (the compile mode of a first engine)."""
    from .engine import get_engine
    eng = get_engine(params, arch=arch, work=work)
    if sleeve_wear is not None:
        eng.model.load_sleeve_wear(sleeve_wear)
    times = output_times(t_end, output_dt)
    rec, grid, compile_time, wall, blocks = _integrate(eng, times, progress, t0)
    available = _channel_available(eng.model)
    rec = np.where(available[:, None, :], rec, np.nan)
    grid = np.where(_series_available(available)[:, None, :], grid, np.nan)
    keep = _recorded(rec, times)
    # the summary's maxima from the frames at each instance's own step boundaries; the
    # time series on the common output grid, with the envelopes of the impulsive channels
    wear = eng.state.wear.to_numpy()[:len(params)]
    summary = _summary(eng, params, labels, rec, _table(rec, keep, OUTPUT_NAMES), t_end, available, wear)
    ts = _table(grid, keep, SERIES_NAMES)
    intervals = pd.DataFrame(np.array(blocks, dtype=float).reshape(-1, 4),
                             columns=["t_start", "t_end", "wall", "cpu"])
    return (summary, ts, _wear_profiles(eng, wear), intervals), compile_time, wall


def _as_instances(params) -> list[InstanceParams]:
    if isinstance(params, InstanceParams):
        return [params]
    if isinstance(params, pd.DataFrame):
        from ..params.table import instances_from_table
        if not len(params):
            raise ValueError("params: the parameter table has no rows")
        return instances_from_table(params)
    if isinstance(params, (str, bytes)) or not isinstance(params, Iterable):
        raise TypeError(f"params: InstanceParams, a list of them or a parameter table (DataFrame) is "
                        f"required, got {type(params).__name__}" + (" (a preset name? use tisolar.preset(name))"
                                                                     if isinstance(params, str) else ""))
    params = list(params)
    bad = [type(p).__name__ for p in params if not isinstance(p, InstanceParams)]
    if bad:
        raise TypeError(f"params: every item must be InstanceParams, got {bad[0]}")
    if not params:
        raise ValueError("params: no instances")
    return params


def output_times(t_end: float, output_dt: float) -> np.ndarray:
    """0, output_dt, 2 output_dt, … and t_end [s]."""
    times = np.arange(0.0, t_end + 0.5 * output_dt, output_dt)
    times[-1] = min(times[-1], t_end)
    if times[-1] < t_end - 1e-12:
        times = np.append(times, t_end)
    return times


BLOCK_WALL = 0.25
"""Wall time [s] a launch of the stepping kernel aims at: that many output times are stepped
through and recorded in one launch (GeneralizedAlpha.advance_recording), so that launches and
the threads' waits at each launch's end cost nothing measurable however close the outputs."""


def _integrate(eng, times: np.ndarray, progress: bool, t0: float):
    """Initialise, advance through the output times in blocks and record: the frames
    (n, n_times, n_out), the grid rows, the compile time (set-up and first segment), the
    wall time and the blocks after the first segment as (t_start, t_end, wall, cpu [s]) rows."""
    ig = eng.integrator
    n = eng.model.n_active
    ig.initialize()
    frame, row, failed = ig.record_segment(times[0])
    frames, grid = [frame[:, None]], [row[:, None]]
    # the first segment compiles the stepping kernel; time it apart from the run
    if len(times) > 1:
        frame, row, failed = ig.advance_recording(times[1:2])
        frames.append(frame)
        grid.append(row)
    compile_time = time.perf_counter() - t0
    prog = Progress(times[-1], n, enabled=progress)
    t1 = time.perf_counter()
    blocks = []
    k, size = 2, 1
    while k < len(times):
        block = times[k:k + size]
        tb, cb = time.perf_counter(), time.process_time()
        frame, row, failed = ig.advance_recording(block)
        frames.append(frame)
        grid.append(row)
        prog.update(block[-1], failed)
        took = time.perf_counter() - tb
        blocks.append((times[k - 1], block[-1], took, time.process_time() - cb))
        size = int(np.clip(size * BLOCK_WALL / max(took, 1e-9), 1, 2 * size))
        k += len(block)
    wall = time.perf_counter() - t1
    ig.finish()                 # running → finished; the failed ones stay as counted
    prog.update(times[-1], failed, force=True)
    return np.concatenate(frames, axis=1), np.concatenate(grid, axis=1), compile_time, wall, blocks


def _thread_use(intervals: pd.DataFrame) -> dict:
    """``cpu_threads`` and ``thread_utilisation``: the process's CPU seconds over threads × wall
    seconds of the launches after the first output interval (1.0: every thread stepped all
    the time; Taichi's idle threads sleep). None off the CPU or without such launches."""
    from .backend import cpu_threads
    threads, wall = cpu_threads(), float(intervals["wall"].sum())
    use = float(intervals["cpu"].sum()) / (threads * wall) if threads and wall > 0 else None
    return dict(cpu_threads=threads, thread_utilisation=use)


def _series_available(available: np.ndarray) -> np.ndarray:
    """Availability of the series columns: the channels', then each envelope's channel's."""
    env = np.stack([available[:, OUTPUT_NAMES.index(c)] for c in ENVELOPE_CHANNELS], axis=1)
    return np.concatenate([available, env], axis=1)


def _recorded(rec: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(n, n_times): which output times an instance reached. It records at its own time: on
    the output time or up to one step past it (the output schedule never shortens a step);
    a failed instance stops before it, and its frozen samples after the failure are dropped."""
    return rec[:, :, 0] >= times[None, :] - 1e-9 * max(1.0, times[-1])


def _table(frames: np.ndarray, keep: np.ndarray, columns) -> pd.DataFrame:
    """A wide table of frames (n, n_times, columns): one row per instance and kept time."""
    n, n_times = keep.shape
    ts = pd.DataFrame(frames.reshape(-1, frames.shape[2]), columns=list(columns))
    ts.insert(0, "instance", np.repeat(np.arange(n), n_times))
    return ts[keep.reshape(-1)].reset_index(drop=True)


def _summary(eng, params, labels, rec: np.ndarray, ts: pd.DataFrame, t_end: float, available: np.ndarray,
             wear: np.ndarray) -> pd.DataFrame:
    """Parameters, status, counters, final values and metrics, one row per instance."""
    from .enums import FailReason, Status
    st = eng.state
    has = _model_has(eng.model)
    n = len(params)
    status = st.status.to_numpy()[:n]
    summary = table_from_instances(params)
    summary.insert(0, "model", labels)
    summary.insert(0, "instance", np.arange(n))
    summary["status"] = [Status(s).name.lower() for s in status]
    summary["fail_reason"] = [FailReason(r).name.lower() for r in st.reason.to_numpy()[:n]]
    summary["fail_time"] = np.where(status == Status.FAILED, st.fail_time.to_numpy()[:n], np.nan)
    summary["steps"] = st.step_count.to_numpy()[:n]
    summary["rejected_steps"] = st.reject_count.to_numpy()[:n]
    summary["newton_iterations"] = st.newton_count.to_numpy()[:n]
    summary["newton_per_step"] = summary["newton_iterations"] / np.maximum(summary["steps"], 1)
    summary["jacobian_factorizations"] = st.jac_count.to_numpy()[:n]
    final = rec[:, -1, :]            # the last frame is the final state
    for k, name in enumerate(OUTPUT_NAMES[1:], start=1):
        summary[f"final_{name}"] = final[:, k]
    mets = st.metric_max.to_numpy()[:n]
    for k, name in enumerate(METRIC_NAMES):
        summary[f"max_abs_{name}"] = mets[:, k]
    # running maxima of a channel the model lacks are NaN too
    for name, col, _offset, _late in TABLE.metric_plan:
        summary.loc[~available[:, OUTPUT_NAMES.index(col)], f"max_abs_{name}"] = np.nan
    for col in (c.name for c in TABLE.channels if c.series_max):
        summary[f"max_{col}"] = ts.groupby("instance")[col].max().reindex(range(n)).to_numpy()
    # clearance joint: impacts, slip and the deepest wear (body frame, angle from body +x)
    clear = has["clearance"]
    angles = wear_bin_angles_deg(wear.shape[1])
    summary["impacts"] = np.where(clear, st.impact_count.to_numpy()[:n], np.nan)
    summary["slip_distance"] = np.where(clear, st.slip_total.to_numpy()[:n], np.nan)
    summary["max_wear_depth"] = np.where(clear, wear.max(axis=1), np.nan)
    summary["wear_peak_angle_deg"] = np.where(clear & (wear.max(axis=1) > 0), angles[wear.argmax(axis=1)], np.nan)
    summary["wear_volume"] = np.where(clear, wear_volume(eng.model.sleeve_wear.to_numpy()[:n], wear,
                                                         np.array([p.joint.sleeve_radius for p in params]),
                                                         np.array([p.wear.hinge_length for p in params])), np.nan)
    work = st.work.to_numpy()[:n]
    for k, name in enumerate(WORK_NAMES):
        summary[name] = np.where(has[TABLE.needs(name)], work[:, k], np.nan)
    # the late window never opened: no value rather than a zero
    never = eng.model.encoded("metrics_late_window_start") > t_end
    late_cols = [f"max_abs_{m}" for m, _source, _offset, late in TABLE.metric_plan if late]
    summary.loc[never, late_cols] = np.nan
    # an instance that failed before its first output time recorded nothing but its initial
    # state: its metrics are unknown (NaN), not the initial state's zeros
    later = ts.loc[ts["t"] > 0, "t"]
    first_out = float(later.min()) if len(later) else t_end
    nodata = (status == Status.FAILED) & (st.fail_time.to_numpy()[:n] < first_out)
    if nodata.any():
        result_cols = list(dict.fromkeys([c for c in summary.columns if c.startswith(("final_", "max_"))]
                                         + [r.name for r in TABLE.results if r.needs is not None]))
        summary[result_cols] = summary[result_cols].astype(float)
        summary.loc[nodata, result_cols] = np.nan
    return summary


def wear_volume(sleeve: np.ndarray, wear: np.ndarray, sleeve_radius, hinge_length) -> np.ndarray:
    """Volume of the wear ``wear`` (n, bins) [m] deposited on the sleeve ``sleeve`` (its profile
    when the run started, n × bins) [m³]: each bin's depth over its arc (R_s + w_k)·Δφ and the
    hinge length L, as kernels/wear.py deposits it (so it is K_W/H · normal_work to round-off)."""
    bins = wear.shape[1]
    r = np.asarray(sleeve_radius, float)[:, None] + sleeve
    return np.asarray(hinge_length, float) * (2 * np.pi / bins) * np.sum(r * wear, axis=1)


def wear_bin_angles_deg(bins: int) -> np.ndarray:
    """Centre angles of the sleeve's wear bins [deg], body frame, from −180°."""
    return np.degrees(-np.pi + (np.arange(bins) + 0.5) * 2 * np.pi / bins)


def _wear_profiles(eng, wear: np.ndarray) -> pd.DataFrame:
    """instance, angle_deg, wear_depth [deg, m] of every clearance-joint instance."""
    n = eng.model.n_active
    clear = _model_has(eng.model)["clearance"]
    angles = wear_bin_angles_deg(wear.shape[1])
    rows = [pd.DataFrame({"instance": i, "angle_deg": angles, "wear_depth": wear[i]}) for i in range(n) if clear[i]]
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=["instance", "angle_deg", "wear_depth"])
