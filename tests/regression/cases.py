"""The regression cases: every preset over a short span, plus variants that reach the code
paths a 1.5 s run of the presets would not (the sunrise flux inside the span, the dense
reference solver, full Newton without Jacobian reuse).

The golden table (``golden.parquet``) holds each case's summary and samples of its time
series as this code produced them; ``update_golden.py`` regenerates it and ``REFERENCE``
says from which commit and why. Tests never regenerate it.
"""
from __future__ import annotations

from tisolar.params import preset_names

T_END = 1.5
"""Simulated span of every case [s]: the manoeuvre's force acts from 0 to 1.2 s."""

OUTPUT_DT = 0.05
SAMPLE_EVERY = 3
"""Time-series frames kept in the table: every third output frame (and the last)."""

VARIANTS = {
    "I+sun": ("I", {"thermal.sunrise_time": 0.0}),
    "IJ-T-M+sun": ("IJ-T-M", {"thermal.sunrise_time": 0.0}),
    "CJ-T-M+sun": ("CJ-T-M", {"thermal.sunrise_time": 0.0}),
    "IJ-T-M+sun+dense": ("IJ-T-M", {"thermal.sunrise_time": 0.0, "integrator.linear_solver": "dense"}),
    "IJ-T-M+sun+single-rate": ("IJ-T-M", {"thermal.sunrise_time": 0.0, "thermal.step": 0.0}),
    "CJ-M+full-newton": ("CJ-M", {"integrator.jacobian_reuse": False}),
    "CJ-M+continuous-step": ("CJ-M", {"integrator.step_ratio": 1.0}),
}

REFERENCE = {
    # 2026-12-13: first table (commit 1de7c54), produced before the integrator was split
    # into its physics (issue 14); the split reproduced it bit for bit.
    # 2026-12-14: the time series moved onto the common output grid with envelopes of the
    # impulsive channels (issue 13). Summary unchanged bit for bit; the time series of the
    # fixed-step cases (whose steps end on the grid) unchanged bit for bit; the adaptive
    # (clearance) cases now interpolated between their own steps onto the grid times
    # (their samples used to sit up to 0.8 ms past them); three peak_* columns added.
    # 2026-12-14: multirate thermal (issue 12): the FEM columns advance on their own step
    # (thermal.step = 10 ms by default) with the loads interpolated. With thermal.step = 0
    # the code reproduced the previous table bit for bit (every column, summary and series);
    # the FEM cases now differ from it by the multirate error (tests/verification/
    # test_thermal.py bounds it), the others are unchanged bit for bit; the single-rate
    # reference is kept as the case IJ-T-M+sun+single-rate; the thermal.step column added.
    # Then: a step that lands on an output time (shortened by round-off) reuses the
    # factors built for the unshortened step instead of rebuilding them, so the output
    # schedule no longer changes the Newton iterates. The fixed-step cases change by the
    # Newton tolerance, amplified by the stiff latch (largest: final_latch_torque 2.5e-5
    # relative; deploy-angle deviations of Model I at round-off, 1e-14 rad); the adaptive
    # clearance cases and the dense-solver case unchanged bit for bit.
    # 2026-12-16: the clearance contact's tangent of an unworn sleeve by the chain rule
    # (kernels/contact.py add_contact_tangent) instead of central differences (issue 12).
    # The residual is unchanged; the iteration matrix of the clearance cases changes by the
    # differences' error (≤ 7e-7 of the block), so their Newton iterates and, through the
    # rattling, their trajectories differ; every other case unchanged bit for bit.
    # Then: the ANCF element tangent's rank-one parts summed on the upper triangle and
    # mirrored (exactly symmetric; 36 of 64 entries per Gauss point). The residual is
    # unchanged; the matrix entries below the diagonal change by round-off, so every
    # case's Newton iterates change at the tolerance level (the clearance cases, through
    # the rattling, by more); the converged states meet the same Newton tolerance.
    # 2026-12-16 (third session): the adaptive step on a ladder dt·2^-k
    # (integrator.step_ratio = 2, issue 12): the clearance cases take other (never larger)
    # steps than the controller proposes, so their trajectories differ; every other case
    # unchanged bit for bit; the step_ratio column added. The continuous controller is kept
    # as the case CJ-M+continuous-step, which reproduced the previous table's CJ-M row bit
    # for bit (every column but step_ratio) when this table was made.
    # 2026-12-17: Archard wear with the force law's own (Winkler) pressure, the volume kept
    # for any strip width (issue 24), and the energy ledger. Every dynamic column of every
    # case unchanged bit for bit (checked against the previous table before regenerating:
    # only max_wear_depth, final_wear_depth_max and the wear_depth_max series of the six
    # clearance cases differ); columns added: metrics.energy_balance, the work accumulators
    # (normal_work …), wear_volume and the energy channels' final/max columns (NaN with the
    # ledger off, the default).
    # Then: the cumulative channels impact_count and normal_work, and the parameter
    # thermal.coupling (issue 25): columns added, every other column unchanged bit for bit.
    "commit": "wear volume kept, one contact law; energy ledger (issue 24)",
    "date": "2026-12-17",
    "why": "Archard's increment from the Winkler pressure of the LN law, its share per bin integrated so that the "
           "volume is K_W/H·F_N·s for any strip; summary columns of the contact's work and the energy ledger",
}


def cases() -> dict[str, tuple[str, dict]]:
    """Case name → (preset, overrides)."""
    out = {name: (name, {}) for name in preset_names()}
    out.update(VARIANTS)
    return out


def run_cases():
    """Run every case as one batch; return (summary, sampled time series) as the golden
    table compares them."""
    import numpy as np

    from tisolar import preset
    from tisolar.runner import simulate
    names = list(cases())
    params = [preset(p, ov) for p, ov in cases().values()]
    res = simulate(params, t_end=T_END, output_dt=OUTPUT_DT, names=names)
    summary = res.summary.copy()
    ts = res.timeseries.copy()
    k = ts.groupby("instance").cumcount()
    last = ts.groupby("instance")["t"].transform("max") == ts["t"]
    ts = ts[(k % SAMPLE_EVERY == 0) | last].reset_index(drop=True)
    ts.insert(0, "case", np.array(names)[ts["instance"].to_numpy()])
    return summary, ts
