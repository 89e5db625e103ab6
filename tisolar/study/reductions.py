"""A finished study's reductions, as its study file asks for them: wear and stability maps,
settling-time maps and Monte Carlo statistics, as Parquet/CSV tables and plots."""
from __future__ import annotations

from pathlib import Path

from ..io.files import write_csv, write_parquet

__all__ = ["write_study_reductions"]


def design_rows(summary):
    """The rows of the study's own design: without its noise-floor replicates (the
    ``replicate_of`` column, :func:`tisolar.study.sensitivity.add_noise_replicates`)."""
    from ..params.table import REPLICATE_COLUMN
    if REPLICATE_COLUMN not in summary.columns:
        return summary
    return summary[summary[REPLICATE_COLUMN] < 0]


def random_members(spec, axes) -> bool:
    """Whether the members of a map's cells are random draws: the study samples ([sample]) and
    every other column it varies is one of the map's axes. Otherwise the members are a grid, and
    a spread, not a confidence interval, describes them."""
    from ..params.instance import column_path as _canonical
    from ..params.table import NON_PARAMETER_COLUMNS
    params = spec.study.params
    varied = {_canonical(c) for c in params.columns if c not in NON_PARAMETER_COLUMNS and params[c].nunique() > 1}
    varied -= {_canonical(c) for c in spec.sampled}
    return bool(spec.sampled) and varied <= {_canonical(a) for a in axes if a}


def write_study_reductions(spec, res, out: Path, target=None) -> list[Path]:
    """Maps, Monte Carlo tables and their plots for a finished study (over the design's own
    rows; the noise-floor replicates give only the noise floor); with ``target`` (the
    study's :class:`tisolar.study.analyses.PrecisionTarget`), its history ``mc_target.csv``."""
    files = []
    if target is not None:
        import pandas as pd
        target(res.summary)                  # the state the result ends in
        files.append(write_csv(pd.DataFrame(target.history), out / "mc_target.csv"))
    if len(getattr(res, "bands", [])):
        from ..io.plotting import plot_bands
        files.append(plot_bands(res.bands, out / "timeseries_bands.png"))
    return files + _maps_and_statistics(spec, res, out)


def in_run_order(s, output: str):
    """``output`` of the rows ``s`` in the design's run order (instance order), NaN where the
    run failed: what a Saltelli or Morris design's estimators read."""
    ordered = s.sort_values("instance")
    return ordered[output].where(ordered["status"] == "finished").to_numpy(float)


def _maps_and_statistics(spec, res, out: Path) -> list[Path]:
    from ..io.plotting import plot_distributions, plot_heatmap, plot_scatter_bands
    from .tables import group_stats, mc_statistics, stability_map, wear_map
    from ..io.units import axis_label
    files = []
    s = design_rows(res.summary)
    if not (s["status"] == "finished").any():
        import warnings

        from .spec import StudyWarning
        reasons = s["fail_reason"].value_counts()
        warnings.warn(StudyWarning(
            f"no instance of the study finished ({len(s)} failed: "
            + ", ".join(f"{k} {v}" for k, v in reasons.items()) + "); its maps, statistics and indices "
            "need finished instances and were not made (the summary says where each one stopped)"), stacklevel=2)
        return files
    if "wear" in spec.maps:
        m = spec.maps["wear"]
        value = m.get("value", "max_wear_depth")
        wm = wear_map(s, m["x"], m.get("y"), value, random_members=random_members(spec, [m["x"], m.get("y")]))
        files.append(write_parquet(wm, out / "wear_map.parquet", res.metadata))
        files.append(write_csv(wm, out / "wear_map.csv"))
        if m.get("y"):
            files.append(plot_heatmap(wm, m["x"], m["y"], "mean", out / "wear_map.png",
                                      label=f"mean {axis_label(value)}", title="wear map"))
        files.append(plot_scatter_bands(s, m["x"], value, out / "wear_vs_x.png", label=axis_label(value),
                                        band=f"10–90 % over {m['y']} and members" if m.get("y") else
                                        "10–90 % of the members"))
    if "stability" in spec.maps:
        m = spec.maps["stability"]
        random = random_members(spec, [m["x"], m["y"]])
        sm = stability_map(s, m["x"], m["y"], random_members=random)
        files.append(write_parquet(sm, out / "stability_map.parquet", res.metadata))
        files.append(write_csv(sm, out / "stability_map.csv"))
        files.append(plot_heatmap(sm, m["x"], m["y"], "fraction", out / "stability_map.png",
                                  label="fraction settled [-]", vmin=0.0, vmax=1.0,
                                  title=f"members with |θ| ≤ {spec.study.attitude_threshold:g} rad from "
                                        f"t ≤ {spec.study.settle_by if spec.study.settle_by is not None else spec.study.t_end:g} s "
                                        "to the end"))
        # the settling time itself, continuous, beside the yes/no fraction
        st = group_stats(s, [m["x"], m["y"]], "settling_time", random_members=random)
        # members that never settled (or failed) have no settling time: censored, not absent
        members = s.groupby([m["x"], m["y"]]).size().rename("members").reset_index()
        st = st.merge(members, on=[m["x"], m["y"]], how="right")
        st["count"] = st["count"].fillna(0).astype(int)
        st["censored"] = st["members"] - st["count"]
        files.append(write_csv(st, out / "settling_time_map.csv"))
        files.append(plot_heatmap(st, m["x"], m["y"], "mean", out / "settling_time_map.png",
                                  label="mean settling time [s]",
                                  title=f"time after which |θ| stays ≤ {spec.study.attitude_threshold:g} rad\n"
                                        "(mean over the members that got there; +k never: members that did not)"))
    if getattr(spec, "cells", None):
        # a sample crossed with a grid: its members are a sample of each cell, not of the study
        return files + _per_cell_statistics(spec, s, out)
    if spec.mc:
        cols = spec.mc.get("columns", ["max_wear_depth"])
        st = mc_statistics(s, cols, spec.mc.get("exceed"))
        files.append(write_csv(st, out / "mc_statistics.csv"))
        files.append(plot_distributions(s, cols, out / "mc_distributions.png", thresholds=spec.mc.get("exceed")))
        files += _convergence(s, cols, spec.mc.get("exceed"), out)
    floors = {}
    if spec.sampled:
        outputs = list(spec.mc.get("columns", [])) or list(spec.sensitivity.get("outputs", []))
        floors = _noise_floors(res.summary, outputs, out, files)
        files += _rank_measures(s, spec.sampled, outputs, out)
        if not spec.sensitivity:
            # a random sample ([sample]) gives first-order indices as well; a Saltelli
            # design's runs are not one random sample and have their own estimators
            files += _first_order(s, spec.sampled, outputs, out, floors)
    if spec.sensitivity:
        files += _sobol(s, spec.sensitivity, out, floors)
    if getattr(spec, "surrogate", None):
        from .analyses import write_surrogate
        files += write_surrogate(spec, s, out)
    return files


