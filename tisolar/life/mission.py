"""Wear over a mission: duty cycles on a worn sleeve, their wear extrapolated over many cycles.

Each instance (one hinge of a study) repeats, update after update:

1. simulate one **duty cycle** (by default the base model over ``t_end``: the manoeuvre and
   the sunrise) from the same initial state, with the sleeve worn by the profile W reached
   so far (the contact meets it, :mod:`tisolar.sim.kernels.worn`);
   The contact meets W within the pin's curvature (``conformity_margin``).
2. take the cycle's wear profile ΔW and **extrapolate** it over N cycles,
   N = ⌊β c / max ΔW⌋ bounded to [1, cycles left], so that the profile changes by at most
   the fraction β (``max_update_fraction``) of the clearance c per update;
3. W ← W + N ΔW, cycles ← cycles + N,

until the mission's cycle count. This is the iterative wear scheme of the wear literature
(geometry update with cycle extrapolation; Mukras et al. 2010, Flores 2009) with explicit
Euler in the cycle count: its error shrinks with β (validation record
``life_extrapolation_convergence``). Every cycle restarts from the same initial state, so
instances stay independent and an update is resumable from (W, cycles) alone: each update
is a checkpoint. Only the sleeve wears (the pin is hardened steel, the sleeve brass; Archard's
H is the softer surface's hardness). docs/wear.md.
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..channels import TABLE
from ..io.files import write_parquet
from .checkpoints import read_checkpoint, write_checkpoint
from ..study.spec import LifeError

__all__ = ["LifeSettings", "LifeResult", "LifeError", "extrapolate_wear", "run_life", "CYCLE_COLUMNS"]


@dataclass(frozen=True)
class LifeSettings:
    """How a mission is extrapolated.

    Attributes:
        cycles: the mission's duty cycles (e.g. 1e5 sunrises with a manoeuvre each) [-].
        max_update_fraction: β, the most the wear profile may change in one update, as a
            fraction of the instance's clearance [-].
        max_updates: the most updates an instance may take (a guard: the mission needs about
            (final depth)/(β c) of them) [-].
        smoothing_deg: σ of the periodic Gaussian that smooths a cycle's wear increment
            before it is extrapolated [deg] (0: none). One cycle's impacts are one sample of
            a chaotic sequence (single impacts scatter ±10 %, docs/clearance.md): their
            bin-scale pattern does not repeat from cycle to cycle, and multiplied by 10⁴–10⁵
            cycles it would carve a comb the pin — nearly as wide as the sleeve — cannot
            follow. The smoothing keeps the worn area (docs/wear.md).
        conformity_margin: the contact of each duty cycle meets the worn profile smoothed
            (area kept) by the least σ for which the sleeve curves at most (1 − margin) as
            much as the pin allows, w″ ≥ −(1 − margin)(c + w): a groove cut by the pin is no
            more curved than the pin, and at that limit the contact point is indeterminate
            (:func:`limit_curvature`); the wear record keeps Archard's increments [-].
    """
    cycles: float
    max_update_fraction: float = 0.01
    max_updates: int = 200
    smoothing_deg: float = 5.0
    conformity_margin: float = 0.5

    def __post_init__(self):
        for name, v, lo in (("cycles", self.cycles, 1), ("max_update_fraction", self.max_update_fraction, 0)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not v > 0 or v < lo:
                raise LifeError(f"life.{name} = {v!r} is invalid: a finite number >= {lo} (and > 0) is required")
        if self.max_update_fraction > 0.5:
            raise LifeError(f"life.max_update_fraction = {self.max_update_fraction!r}: at most 0.5 of the clearance "
                            "per update (the extrapolation is explicit; 0.01 is the default)")
        if isinstance(self.smoothing_deg, bool) or not isinstance(self.smoothing_deg, (int, float)) \
                or not math.isfinite(self.smoothing_deg) or not 0 <= self.smoothing_deg <= 90:
            raise LifeError(f"life.smoothing_deg = {self.smoothing_deg!r} is invalid: 0 … 90 degrees")
        if isinstance(self.conformity_margin, bool) or not isinstance(self.conformity_margin, (int, float)) \
                or not 0 < self.conformity_margin <= 1:
            raise LifeError(f"life.conformity_margin = {self.conformity_margin!r} is invalid: (0, 1] is required")
        if isinstance(self.max_updates, bool) or not isinstance(self.max_updates, int) or self.max_updates < 1:
            raise LifeError(f"life.max_updates = {self.max_updates!r} is invalid: an integer >= 1 is required")


CYCLE_COLUMNS = ("status", "fail_reason", *TABLE.life_columns, "attitude_max_after_settle",
                 "attitude_rms_after_settle", "attitude_jitter_after_settle", "tip_rms_after_settle", "impacts",
                 "slip_distance")
"""Metrics of each simulated duty cycle kept in the updates table (when the cycle has them; the
running maxima are the channels marked ``life`` in :data:`tisolar.channels.CHANNELS`);
``attitude_jitter_after_settle`` is the standard deviation of body θ about its mean for
t ≥ settle_time [rad] (the RMS of |θ| also holds the controller's steady offset)."""


def smooth_profile(profile: np.ndarray, sigma_deg: float) -> np.ndarray:
    """Periodic Gaussian smoothing of profiles (…, bins) with σ [deg]; keeps each profile's sum
    (the worn area) and its non-negativity."""
    prof = np.asarray(profile, float)
    if sigma_deg <= 0:
        return prof.copy()
    bins = prof.shape[-1]
    k = np.fft.rfftfreq(bins, d=1.0 / bins)                  # cycles per revolution
    sigma = math.radians(sigma_deg)
    gain = np.exp(-0.5 * (sigma * k) ** 2)                    # the Fourier transform of the periodic Gaussian
    out = np.fft.irfft(np.fft.rfft(prof, axis=-1) * gain, n=bins, axis=-1)
    return np.maximum(out, 0.0) * (prof.sum(axis=-1, keepdims=True) / np.maximum(
        np.maximum(out, 0.0).sum(axis=-1, keepdims=True), 1e-300))


def curvature_excess(profile: np.ndarray, clearance, margin: float) -> np.ndarray:
    """max over the bins of −w″ − (1 − margin)(c + w) [m] for profiles (n, bins) as the
    contact's B-spline sees them (w″ at the bin centres, where its extremes lie): > 0 where
    the worn sleeve curves more than a pin of radius R_s − c·margin… allows (docs/wear.md)."""
    prof = np.asarray(profile, float)
    h = 2 * math.pi / prof.shape[-1]
    w = (np.roll(prof, 1, -1) + 4 * prof + np.roll(prof, -1, -1)) / 6
    w2 = (np.roll(prof, 1, -1) - 2 * prof + np.roll(prof, -1, -1)) / h ** 2
    c = np.asarray(clearance, float).reshape(-1, 1) if prof.ndim == 2 else float(clearance)
    return (-w2 - (1 - margin) * (c + w)).max(axis=-1)


def limit_curvature(profile: np.ndarray, clearance: float, margin: float) -> tuple[np.ndarray, float]:
    """The profile smoothed (periodic Gaussian, area kept) by the least σ [deg] for which no
    bin curves more than the pin allows with the stated margin: w″ ≥ −(1 − margin)(c + w).

    The pin cuts the groove, so a worn sleeve cannot be more curved than the pin (radius of
    curvature R_s + w + w″ ≥ R_p); a groove at that limit is conforming and its contact point
    indeterminate. ``margin`` keeps the worn surface that fraction of the clearance less
    curved, where the single-point contact stays well posed. Returns (profile, σ)."""
    prof = np.asarray(profile, float)
    if curvature_excess(prof, clearance, margin) <= 0:
        return prof.copy(), 0.0
    lo, hi = 0.0, 90.0
    for _ in range(40):                    # bisection on σ to 90°/2⁴⁰
        mid = 0.5 * (lo + hi)
        if curvature_excess(smooth_profile(prof, mid), clearance, margin) <= 0:
            hi = mid
        else:
            lo = mid
    return smooth_profile(prof, hi), hi


def extrapolate_wear(cycle: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, list[dict]]],
                     clearance: np.ndarray, bins: int, settings: LifeSettings, *, state=None,
                     on_update: Callable[[dict], None] | None = None) -> dict:
    """The extrapolation loop, for any duty cycle.

    Args:
        cycle: ``cycle(active, W)`` → (ΔW (len(active), bins) [m], one dict of metrics per
            active instance, with ``status``): one duty cycle of the instances ``active``
            (indices) on the sleeves ``W`` (len(active), bins) [m].
        clearance: (n,) nominal clearances c [m].
        state: a checkpoint to continue from (``W``, ``cycles``, ``updates``, ``failed``,
            ``rows`` and ``profiles``, the profile after each row's update).
        on_update: called with the state after every update (the checkpoint writer).

    Returns the final state: ``W`` (n, bins), ``cycles`` (n,), ``updates`` (n,), ``failed``
    (n,), ``rows`` (one dict per instance and update) and ``profiles`` (W after each row).
    """
    c = np.asarray(clearance, float)
    n = len(c)
    if state is None:
        state = dict(W=np.zeros((n, bins)), cycles=np.zeros(n), updates=np.zeros(n, int),
                     failed=np.zeros(n, bool), rows=[], profiles=[])
    W, done, upd, failed, rows = state["W"], state["cycles"], state["updates"], state["failed"], state["rows"]
    target = float(settings.cycles)
    while True:
        active = np.nonzero((done < target) & ~failed & (upd < settings.max_updates))[0]
        if not len(active):
            break
        # the contact meets the worn profile within the pin's curvature; the wear record W
        # keeps Archard's increments as they are
        geo = [limit_curvature(W[i], c[i], settings.conformity_margin) for i in active]
        raw, metrics = cycle(active, np.array([g[0] for g in geo]).reshape(len(active), -1))
        raw = np.asarray(raw, float)
        dW = smooth_profile(raw, settings.smoothing_deg)
        peak = dW.max(axis=1)
        for j, i in enumerate(active):
            ok = metrics[j].get("status", "finished") == "finished" and np.all(np.isfinite(dW[j]))
            left = target - done[i]
            if not ok:
                n_upd = 0.0
                failed[i] = True
            elif peak[j] > 0:
                n_upd = float(min(left, max(1.0, math.floor(settings.max_update_fraction * c[i] / peak[j]))))
            else:
                n_upd = left                    # a cycle that does not wear: the rest of the mission at once
            depth0 = float(W[i].max())
            sigma = geo[j][1]
            if ok:
                W[i] += n_upd * dW[j]
            rows.append(dict(instance=int(i), update=int(upd[i]), cycles_start=float(done[i]),
                             cycles_in_update=n_upd, cycles_end=float(done[i] + n_upd),
                             wear_depth_start=depth0, contact_depth_start=float(geo[j][0].max()),
                             effective_clearance_start=float(c[i] + geo[j][0].max()),
                             cycle_wear_depth=float(peak[j]), cycle_wear_depth_raw=float(raw[j].max()),
                             wear_depth_end=float(W[i].max()),
                             contact_smoothing_deg=sigma,
                             **{k: v for k, v in metrics[j].items() if k in CYCLE_COLUMNS}))
            state["profiles"].append(W[i].copy())
            done[i] += n_upd
            upd[i] += 1
        if on_update is not None:
            on_update(state)
    return state


