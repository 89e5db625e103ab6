"""Tables and figures of a life study: the mission's wear and jitter maps over the study's
two axes (mean and min–max over the members of each cell, and a Student-t interval where the
members are random draws), the depth history of every instance and the evolution of the
deepest instance's wear profile."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..io.files import write_csv

__all__ = ["life_map", "write_life_reductions"]

MAP_VALUES = ("life_wear_depth", "life_contact_depth", "wear_rate_growth", "attitude_jitter_after_settle_growth",
              "attitude_rms_after_settle_growth", "max_abs_contact_force_growth")


def life_map(summary: pd.DataFrame, axes: list[str], *, random_members: bool = False) -> pd.DataFrame:
    """One row per cell of ``axes``: members, and per value of :data:`MAP_VALUES` its mean,
    min and max over the cell's finished instances, and — only where the members are random
    draws — the mean's 95 % Student-t interval (``_ci_low``, ``_ci_high``; NaN for a grid of
    members, such as the shipped study's three restitution values); ``interval`` says which."""
    from ..study.statistics import mean_interval
    from ..study.tables import CI_MEMBERS, SPREAD_MEMBERS
    ok = summary[summary["life_status"] == "finished"]
    rows = []
    for key, g in ok.groupby(axes, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(axes, key), members=len(g), interval=CI_MEMBERS if random_members else SPREAD_MEMBERS)
        for v in MAP_VALUES:
            if v in g.columns:
                x = g[v].to_numpy(float)
                m, lo, hi = mean_interval(x)
                if not random_members:
                    lo = hi = np.nan
                row.update({f"{v}_mean": m, f"{v}_min": float(np.nanmin(x)), f"{v}_max": float(np.nanmax(x)),
                            f"{v}_ci_low": lo, f"{v}_ci_high": hi})
        rows.append(row)
    return pd.DataFrame(rows)


def write_life_reductions(spec, res, out: Path) -> list[Path]:
    from ..io.plotting import figure, plot_heatmap, save
    from ..io.units import axis_label
    out = Path(out)
    written = []
    life = spec.life if spec is not None else {}
    axes = [life[k] for k in ("x", "y") if k in life]
    s = res.summary
    if axes:
        from ..study.reductions import random_members
        tbl = life_map(s, axes, random_members=random_members(spec, axes))
        written.append(write_csv(tbl, out / "life_map.csv"))
        if len(axes) == 2 and len(tbl):
            written.append(plot_heatmap(tbl, axes[0], axes[1], "life_wear_depth_mean", out / "life_map_wear.png",
                                        label="deepest sleeve wear over the mission [m] (mean of the members)",
                                        title=f"{res.metadata.get('life', {}).get('cycles', 0):.3g} cycles"))
            if "attitude_jitter_after_settle_growth_mean" in tbl:
                written.append(plot_heatmap(tbl, axes[0], axes[1], "attitude_jitter_after_settle_growth_mean",
                                            out / "life_map_jitter.png",
                                            label="attitude jitter (σ of θ after settling), last cycle / first [-]",
                                            title="mean of the members"))
    u = res.updates
    fig, ax = figure(1, 2, size=(5.2, 3.6))
    colour = s.set_index("instance")[axes[0]] if axes else None
    norm = None
    if colour is not None:
        import matplotlib.colors as mcolors
        norm = mcolors.Normalize(colour.min(), colour.max())
    import matplotlib.pyplot as plt
    for i, g in u.groupby("instance"):
        c = plt.cm.viridis(norm(colour[i])) if norm is not None else None
        cyc = np.concatenate([[0.0], g["cycles_end"].to_numpy()])
        ax[0, 0].plot(cyc, np.concatenate([[0.0], g["wear_depth_end"].to_numpy()]), color=c, lw=0.9, alpha=0.8)
        ax[0, 1].plot(g["cycles_start"], g["cycle_wear_depth"], ".-", color=c, lw=0.6, ms=3, alpha=0.8)
    ax[0, 0].set_xlabel("duty cycles [-]")
    ax[0, 0].set_ylabel("deepest sleeve wear [m]")
    ax[0, 1].set_xlabel("duty cycles [-]")
    ax[0, 1].set_ylabel("wear depth of one cycle (smoothed) [m]")
    if norm is not None:
        fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax[0, 1], label=axis_label(axes[0]))
    for a in ax.flat:
        a.grid(alpha=0.3)
    written.append(save(fig, out / "life_depth.png"))
    # the deepest instance's profile after each update
    deepest = int(s.loc[s["life_wear_depth"].idxmax(), "instance"])
    p = res.profiles[res.profiles["instance"] == deepest]
    fig, ax = figure(1, 1, size=(6.4, 3.8))
    ups = sorted(p["update"].unique())
    for k in ups:
        g = p[p["update"] == k]
        ax[0, 0].plot(g["angle_deg"], g["wear_depth"] * 1e6, color=plt.cm.magma(0.85 * k / max(len(ups) - 1, 1)),
                      lw=1.0, label=f"{g['cycles_end'].iloc[0]:.3g} cycles" if k in (ups[0], ups[-1]) else None)
    g = p[p["update"] == ups[-1]]
    ax[0, 0].plot(g["angle_deg"], g["contact_depth"] * 1e6, "k--", lw=1.0,
                  label="within the pin's curvature (what the contact meets)")
    ax[0, 0].set_xlabel("angle around the sleeve, body frame [deg]")
    ax[0, 0].set_ylabel("wear depth [µm]")
    ax[0, 0].set_title(f"instance {deepest}: Archard's wear record after each update")
    ax[0, 0].legend()
    ax[0, 0].grid(alpha=0.3)
    written.append(save(fig, out / "life_profiles.png"))
    return written