def _noise_floors(summary, outputs, out: Path, files: list) -> dict:
    """σ²_noise/V of every output from the study's replicate pairs (``noise_floor.csv``); {} for
    a study without replicates."""
    import pandas as pd

    from ..params.table import REPLICATE_COLUMN
    from .sensitivity import noise_floor
    if REPLICATE_COLUMN not in summary.columns or not (summary[REPLICATE_COLUMN] >= 0).any():
        return {}
    floors = {o: noise_floor(summary, o) for o in outputs}
    files.append(write_csv(pd.DataFrame([dict(output=o, **f) for o, f in floors.items()]), out / "noise_floor.csv"))
    return floors


def _with_floor(tab, floor: dict | None):
    """An index table with its output's noise-floor columns (NaN without replicates)."""
    import numpy as np
    for k in ("noise_floor", "noise_floor_low", "noise_floor_high"):
        tab[k] = (floor or {}).get(k, np.nan)
    tab["noise_pairs"] = int((floor or {}).get("noise_pairs", 0))
    return tab


def _convergence(s, cols, exceed, out: Path) -> list[Path]:
    """Every statistic's running estimate and interval with the sample count: was n enough?"""
    tab, png = convergence_figure(s, cols, exceed, out / "mc_convergence.png")
    return [write_csv(tab, out / "mc_convergence.csv"), png]


def convergence_figure(s, cols, exceed, path: Path):
    """The running estimates of ``cols``' statistics over the summary ``s`` (with ``exceed``'s
    probabilities) and their plot at ``path``: (the table, the PNG's path)."""
    from ..io.plotting import plot_convergence
    from .statistics import convergence_table
    from ..io.units import axis_label
    tab = convergence_table(s, cols, exceed=exceed)
    return tab, plot_convergence(tab, path, labels={c: axis_label(c) for c in cols})


def _rank_measures(s, inputs, outputs, out: Path) -> list[Path]:
    """Spearman's ρ and PRCC of each output with each sampled input."""
    import pandas as pd

    from .sensitivity import rank_correlations
    ok = s[s["status"] == "finished"]
    inputs = [k for k in inputs if k in ok.columns]
    if not inputs or not outputs or len(ok) < 4:
        return []
    tab = pd.concat([rank_correlations(ok, inputs, o).assign(output=o) for o in outputs], ignore_index=True)
    return [write_csv(tab[["output", "input", "spearman", "prcc", "rows"]], out / "rank_correlations.csv")]