@dataclass
class LifeResult:
    """``updates`` (one row per instance and update: cycles, depths, effective clearance and
    the duty cycle's metrics), ``profiles`` (instance, update, cycles_end, angle_deg,
    wear_depth: Archard's record after each update, contact_depth: the same within the pin's
    curvature, which the next cycle's contact meets), ``summary`` (per instance: its parameters,
    the mission's wear, and how wear rate and jitter grew from the first cycle to the last)."""
    updates: pd.DataFrame
    profiles: pd.DataFrame
    summary: pd.DataFrame
    metadata: dict
    wall_time: float = 0.0
    files: dict = field(default_factory=dict)

    def save(self, out_dir, finish: Callable[["LifeResult"], object] | None = None) -> dict[str, Path]:
        """Write the three tables (and, with ``finish``, the reductions it writes) as the folder's
        one result, with its manifest (:mod:`tisolar.io.manifest`)."""
        from ..io.manifest import write_result
        out = Path(out_dir)
        names = ("updates", "profiles", "summary")

        def write():
            files = {name: write_parquet(getattr(self, name), out / f"life_{name}.parquet", self.metadata)
                     for name in names}
            if finish is not None:
                finish(self)
            return files
        return write_result(out, "life", write, {name: getattr(self, name) for name in names},
                            identity=self.metadata.get("fingerprint"))


