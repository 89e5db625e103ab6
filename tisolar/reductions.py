"""A finished study's reductions, as its study file asks for them: wear and stability maps,
settling-time maps and Monte Carlo statistics, as Parquet/CSV tables and plots."""
from __future__ import annotations

from pathlib import Path

from .files import write_csv, write_parquet

__all__ = ["write_study_reductions"]


def write_study_reductions(spec, res, out: Path) -> list[Path]:
    """Maps, Monte Carlo tables and their plots for a finished study."""
    from .plotting import plot_distributions, plot_heatmap, plot_scatter_bands
    from .tables import group_stats, mc_statistics, stability_map, wear_map
    files = []
    s = res.summary
    if "wear" in spec.maps:
        m = spec.maps["wear"]
        value = m.get("value", "max_wear_depth")
        wm = wear_map(s, m["x"], m.get("y"), value)
        files.append(write_parquet(wm, out / "wear_map.parquet", res.metadata))
        files.append(write_csv(wm, out / "wear_map.csv"))
        if m.get("y"):
            files.append(plot_heatmap(wm, m["x"], m["y"], "mean", out / "wear_map.png",
                                      label=f"mean {value} [m]", title="wear map"))
        files.append(plot_scatter_bands(s, m["x"], value, out / "wear_vs_x.png", label=f"{value} [m]"))
    if "stability" in spec.maps:
        m = spec.maps["stability"]
        sm = stability_map(s, m["x"], m["y"])
        files.append(write_parquet(sm, out / "stability_map.parquet", res.metadata))
        files.append(write_csv(sm, out / "stability_map.csv"))
        files.append(plot_heatmap(sm, m["x"], m["y"], "fraction", out / "stability_map.png",
                                  label="fraction settled [-]",
                                  title=f"|θ| ≤ {spec.study.attitude_threshold:g} rad after settling"))
        # the settling time itself, continuous, beside the yes/no fraction
        st = group_stats(s, [m["x"], m["y"]], "settling_time")
        files.append(write_csv(st, out / "settling_time_map.csv"))
        files.append(plot_heatmap(st, m["x"], m["y"], "mean", out / "settling_time_map.png",
                                  label="mean settling time [s]",
                                  title=f"time after which |θ| stays ≤ {spec.study.attitude_threshold:g} rad"))
    if spec.mc:
        cols = spec.mc.get("columns", ["max_wear_depth"])
        st = mc_statistics(s, cols, spec.mc.get("exceed"))
        files.append(write_csv(st, out / "mc_statistics.csv"))
        files.append(plot_distributions(s, cols, out / "mc_distributions.png"))
    return files
