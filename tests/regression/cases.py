"""The regression cases: every preset over a short span, plus variants that reach the code
paths a 1.5 s run of the presets would not (the sunrise flux inside the span, the dense
reference solver, full Newton without Jacobian reuse).

The golden tables hold what each case gives — its results (the summary's columns of
:data:`tisolar.channels.TABLE`, no parameters: a case is named, its parameters are its preset
and overrides here) and samples of its time series — as this code produced them, with the
platform that produced them. On that platform the test asks for them bit for bit; on another
(another CPU's instruction set, Taichi or NumPy) within each quantity's stated tolerance
(``golden_tolerance.parquet``, measured by ``update_golden.py``). ``REFERENCE`` says from which
commit and why; ``update_golden.py`` regenerates them and prints what moved. Tests never do.
"""
from __future__ import annotations

from tisolar import preset_names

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
    # 2026-12-17 (fourth session): the tables hold results and series only (no parameters), with the
    # platform that made them and a tolerance per case and quantity for other platforms. Converted
    # from the previous tables with every value unchanged; the code after the move into wings and the
    # channel table reproduced the previous tables bit for bit. Then: `impacts` of a fixed or ideal
    # joint is NaN (it was 0), like every other clearance result; nothing else moved.
    # 2026-12-17 (fifth session): the ANCF curvature's |r′|⁻³ as 1/(a·√a) instead of a ** -1.5
    # (pow, a libm call per Gauss point; the panel's residual ≈ 1.4× faster, a step 1.12–1.27×,
    # docs/performance.md). Every case moved by round-off amplified by the latch and the
    # rattling, and every quantity of every case stayed within the previous table's measured
    # tolerances (checked against them before regenerating: 0 of the results and 0 of the
    # series outside). Output times stepped through in blocks (one launch) and the option
    # integrator.newton_stop reproduced the previous table bit for bit before that.
    # 2026-12-18: the structured re-solve multiplies by the explicit inverses of the
    # diagonal blocks (D̃_k⁻¹ and the root block's) for factors that outlive the step that
    # built them, instead of substituting through their LUs (kernels/linalg.py): round-off
    # in those solves. Steps, iterations and factorisations of every fixed-step case are
    # unchanged; two adaptive clearance cases took other iterates through the rattling
    # (CJ-T 13143 → 13140 Newton iterations, 1994 → 1996 factorisations; CJ-M+continuous-
    # step 2483 → 2484 accepted and 542 → 544 rejected steps), within their tolerances.
    # Checked against the previous tables before regenerating: 0 of the series and, of the
    # results, one quantity of two cases outside — final_control_force_y of III and IJ-T
    # (the same motion), 1.9e-12 relative against a tolerance at its floor, 1e-12 of its
    # scale, which neither perturbation had moved; the controller's y force is a gain times
    # the body's small y offset, and final_body_y moved 5e-13 relative, within its tolerance.
    # 2026-12-18 (second session): a spare factorisation, the last one built for another step
    # size (LinearSystem.take_factors_for): an adaptive step that moves between two rungs of
    # its ladder and back reuses each rung's factors instead of rebuilding them. Every fixed-
    # step case unchanged bit for bit; the five clearance cases with Jacobian reuse take other
    # Newton iterates (factorisations 1996 → 367 in CJ-T, 921 → 354 in CJ-T-M; Newton
    # iterations +0.5 to +9 %) and, through the rattling, other trajectories: 5 results and 8
    # series quantities of CJ-T-M+sun, CJ-T-M and CJ-T outside the previous tolerances, which
    # are round-off's. Against a run of the same case at error_tol / 100 (a session script: the
    # five cases and their error_tol / 100 twins in one simulate call, on each version of the
    # code, max |Δ| of each series over the 1.5 s) they are as accurate as before: deploy_angle within 7.5e-6 … 1.7e-5 rad (before 1.1e-5 … 1.5e-5), tip_y_rel
    # within 3.8e-6 … 2.6e-5 m (before 4.1e-6 … 1.6e-5), the clearance integration error.
    "commit": "a spare factorisation for the adaptive step's other rung",
    "date": "2026-12-18",
    "why": "the adaptive clearance cases reuse the factors of the last other step size: other Newton iterates, "
           "other rattling within the integration error; the fixed-step cases unchanged bit for bit",
}


PERTURBATIONS = {
    "body mass +4 ulp": {"body.mass": lambda v: v * (1 + 4 * 2.0 ** -52)},
    "Newton tolerance / 2": {"integrator.newton_tol": lambda v: v / 2},
}
"""What another platform's arithmetic can do to a case, imitated on this one: a round-off-sized
change of one input (the arithmetic order of another compiler perturbs every operation by that
much), and a Newton iterate more or less (a perturbed residual may cross the tolerance one
iteration earlier or later). Each quantity's tolerance is :data:`TOLERANCE_FACTOR` × the largest
change either makes to it, per case, at least :data:`TOLERANCE_FLOOR` of its scale."""

TOLERANCE_FACTOR = 10.0
TOLERANCE_FLOOR = 1e-12
"""Relative to the quantity's largest magnitude in the case (round-off itself)."""


def platform_key() -> dict:
    """What decides the arithmetic bit for bit: CPU architecture and the vector extensions LLVM
    targets, the OS, Taichi (a fork named before its version) and NumPy."""
    import platform

    import numpy as np
    import taichi as ti
    flags = set()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    ext = [f for f in ("avx", "avx2", "fma", "avx512f", "avx512vl", "neon", "asimd") if f in flags]
    return {"machine": platform.machine(), "system": platform.system(), "cpu_extensions": " ".join(ext),
            "taichi": ("" if ti.__name__ == "taichi" else ti.__name__ + " ")
            + (".".join(map(str, ti.__version__)) if isinstance(ti.__version__, tuple) else str(ti.__version__)),
            "numpy": np.__version__}


def golden_columns(table=None) -> tuple[list[str], list[str]]:
    """The result columns and the series columns the golden tables hold, from the channel table."""
    from tisolar.channels import TABLE
    table = table or TABLE
    return list(table.summary_columns), ["t"] + [c for c in table.series_names if c != "t"]


def cases() -> dict[str, tuple[str, dict]]:
    """Case name → (preset, overrides)."""
    out = {name: (name, {}) for name in preset_names()}
    out.update(VARIANTS)
    return out


def run_cases(perturb: dict | None = None):
    """Run every case as one batch; return (results, sampled series), each with a ``case``
    column first and the :func:`golden_columns`. ``perturb``: parameter → function of its value
    (one of :data:`PERTURBATIONS`)."""
    import numpy as np

    from tisolar import preset
    from tisolar import simulate
    names = list(cases())
    params = []
    for p, ov in cases().values():
        ov = dict(ov)
        if perturb:
            base = preset(p, ov)
            for path, f in perturb.items():
                sec, name = path.split(".")
                ov[path] = f(getattr(getattr(base, sec), name))
        params.append(preset(p, ov))
    res = simulate(params, t_end=T_END, output_dt=OUTPUT_DT, names=names)
    result_cols, series_cols = golden_columns()
    summary = res.summary[result_cols].copy()
    summary.insert(0, "case", names)
    ts = res.timeseries.copy()
    k = ts.groupby("instance").cumcount()
    last = ts.groupby("instance")["t"].transform("max") == ts["t"]
    ts = ts[(k % SAMPLE_EVERY == 0) | last].reset_index(drop=True)
    cases_of = np.array(names)[ts["instance"].to_numpy()]
    ts = ts[series_cols].copy()
    ts.insert(0, "case", cases_of)
    return summary.reset_index(drop=True), ts