def _cycle_runner(study, instances, arch, progress, stream):
    """The duty cycle of a study's instances: :func:`tisolar.simulate` over ``t_end`` on the
    given sleeves, then the wear profile and the cycle metrics."""
    from ..sim.runner import simulate
    from ..study.tables import instance_metrics

    def cycle(active, W):
        res = simulate([instances[i] for i in active], t_end=study.t_end, output_dt=study.output_dt, arch=arch,
                       sleeve_wear=W, names=[str(study.name)] * len(active))
        s = res.summary
        m = instance_metrics(res.timeseries, settle_time=study.settle_time,
                             attitude_threshold=study.attitude_threshold,
                             settle_by=study.settle_by if study.settle_by is not None else study.t_end)
        s = s.merge(m, on="instance", how="left")
        ts = res.timeseries
        late = ts[ts["t"] >= study.settle_time]
        s["attitude_jitter_after_settle"] = late.groupby("instance")["body_theta"].std(ddof=0).reindex(
            s["instance"]).to_numpy()
        prof = res.wear_profiles
        dW = np.zeros_like(W)
        for j, (_, g) in enumerate(prof.groupby("instance", sort=True)):
            dW[j] = g["wear_depth"].to_numpy()
        rows = [{k: r[k] for k in CYCLE_COLUMNS if k in s.columns} for r in s.to_dict("records")]
        if progress:
            stream.write(f"[tisolar life] cycle of {len(active)} instances: {res.wall_time:.1f} s wall\n")
            stream.flush()
        return dW, rows
    return cycle


