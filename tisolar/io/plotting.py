"""Plots (matplotlib is imported here only, lazily, with the Agg backend)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["save", "plot_overview", "plot_temperature", "plot_clearance", "plot_heatmap", "plot_scatter_bands",
           "plot_convergence", "plot_sobol", "plot_input_scatter",
           "plot_distributions", "figure"]


def save(fig, path, *, dpi: int = 110) -> Path:
    """tight_layout, write the PNG, close the figure."""
    import matplotlib.pyplot as plt
    fig.tight_layout()
    from .files import write_atomic
    try:
        return write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi))
    finally:
        plt.close(fig)


def figure(rows: int, cols: int, *, size=(4.2, 2.8)):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(rows, cols, figsize=(size[0] * cols, size[1] * rows), squeeze=False)
    return fig, axes


_PANELS = [
    ("body_x", "body x [m]", 1.0), ("body_y_rel", "body y − y_ref [m]", 1.0),
    ("body_theta", "body rotation [rad]", 1.0), ("deploy_angle", "deployment angle [deg]", 180 / np.pi),
    ("latch_torque", "latch torque [N·m]", 1.0), ("spring_torque", "spring torque [N·m]", 1.0),
    ("tip_y_rel", "tip deflection (body frame) [m]", 1.0), ("tip_x", "tip x [m]", 1.0),
    ("thermal_curvature", "thermal curvature κ_T [1/m]", 1.0),
]


def plot_overview(result, path: str | Path, *, max_instances: int = 8) -> Path:
    """A 3×3 grid of the main channels against time for up to ``max_instances`` instances."""
    fig, axes = figure(3, 3)
    ts = result.timeseries
    summ = result.summary
    for i in summ["instance"][:max_instances]:
        d = ts[ts["instance"] == i]
        label = f"{i}: {summ.loc[summ['instance'] == i, 'model'].iloc[0]}"
        for ax, (col, ylabel, scale) in zip(axes.flat, _PANELS):
            ax.plot(d["t"], d[col] * scale, lw=0.8, label=label)
    for ax, (col, ylabel, _) in zip(axes.flat, _PANELS):
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    return save(fig, path)


def plot_temperature(result, path: str | Path, *, max_instances: int = 8) -> Path:
    """ΔT between the upper and lower face (root element and mean) and the face temperatures
    (the paper's Fig. 4)."""
    fig, axes = figure(1, 2, size=(5.2, 3.4))
    ts = result.timeseries
    for i in result.summary["instance"][:max_instances]:
        d = ts[ts["instance"] == i]
        if d["dT_root"].isna().all():
            continue
        l, = axes[0, 0].plot(d["t"], d["dT_root"], lw=1.0, label=f"{i}: root element")
        axes[0, 0].plot(d["t"], d["dT_mean"], "--", lw=0.8, color=l.get_color(), label=f"{i}: mean")
        axes[0, 1].plot(d["t"], d["T_up_root"], lw=1.0, color=l.get_color(), label=f"{i}: upper face")
        axes[0, 1].plot(d["t"], d["T_low_root"], ":", lw=1.0, color=l.get_color(), label=f"{i}: lower face")
    axes[0, 0].set_ylabel("T_up − T_low [K]")
    axes[0, 1].set_ylabel("face temperature, root element [K]")
    for ax in axes.flat:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return save(fig, path)


def plot_clearance(result, path: str | Path, *, max_instances: int = 4) -> Path:
    """Pin-centre locus in the sleeve (Figs 17–18), contact force (Fig. 19), wear depth
    (Fig. 20) and the wear profile around the sleeve."""
    fig, axes = figure(1, 4, size=(4.0, 3.6))
    ts, summ = result.timeseries, result.summary
    ids = [i for i in summ["instance"] if i in set(result.wear_profiles["instance"])][:max_instances]
    for i in ids:
        d = ts[ts["instance"] == i]
        c = summ.loc[summ["instance"] == i, "joint.sleeve_radius"].iloc[0] - \
            summ.loc[summ["instance"] == i, "joint.pin_radius"].iloc[0]
        l, = axes[0, 0].plot(d["pin_dx"] * 1e3, d["pin_dy"] * 1e3, lw=0.6, label=f"{i}")
        th = np.linspace(0, 2 * np.pi, 200)
        axes[0, 0].plot(c * 1e3 * np.cos(th), c * 1e3 * np.sin(th), "k:", lw=0.6)
        axes[0, 1].plot(d["t"], d["contact_force"], lw=0.6, color=l.get_color())
        axes[0, 2].plot(d["t"], d["wear_depth_max"] * 1e9, lw=0.8, color=l.get_color())
        w = result.wear_profiles[result.wear_profiles["instance"] == i]
        axes[0, 3].plot(w["angle_deg"], w["wear_depth"] * 1e9, lw=0.8, color=l.get_color())
    axes[0, 0].set_aspect("equal")
    axes[0, 0].set_xlabel("pin x − sleeve x, body frame [mm]")
    axes[0, 0].set_ylabel("pin y − sleeve y [mm]")
    axes[0, 0].legend(fontsize=7, title="instance")
    axes[0, 1].set_xlabel("t [s]")
    axes[0, 1].set_ylabel("contact force F_N [N]")
    axes[0, 2].set_xlabel("t [s]")
    axes[0, 2].set_ylabel("max wear depth [nm]")
    axes[0, 3].set_xlabel("angle around the sleeve, body frame [deg]")
    axes[0, 3].set_ylabel("wear depth [nm]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    return save(fig, path)


def plot_heatmap(table, x: str, y: str, value: str, path, *, label: str, title: str = "",
                 vmin: float | None = None, vmax: float | None = None) -> Path:
    """A heat map of ``value`` over the (x, y) grid of a map table, with a colour bar
    (``vmin``/``vmax`` fix its range: a fraction belongs on [0, 1] even when all cells are 0).

    What a reader needs to trust a cell is printed in it: the value, the members behind it
    (``count``) and, where the table has one, its interval (``<value>_low``–``<value>_high``);
    a cell without members is grey; a ``censored`` column (members whose value the run did not
    reach, e.g. a settling time beyond t_end) is printed as "+k never". The cells are the grid's values, equally spaced whatever
    their spacing, and the axes say so where the values are not evenly spaced; the colour scale
    is logarithmic where the positive values span more than 1.5 decades (a linear one lets the
    largest column saturate the others)."""
    import matplotlib
    from matplotlib.colors import LogNorm

    from .units import axis_label
    piv = table.pivot(index=y, columns=x, values=value)
    censored = table.pivot(index=y, columns=x, values="censored") if "censored" in table else None
    count = table.pivot(index=y, columns=x, values="count") if "count" in table else None
    low = table.pivot(index=y, columns=x, values=f"{value}_low") if f"{value}_low" in table else None
    high = table.pivot(index=y, columns=x, values=f"{value}_high") if f"{value}_high" in table else None
    fig, axes = figure(1, 1, size=(6.4, 4.6))
    ax = axes[0, 0]
    data = piv.to_numpy(float)
    pos = data[np.isfinite(data) & (data > 0)]
    norm = None
    if vmin is None and vmax is None and len(pos) and np.nanmin(data) > 0 and pos.max() / pos.min() > 10 ** 1.5:
        norm = LogNorm(vmin=pos.min(), vmax=pos.max())
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
    im = ax.imshow(np.ma.masked_invalid(data), origin="lower", aspect="auto", cmap=cmap,
                   norm=norm, vmin=None if norm else vmin, vmax=None if norm else vmax)
    for i in range(data.shape[0]):
        for j in range(data.shape[1]):
            n = int(count.iat[i, j]) if count is not None and np.isfinite(count.iat[i, j]) else None
            text = "n = 0" if n == 0 or not np.isfinite(data[i, j]) else f"{data[i, j]:.3g}"
            if np.isfinite(data[i, j]) and low is not None and np.isfinite(low.iat[i, j]):
                text += f"\n[{low.iat[i, j]:.2g}, {high.iat[i, j]:.2g}]"
            if n and np.isfinite(data[i, j]):
                text += f"\nn = {n}"
            if censored is not None and censored.iat[i, j] > 0:
                text += f"\n+{int(censored.iat[i, j])} never"
            ax.text(j, i, text, ha="center", va="center", fontsize=6, color="w" if np.isfinite(data[i, j]) else "k")

    def spaced(values) -> str:
        v = np.asarray(values, float)
        even = len(v) < 3 or np.allclose(np.diff(v), np.diff(v)[0], rtol=1e-6)
        return "" if even else " (grid values, not to scale)"
    ax.set_xticks(range(len(piv.columns)), [f"{v:.3g}" for v in piv.columns], rotation=45)
    ax.set_yticks(range(len(piv.index)), [f"{v:.3g}" for v in piv.index])
    ax.set_xlabel(axis_label(x) + spaced(piv.columns))
    ax.set_ylabel(axis_label(y) + spaced(piv.index))
    fig.colorbar(im, ax=ax, label=label + (" (log scale)" if norm else ""))
    ax.set_title(title, fontsize=9)
    return save(fig, path)


def plot_scatter_bands(summary, x: str, value: str, path, *, label: str, band: str = "10–90 % of the members") -> Path:
    """Scatter of ``value`` against ``x`` with the 10–90 % quantile band and the median over
    the members at each x (``band`` says what those members differ in)."""
    from .units import axis_label
    ok = summary[summary["status"] == "finished"]
    fig, axes = figure(1, 1, size=(6.0, 4.0))
    ax = axes[0, 0]
    ax.scatter(ok[x], ok[value], s=8, alpha=0.5)
    g = ok.groupby(x)[value]
    q = g.quantile([0.1, 0.5, 0.9]).unstack()
    ax.fill_between(q.index, q[0.1], q[0.9], alpha=0.25, label=band)
    ax.plot(q.index, q[0.5], "k-", lw=1.2, label="median")
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
    ax.legend()
    return save(fig, path)


def plot_distributions(summary, columns, path, *, thresholds: dict | None = None) -> Path:
    """Histogram and empirical CDF of each Monte Carlo metric, the CDF with its 95 % confidence
    band (Dvoretzky–Kiefer–Wolfowitz: ε = √(ln(2/0.05)/(2n)), distribution-free, for the whole
    curve at once), and its exceedance threshold (if any) drawn."""
    from .units import axis_label
    ok = summary[summary["status"] == "finished"]
    fig, axes = figure(2, len(columns), size=(4.0, 3.0))
    for j, c in enumerate(columns):
        v = np.sort(ok[c].dropna().to_numpy())
        axes[0, j].hist(v, bins=min(40, max(5, len(v) // 5)))
        axes[0, j].set_xlabel(axis_label(c))
        axes[0, j].set_ylabel("members [-]")
        ecdf = np.arange(1, len(v) + 1) / max(len(v), 1)
        eps = np.sqrt(np.log(2 / 0.05) / (2 * max(len(v), 1)))
        axes[1, j].fill_between(v, np.clip(ecdf - eps, 0, 1), np.clip(ecdf + eps, 0, 1), step="post",
                                color="tab:blue", alpha=0.2, lw=0, label=f"95 % band (DKW, n = {len(v)})")
        axes[1, j].step(v, ecdf, where="post", label="ECDF")
        axes[1, j].legend(fontsize=7)
        axes[1, j].set_xlabel(axis_label(c))
        axes[1, j].set_ylabel("ECDF [-]")
        axes[1, j].set_ylim(0.0, 1.0)
        if thresholds and c in thresholds:
            for a in axes[:, j]:
                a.axvline(thresholds[c], color="r", ls="--", lw=1.0, label=f"threshold {thresholds[c]:g}")
            axes[0, j].legend(fontsize=7)
        for a in axes[:, j]:
            a.grid(alpha=0.3)
            a.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
    return save(fig, path)


def plot_convergence(table, path, *, labels: dict | None = None) -> Path:
    """Running estimate and 95 % interval of each statistic against the sample count
    (log axis), one panel per metric: does the estimate settle before n runs out? An
    exceedance probability, on its own scale, is a second row."""
    metrics = list(dict.fromkeys(table["metric"]))
    has_p = bool((table["statistic"] == "p_exceed").any())
    fig, axes = figure(2 if has_p else 1, len(metrics), size=(4.4, 3.4))
    for j, m in enumerate(metrics):
        d = table[table["metric"] == m]
        for s in dict.fromkeys(d["statistic"]):
            ax = axes[1, j] if s == "p_exceed" else axes[0, j]
            e = d[d["statistic"] == s]
            l, = ax.plot(e["n"], e["estimate"], "o-", ms=3, lw=1.0, label=s)
            ax.fill_between(e["n"], e["estimate_low"], e["estimate_high"], color=l.get_color(), alpha=0.2)
        axes[0, j].set_ylabel((labels or {}).get(m, m))
        if has_p:
            axes[1, j].set_ylabel(f"P({(labels or {}).get(m, m)} > threshold) [-]")
            axes[1, j].set_ylim(-0.02, 1.02)
        for ax in axes[:, j]:
            ax.set_xscale("log", base=2)
            ax.set_xlabel("members used, n [-]")
            ax.set_title("estimate with its 95 % interval", fontsize=8)
            ax.grid(alpha=0.3)
            if ax.lines:
                ax.legend(fontsize=7)
    return save(fig, path)


def plot_sobol(table, path, *, output_label: str) -> Path:
    """First- and total-order Sobol indices with their bootstrap 95 % intervals, on [0, 1]
    (only the first order where the table has no ``ST``: a given-data estimate)."""
    fig, axes = figure(1, 1, size=(6.0, 3.6))
    ax = axes[0, 0]
    x = np.arange(len(table))
    bars = ((-0.18, "S1", "first order S_i"), (0.18, "ST", "total order S_Ti"))
    if "ST" not in table:
        bars = ((0.0, "S1", "first order S_i (from the sample, EASI)"),)
    for off, col, name in bars:
        v = table[col].to_numpy()
        err = np.vstack([v - table[f"{col}_low"].to_numpy(), table[f"{col}_high"].to_numpy() - v])
        ax.bar(x + off, v, width=0.34, yerr=np.clip(err, 0, None), capsize=3, label=name)
    ax.set_xticks(x, table["input"], rotation=20, fontsize=8)
    # indices lie in [0, 1], their estimates need not (small n): show [0, 1] and whatever
    # falls outside it rather than clip it away
    lows = np.nan_to_num(table[[f"{c}_low" for _, c, _ in bars]].to_numpy(), nan=0.0)
    highs = np.nan_to_num(table[[f"{c}_high" for _, c, _ in bars]].to_numpy(), nan=1.0)
    ax.set_ylim(min(-0.05, float(lows.min()) - 0.05), max(1.05, float(highs.max()) + 0.05))
    ax.axhline(0.0, color="k", lw=0.6)
    ax.axhline(1.0, color="k", lw=0.6, ls=":")
    if "noise_floor" in table and np.isfinite(table["noise_floor"].to_numpy(float)).any():
        f = table.iloc[0]
        ax.axhspan(f["noise_floor_low"], f["noise_floor_high"], color="tab:red", alpha=0.15, lw=0)
        ax.axhline(f["noise_floor"], color="tab:red", lw=1.0, ls="--",
                   label=f"noise floor σ²_noise/V ({int(f['noise_pairs'])} replicate pairs, 95 % interval)")
    ax.set_ylabel("Sobol index [-]")
    ax.set_title(f"sensitivity of {output_label} (bars: bootstrap 95 % intervals)", fontsize=9)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    return save(fig, path)


def plot_input_scatter(summary, inputs, output: str, path, *, output_label: str, input_labels=None) -> Path:
    """The output against each sampled input (finished members)."""
    ok = summary[summary["status"] == "finished"]
    fig, axes = figure(1, len(inputs), size=(3.4, 3.0))
    for ax, k in zip(axes[0], inputs):
        ax.scatter(ok[k], ok[output], s=5, alpha=0.4)
        ax.set_xlabel((input_labels or {}).get(k, k))
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-2, 3))
    axes[0, 0].set_ylabel(output_label)
    return save(fig, path)


def plot_morris(table, path, *, output_label: str) -> Path:
    """Morris screening: σ against μ* of each input's elementary effects, μ* with its bootstrap
    interval; inputs near the origin can be dropped, those far along σ act non-linearly or in
    interaction (σ/μ* > 1 above the dashed line)."""
    fig, axes = figure(1, 1, size=(5.6, 4.2))
    ax = axes[0, 0]
    m, sd = table["mu_star"].to_numpy(float), table["sigma"].to_numpy(float)
    err = np.vstack([m - table["mu_star_low"].to_numpy(float), table["mu_star_high"].to_numpy(float) - m])
    ax.errorbar(m, sd, xerr=np.clip(err, 0, None), fmt="o", capsize=3)
    for x, y, name in zip(m, sd, table["input"]):
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    top = float(np.nanmax(np.concatenate([m + np.clip(err[1], 0, None), sd]))) if len(m) else 1.0
    ax.plot([0, top], [0, top], "k--", lw=0.7, label="σ = μ*")
    ax.set_xlim(0, top * 1.1 or 1.0)
    ax.set_ylim(0, top * 1.1 or 1.0)
    ax.set_xlabel("μ* (mean |elementary effect|)")
    ax.set_ylabel("σ (spread of the effects)")
    n = int(table["trajectories"].iloc[0]) if len(table) else 0
    ax.set_title(f"Morris screening of {output_label}\n({n} trajectories; bars: bootstrap 95 % interval of μ*)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)


def plot_bands(bands, path) -> Path:
    """The members' band of each channel against time: mean, the 5–95 % quantile band and the
    min–max envelope, with the member count (fewer where members failed)."""
    from .units import axis_label
    channels = list(dict.fromkeys(bands["channel"]))
    fig, axes = figure(1, len(channels), size=(4.6, 3.4))
    for ax, c in zip(axes[0], channels):
        b = bands[bands["channel"] == c].sort_values("t")
        ax.fill_between(b["t"], b["min"], b["max"], color="0.85", lw=0, label="min–max")
        ax.fill_between(b["t"], b["q05"], b["q95"], color="tab:blue", alpha=0.35, lw=0, label="5–95 %")
        ax.plot(b["t"], b["mean"], color="tab:blue", lw=1.0, label="mean")
        ax.plot(b["t"], b["q50"], color="k", lw=0.7, ls="--", label="median")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(axis_label(c))
        n = b["n"].to_numpy()
        ax.set_title(f"{int(n.max())} members" + (f" ({int(n.min())} at the end)" if n.min() < n.max() else ""),
                     fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return save(fig, path)