def _first_order(s, inputs, outputs, out: Path, floors: dict) -> list[Path]:
    """First-order Sobol indices of each output from the sample itself (EASI), with plots."""
    import pandas as pd

    from ..io.plotting import plot_sobol
    from .sensitivity import first_order_given_data
    from ..io.units import axis_label
    ok = s[s["status"] == "finished"]
    inputs = [k for k in inputs if k in ok.columns]
    files, tabs = [], []
    for o in outputs:
        try:
            tab = _with_floor(first_order_given_data(ok, inputs, o).assign(output=o), floors.get(o))
        except ValueError:
            continue          # too few finished members (e.g. a --quick run)
        tabs.append(tab)
        files.append(plot_sobol(tab, out / f"first_order_{o}.png", output_label=axis_label(o)))
    if tabs:
        files.insert(0, write_csv(pd.concat(tabs, ignore_index=True)[["output", "input", "S1", "S1_low",
                                                                        "S1_high", "rows", "noise_floor",
                                                                        "noise_floor_low", "noise_floor_high",
                                                                        "noise_pairs"]],
                                  out / "first_order_indices.csv"))
    return files


def _sobol(s, sens: dict, out: Path, floors: dict) -> list[Path]:
    """Sobol indices of each output with bootstrap intervals, their plot, and the scatter of
    the output against each input."""
    import pandas as pd

    from ..io.plotting import plot_input_scatter, plot_sobol
    from .sensitivity import sobol_indices
    from ..io.units import axis_label
    design = sens["design"]
    from .screening import MorrisDesign
    if isinstance(design, MorrisDesign):
        return _morris(s, sens, out)
    files, tabs = [], []
    ordered = s.sort_values("instance")
    for o in sens["outputs"]:
        tab = _with_floor(sobol_indices(design, in_run_order(s, o)).assign(output=o), floors.get(o))
        tabs.append(tab)
        files.append(plot_sobol(tab, out / f"sobol_{o}.png", output_label=axis_label(o)))
        files.append(plot_input_scatter(ordered, design.inputs, o, out / f"scatter_{o}.png",
                                        output_label=axis_label(o),
                                        input_labels={k: axis_label(k) for k in design.inputs}))
    files.insert(0, write_csv(pd.concat(tabs, ignore_index=True), out / "sobol_indices.csv"))
    return files


def _morris(s, sens: dict, out: Path) -> list[Path]:
    """μ*, σ of each output's elementary effects (``morris_indices.csv``) and their plot."""
    import pandas as pd

    from ..io.plotting import plot_morris
    from ..io.units import axis_label
    design = sens["design"]
    files, tabs = [], []
    for o in sens["outputs"]:
        try:
            tab = design.analyze(in_run_order(s, o), seed=0).assign(output=o)
        except ValueError:
            continue          # too few complete trajectories
        tabs.append(tab)
        files.append(plot_morris(tab, out / f"morris_{o}.png", output_label=axis_label(o)))
    if tabs:
        files.insert(0, write_csv(pd.concat(tabs, ignore_index=True), out / "morris_indices.csv"))
    return files


def _per_cell(s, cells, table_of):
    """``table_of(members)`` for the members of each grid cell, with the cell's values as the
    first columns (cells whose table cannot be made, too few members, are left out)."""
    import pandas as pd
    tabs = []
    for key, members in s.groupby(list(cells), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        try:
            tab = table_of(members)
        except ValueError:
            continue
        for c, v in reversed(list(zip(cells, key))):
            tab.insert(0, c, v)
        tabs.append(tab)
    return pd.concat(tabs, ignore_index=True) if tabs else None


def _per_cell_statistics(spec, s, out: Path) -> list[Path]:
    """The Monte Carlo statistics, their convergence and the rank measures of a sample crossed
    with a grid, per cell (``mc_statistics.csv`` … with the grid's columns first): pooling the
    cells would mix the grid's own spread into every statistic. No pooled plots are drawn."""
    import pandas as pd

    from .sensitivity import rank_correlations
    from .statistics import convergence_table
    from .tables import mc_statistics
    files, cells = [], spec.cells
    cols = spec.mc.get("columns", ["max_wear_depth"]) if spec.mc else []
    exceed = spec.mc.get("exceed") if spec.mc else None
    if cols:
        for name, table_of in (("mc_statistics", lambda m: mc_statistics(m, cols, exceed)),
                               ("mc_convergence", lambda m: convergence_table(m, cols, exceed=exceed))):
            tab = _per_cell(s, cells, table_of)
            if tab is not None:
                files.append(write_csv(tab, out / f"{name}.csv"))
        ok = s[s["status"] == "finished"]
        inputs = [k for k in spec.sampled if k in ok.columns]
        if len(ok) and ok.groupby(list(cells)).size().min() >= 4:
            ranks = _per_cell(ok, cells, lambda m: pd.concat([rank_correlations(m, inputs, o).assign(output=o)
                                                             for o in cols], ignore_index=True))
            if ranks is not None:
                files.append(write_csv(ranks, out / "rank_correlations.csv"))
    return files