def _fingerprint(study, settings: LifeSettings) -> str:
    import hashlib
    blob = json.dumps(dict(study=study.fingerprint(), life=asdict(settings)), sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def run_life(study, settings: LifeSettings, *, arch: str | None = None, out_dir=None, resume: bool = False,
             progress: bool = True, stream=None, force: bool = False, cycle=None,
             finish: Callable[["LifeResult"], object] | None = None) -> LifeResult:
    """Run a life study: the instances of ``study`` (an :class:`tisolar.study.ensemble.EnsembleStudy`
    whose ``t_end`` is the duty cycle's duration) over ``settings.cycles`` cycles.

    With ``out_dir`` the folder is held for the run and every update is a checkpoint
    (``out_dir/life/``); ``resume=True`` continues from the latest one (same study and
    settings only). ``cycle`` replaces the simulated duty cycle (see :func:`extrapolate_wear`);
    ``finish`` is called with the result while the folder is still held (maps, plots).
    """
    stream = stream or sys.stderr
    t0 = time.perf_counter()
    study.validate()
    instances = study.instances()
    kinds = {p.joint.kind for p in instances}
    if kinds != {"clearance"}:
        raise LifeError(f"a life study needs clearance joints (joint.kind = 'clearance'); got {sorted(kinds)}")
    bins = instances[0].wear.bin_count
    clearance = np.array([p.joint.clearance for p in instances])
    fp = _fingerprint(study, settings)
    holder = None
    state = None
    ckpt = None
    if out_dir is not None:
        from ..io.outdir import OutDir
        out = Path(out_dir)
        holder = OutDir(out, "life", identity=fp, force=force).acquire(name=study.name, mark=False)
    try:
        if holder is not None:
            from ..io.manifest import Manifest
            ckpt = out / "life"
            if ckpt.is_dir() and any(ckpt.glob("update_*")):
                if not resume:
                    raise LifeError(f"{ckpt} holds the checkpoints of an earlier run: pass --resume to continue "
                                    "it, or choose another --out")
                state = read_checkpoint(ckpt, fp, len(instances), bins, stream)
                if state is not None and progress:
                    stream.write(f"[tisolar life] resuming after {int(state['updates'].max())} updates\n")
            holder.write_marker(study.name)
            ckpt.mkdir(exist_ok=True)
            Manifest(out, "life", fp).begin(Manifest.read_replaceable(out))
        run_cycle = cycle or _cycle_runner(study, instances, arch or study.arch, progress, stream)

        def on_update(st):
            if ckpt is not None:
                write_checkpoint(ckpt, st, fp, bins)
            if progress:
                frac = np.minimum(st["cycles"] / settings.cycles, 1).mean()
                stream.write(f"[tisolar life] update {int(st['updates'].max())}: {frac:.1%} of the mission "
                             f"(mean), deepest wear {st['W'].max():.3g} m, {time.perf_counter() - t0:.0f} s\n")
                stream.flush()
        state = extrapolate_wear(run_cycle, clearance, bins, settings, state=state, on_update=on_update)
        res = _result(study, settings, instances, state, bins, fp, time.perf_counter() - t0)
        if out_dir is not None:
            res.files = res.save(out_dir, finish)
        elif finish is not None:
            finish(res)
        return res
    finally:
        if holder is not None:
            holder.release()


def _result(study, settings, instances, state, bins, fp, wall) -> LifeResult:
    from ..params.table import table_from_instances
    from ..sim.provenance import provenance
    from ..sim.runner import wear_bin_angles_deg
    updates = pd.DataFrame(state["rows"]).sort_values(["instance", "update"], kind="stable").reset_index(drop=True)
    angles = wear_bin_angles_deg(bins)
    W = state["W"]
    rows = pd.DataFrame(state["rows"])
    P = np.array(state["profiles"]).reshape(-1, bins)
    clear = np.array([p.joint.clearance for p in instances])
    margin = settings.conformity_margin
    G = np.array([limit_curvature(P[k], clear[i], margin)[0] for k, i in enumerate(rows["instance"])]).reshape(-1, bins)
    profiles = pd.DataFrame({"instance": np.repeat(rows["instance"].to_numpy(), bins),
                             "update": np.repeat(rows["update"].to_numpy(), bins),
                             "cycles_end": np.repeat(rows["cycles_end"].to_numpy(), bins),
                             "angle_deg": np.tile(angles, len(rows)), "wear_depth": P.reshape(-1),
                             "contact_depth": G.reshape(-1)})
    profiles = profiles.sort_values(["instance", "update"], kind="stable").reset_index(drop=True)
    summary = table_from_instances(instances)
    summary.insert(0, "instance", np.arange(len(instances)))
    for col in study.params.columns:          # the user's own columns, as given
        if col not in summary.columns:
            summary[col] = study.params[col].to_numpy()
    g = updates.groupby("instance", sort=True)
    first, last = g.first(), g.last()
    summary["mission_cycles"] = state["cycles"]
    summary["updates"] = state["updates"]
    summary["life_status"] = np.where(state["failed"], "failed",
                                      np.where(state["cycles"] >= settings.cycles, "finished", "max_updates"))
    summary["life_wear_depth"] = W.max(axis=1)
    # each instance's last row holds its final profile: its contact depth is that row's
    last_row = rows.reset_index(drop=True).groupby("instance")["update"].idxmax().reindex(range(len(W)))
    final_contact = G[last_row.to_numpy()].max(axis=1)
    summary["life_contact_depth"] = final_contact
    summary["life_effective_clearance"] = summary["joint.clearance"] + final_contact
    summary["wear_rate_growth"] = (last["cycle_wear_depth"] / first["cycle_wear_depth"]).reindex(summary["instance"]).to_numpy()
    for col in ("attitude_jitter_after_settle", "attitude_rms_after_settle", "max_abs_contact_force"):
        if col in updates.columns:
            summary[f"{col}_first"] = first[col].reindex(summary["instance"]).to_numpy()
            summary[f"{col}_last"] = last[col].reindex(summary["instance"]).to_numpy()
            summary[f"{col}_growth"] = summary[f"{col}_last"] / summary[f"{col}_first"]
    meta = dict(provenance(arch=study.arch), study=study.name, fingerprint=fp, duty_cycle_s=study.t_end,
                life=asdict(settings), wall_time_s=wall)
    return LifeResult(updates=updates, profiles=profiles, summary=summary, metadata=meta, wall_time=wall)
