"""Paper reproduction: the nine models as one batch, Figs 4–20 and a table of claims.

``run_paper(out_dir)`` simulates Models I, II, III, IJ-T, IJ-M, IJ-T-M, CJ-T, CJ-M, CJ-T-M
(the paper's parameters, 120 s by default — the paper's figures span 0–120 s) and the two
unloaded baselines IJ-0 and CJ-0 (the superposition test needs the response to neither load)
in one parallel batch, writes ``fig04.png`` … ``fig20.png`` and ``claims.md`` / ``claims.csv``.
Point P (Figs 15–16) is taken as the panel tip (Fig. 1 does not fix it otherwise).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .params import preset
from .io.files import write_csv, write_text
from .sim.runner import simulate

__all__ = ["MODELS", "SIX", "BASELINES", "ALL_MODELS", "model_params", "run_paper", "claims_table",
           "claim_ratios", "CLAIM_RATIOS", "FIGURES", "superposition_error", "superposition_residual",
           "high_frequency_rms"]

MODELS = ["I", "II", "III", "IJ-T", "IJ-M", "IJ-T-M", "CJ-T", "CJ-M", "CJ-T-M"]
SIX = ["IJ-T", "CJ-T", "IJ-M", "CJ-M", "IJ-T-M", "CJ-T-M"]   # the paper's panels a–f
BASELINES = {"IJ-0": ("IJ-T", {"thermal.load": "none"}), "CJ-0": ("CJ-T", {"thermal.load": "none"})}
"""The joints under neither load (no sunrise, no manoeuvre): θ₀ of the superposition test."""
ALL_MODELS = MODELS + list(BASELINES)
FIGURES = list(range(4, 21))


def model_params(name: str, overrides=None):
    """A model of :data:`ALL_MODELS`: a preset, or a baseline of :data:`BASELINES`."""
    if name in BASELINES:
        base, over = BASELINES[name]
        return preset(base, {**over, **(overrides or {})})
    return preset(name, overrides)


def _series(res, name):
    return res.instance(ALL_MODELS.index(name))


def _six(res, col, ylabel, path, *, scale=1.0, log=False):
    from .io.plotting import figure, save
    fig, axes = figure(3, 2, size=(5.5, 2.6))
    for k, name in enumerate(SIX):
        ax = axes.flat[k]
        d = _series(res, name)
        y = d[col] * scale
        ax.plot(d["t"], np.abs(y) if log else y, lw=0.6)
        if log:
            ax.set_yscale("log")
        ax.set_title(f"({'abcdef'[k]}) {name}", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    save(fig, path, dpi=100)


def _models(res, names, cols, path):
    from .io.plotting import figure, save
    fig, axes = figure(1, len(cols), size=(4.6, 3.2))
    for j, (col, ylabel, scale) in enumerate(cols):
        for name in names:
            d = _series(res, name)
            axes[0, j].plot(d["t"], d[col] * scale, lw=0.7, label=f"Model {name}")
        axes[0, j].set_xlabel("t [s]")
        axes[0, j].set_ylabel(ylabel)
        axes[0, j].grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    save(fig, path, dpi=100)


def write_figures(res, out: Path, figures=None) -> list[Path]:
    from .io.plotting import figure, save
    figures = FIGURES if figures is None else figures
    files = []

    def name(n):
        p = out / f"fig{n:02d}.png"
        files.append(p)
        return p
    deg = 180 / math.pi
    # Figs 6–9: Models I–III (or II–III) overlaid; 10–16: the six comparison models a–f
    models_figs = {
        4: (["IJ-T"], [("dT_root", "T_up − T_low, root element [K]", 1.0),
                       ("dT_mean", "T_up − T_low, panel mean [K]", 1.0)]),
        6: (["I", "II", "III"], [("body_x", "body X [m]", 1), ("body_y_rel", "body Y [m]", 1),
                                 ("body_theta", "body rotation Z [rad]", 1)]),
        7: (["I", "II", "III"], [("tip_x", "panel tip X [m]", 1), ("tip_y_rel", "panel tip deflection [m]", 1)]),
        8: (["II", "III"], [("peak_latch_torque", "lock torque, max |·| per 20 ms [N·m]", 1)]),
        9: (["II", "III"], [("deploy_angle", "deployment angle [deg]", deg)]),
    }
    six_figs = {10: ("body_x", "body X [m]", 1), 11: ("body_y_rel", "relative body Y [m]", 1),
                12: ("body_theta", "rotation Z [rad]", 1), 13: ("deploy_angle", "deployment angle [deg]", deg),
                14: ("latch_torque", "lock torque [N·m]", 1), 15: ("tip_x", "point P X [m]", 1),
                16: ("tip_y_rel", "point P relative Y [m]", 1)}
    for n in figures:
        if n in models_figs:
            _models(res, *models_figs[n], name(n))
        elif n in six_figs:
            col, ylabel, scale = six_figs[n]
            _six(res, col, ylabel, name(n), scale=scale)
        elif n == 5:
            fig, ax = figure(1, 1, size=(5, 3.2))
            d = _series(res, "IJ-M")
            sel = d["t"] <= 2.0
            ax[0, 0].plot(d["t"][sel], d["drive_force"][sel])
            ax[0, 0].set_xlabel("t [s]")
            ax[0, 0].set_ylabel("driving force F_M [N]")
            ax[0, 0].grid(alpha=0.3)
            save(fig, name(5), dpi=100)
        elif n in (17, 18, 19, 20):
            cj = ["CJ-T", "CJ-M", "CJ-T-M"]
            fig, axes = figure(1 if n != 17 else 2, 3, size=(4.2, 3.0))
            for k, m in enumerate(cj):
                d = _series(res, m)
                if n == 17:
                    axes[0, k].plot(d["t"], d["pin_dx"] * 1e3, lw=0.5)
                    axes[1, k].plot(d["t"], d["pin_dy"] * 1e3, lw=0.5)
                    axes[0, k].set_ylabel("pin − sleeve X [mm]")
                    axes[1, k].set_ylabel("pin − sleeve Y [mm]")
                    axes[1, k].set_xlabel("t [s]")
                    axes[0, k].set_title(m)
                elif n == 18:
                    late = d[d["t"] >= 60.0] if d["t"].max() >= 60 else d
                    axes[0, k].plot(late["pin_dx"] * 1e3, late["pin_dy"] * 1e3, lw=0.5)
                    th = np.linspace(0, 2 * np.pi, 200)
                    axes[0, k].plot(0.2 * np.cos(th), 0.2 * np.sin(th), "k:", lw=0.6)
                    axes[0, k].set_aspect("equal")
                    axes[0, k].set_xlabel("X [mm]")
                    axes[0, k].set_ylabel("Y [mm]")
                    axes[0, k].set_title(f"{m}, t ≥ 60 s")
                elif n == 19:
                    # the envelope: max |F_N| over every step of each output interval (the
                    # value at output times alone misses the impact peaks between them)
                    axes[0, k].plot(d["t"], d["peak_contact_force"], lw=0.5)
                    axes[0, k].set_xlabel("t [s]")
                    axes[0, k].set_ylabel("contact force [N], max per 20 ms")
                    axes[0, k].set_title(m)
                else:
                    axes[0, 0].semilogy(d["t"], np.maximum(d["wear_depth_max"], 1e-16), label=m)
                    axes[0, 0].set_xlabel("t [s]")
                    axes[0, 0].set_ylabel("max wear depth [m]")
                    w = res.wear_profiles[res.wear_profiles["instance"] == ALL_MODELS.index(m)]
                    axes[0, 1].semilogy(w["angle_deg"], np.maximum(w["wear_depth"], 1e-16), label=m)
                    axes[0, 1].set_xlabel("angle around the sleeve [deg]")
                    axes[0, 1].set_ylabel("wear depth [m]")
            for a in axes.flat:
                a.grid(alpha=0.3)
            if n == 20:
                axes[0, 0].legend(fontsize=8)
                axes[0, 1].legend(fontsize=8)
                axes[0, 2].axis("off")
            save(fig, name(n), dpi=100)
    return files


def _row(claim, paper, ours, verdict, comment):
    return dict(claim=claim, paper_value=paper, our_value=ours, verdict=verdict, comment=comment)


def _orders(ratio: float, orders: int) -> str:
    """Verdict for "about N orders of magnitude": log10(ratio) rounds to N."""
    got = math.log10(ratio) if ratio > 0 else float("-inf")
    return "agrees" if abs(got - orders) <= 0.5 else f"differs ({got:.1f} orders)"


def superposition_error(y_tm, y_t, y_m, y_0) -> float:
    """‖y_TM − y_T − y_M + y_0‖ / ‖y_TM − y_0‖ of four responses on one time grid: 0 when the
    responses to the two loads add (a linear system, whatever the shape and timing of their
    peaks); the amplitude ratio it replaces, max|y_TM| / (max|y_T| + max|y_M|), is below 1 even
    for a linear system whose peaks do not coincide."""
    y_tm, y_t, y_m, y_0 = (np.asarray(v, float) for v in (y_tm, y_t, y_m, y_0))
    den = float(np.sqrt(np.nansum((y_tm - y_0) ** 2)))
    r = float(np.sqrt(np.nansum((y_tm - y_t - y_m + y_0) ** 2)))
    return r / den if den > 0 else float("nan")


def superposition_residual(res, joint: str, col: str, t0: float = 0.0) -> float:
    """:func:`superposition_error` of channel ``col`` of the joint's four models (T-M, T, M and
    the baseline 0) over t ≥ t0, on their common output grid."""
    y = []
    for case in ("T-M", "T", "M", "0"):
        t, v = _window(res, f"{joint}-{case}", col, t0)
        y.append(v)
    n = min(len(v) for v in y)
    return superposition_error(*(v[:n] for v in y))


def high_frequency_rms(t, y, f_cut: float = 1.0) -> float:
    """RMS of the part of y(t) above f_cut [Hz] (mean and trend removed, FFT mask) — the
    'high-frequency jitter' of the panel in Figs 15–16."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    if len(y) < 8:
        return float("nan")
    y = y - np.polyval(np.polyfit(t, y, 1), t)
    f = np.fft.rfftfreq(len(y), d=float(np.mean(np.diff(t))))
    spec = np.fft.rfft(y)
    spec[f < f_cut] = 0.0
    return float(np.sqrt(np.mean(np.fft.irfft(spec, n=len(y)) ** 2)))


def _window(res, model, col, t0, t1=math.inf):
    d = _series(res, model)
    t = d["t"].to_numpy()
    keep = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return t[keep], d[col].to_numpy(float)[keep]


def _rate(res, model, col, t0):
    """Growth per second of a cumulative channel over t ≥ t0."""
    t, v = _window(res, model, col, t0)
    return float((v[-1] - v[0]) / (t[-1] - t[0])) if len(t) > 1 and t[-1] > t[0] else float("nan")


CLAIM_RATIOS = {
    # name: (what it is, the paper's words, the band a value agrees with them in)
    "peak_force_CJM_over_CJT": ("CJ-M / CJ-T peak contact force, whole run", "almost an order of magnitude",
                                (10 ** 0.5, 10 ** 1.5)),
    "peak_force_CJM_over_CJT_sunlit": ("CJ-M / CJ-T peak contact force, CJ-T's after sunrise",
                                       "almost an order of magnitude", (10 ** 0.5, 10 ** 1.5)),
    "late_force_CJTM_over_CJM": ("CJ-T-M / CJ-M contact force after 60 s", "an order of magnitude greater",
                                 (10 ** 0.5, 10 ** 1.5)),
    "late_impact_rate_CJTM_over_CJM": ("CJ-T-M / CJ-M impacts per second after 60 s", "much denser",
                                       (2.0, math.inf)),
    "wear_CJTM_over_CJM": ("CJ-T-M / CJ-M wear depth, whole run", "two orders of magnitude", (10 ** 1.5, 10 ** 2.5)),
    "late_wear_CJTM_over_CJM": ("CJ-T-M / CJ-M wear volume added after 60 s", "two orders of magnitude",
                                (10 ** 1.5, 10 ** 2.5)),
    "superposition_IJ": ("ideal joint: superposition residual of body θ", "a superposition", (0.0, 0.2)),
    "superposition_CJ": ("clearance joint: superposition residual of body θ", "far beyond a superposition",
                         (0.5, math.inf)),
    "superposition_panel_IJ": ("ideal joint: superposition residual of the panel deflection (Figs 15–16)",
                               "a superposition", (0.0, 0.2)),
    "superposition_panel_CJ": ("clearance joint: superposition residual of the panel deflection (Figs 15–16)",
                               "far beyond a superposition", (0.5, math.inf)),
    "panel_hf_CJT_over_IJT": ("CJ-T / IJ-T panel high-frequency (> 1 Hz) RMS after 60 s (Figs 15b, 16b)",
                              "avoids the high-frequency phenomenon", (0.0, 0.5)),
    "panel_late_CJTM_over_single": ("CJ-T-M panel deflection σ after 60 s / the larger of CJ-T's, CJ-M's",
                                    "far beyond one load condition", (2.0, math.inf)),
    "late_theta_CJT_over_IJT": ("CJ-T / IJ-T attitude jitter after 60 s", "reduces significantly", (0.0, 0.7)),
    "late_theta_CJTM_over_IJTM": ("CJ-T-M / IJ-T-M attitude jitter after 60 s", "obviously larger", (1.5, math.inf)),
}
"""The clearance claims as numbers (:func:`claim_ratios`), with bands that match the paper's
words: "an order of magnitude" is log10 of the ratio rounding to 1, "a superposition" a
residual ≤ 0.2 of the response, "far beyond" ≥ 0.5, "much denser" and "far beyond one load
condition" at least twice, "reduces significantly" below 0.7, "obviously larger" above 1.5."""


def claim_ratios(res, t_end: float) -> dict:
    """The ratios of :data:`CLAIM_RATIOS` for a result of :data:`ALL_MODELS` in that order (the
    after-60 s ones only when ``t_end`` ≥ 60 s; the superposition and panel ones need the
    baselines IJ-0 and CJ-0)."""
    s = res.summary.set_index("model")
    late = t_end >= 60.0
    t0 = 60.0 if late else 0.0
    t_sun = float(s.loc["CJ-T", "thermal.sunrise_time"])
    r = {"peak_force_CJM_over_CJT": s.loc["CJ-M", "max_abs_contact_force"] / s.loc["CJ-T", "max_abs_contact_force"],
         "wear_CJTM_over_CJM": s.loc["CJ-T-M", "max_wear_depth"] / s.loc["CJ-M", "max_wear_depth"]}
    if t_end > t_sun:
        sunlit = np.nanmax(_window(res, "CJ-T", "peak_contact_force", t_sun)[1])
        r["peak_force_CJM_over_CJT_sunlit"] = s.loc["CJ-M", "max_abs_contact_force"] / sunlit
    if all(m in s.index for m in BASELINES):
        for joint in ("IJ", "CJ"):
            r[f"superposition_{joint}"] = superposition_residual(res, joint, "body_theta", t0)
            r[f"superposition_panel_{joint}"] = superposition_residual(res, joint, "tip_y_rel", t0)
    if late:
        r["late_force_CJTM_over_CJM"] = (s.loc["CJ-T-M", "max_abs_late_contact_force"]
                                         / s.loc["CJ-M", "max_abs_late_contact_force"])
        rate_m = _rate(res, "CJ-M", "impact_count", t0)
        r["late_impact_rate_CJTM_over_CJM"] = _rate(res, "CJ-T-M", "impact_count", t0) / rate_m if rate_m > 0 \
            else float("inf")
        work_m = _rate(res, "CJ-M", "normal_work", t0)
        r["late_wear_CJTM_over_CJM"] = _rate(res, "CJ-T-M", "normal_work", t0) / work_m if work_m > 0 \
            else float("inf")
        hf = {m: high_frequency_rms(*_window(res, m, "tip_y_rel", t0)) for m in ("IJ-T", "CJ-T")}
        r["panel_hf_CJT_over_IJT"] = hf["CJ-T"] / hf["IJ-T"]
        sd = {m: float(np.nanstd(_window(res, m, "tip_y_rel", t0)[1])) for m in ("CJ-T", "CJ-M", "CJ-T-M")}
        r["panel_late_CJTM_over_single"] = sd["CJ-T-M"] / max(sd["CJ-T"], sd["CJ-M"])
        late_theta = s["max_abs_late_body_theta"]
        r["late_theta_CJT_over_IJT"] = late_theta["CJ-T"] / late_theta["IJ-T"]
        r["late_theta_CJTM_over_IJTM"] = late_theta["CJ-T-M"] / late_theta["IJ-T-M"]
    return {k: float(v) for k, v in r.items()}


def _band(name: str, value: float) -> str:
    lo, hi = CLAIM_RATIOS[name][2]
    return "agrees" if lo <= value <= hi else "differs"


def claims_table(res, t_end: float) -> pd.DataFrame:
    """One row per claim of the paper (Sect. 2.4, 7.1–7.4, 8), with our value and a verdict."""
    s = res.summary.set_index("model")
    late = t_end >= 60.0
    ratio = claim_ratios(res, t_end)
    rows = []
    d = _series(res, "IJ-T")
    t, dT = d["t"].to_numpy(), d["dT_root"].to_numpy()
    plateau = float(np.nanmax(dT))
    t99 = float(t[np.argmax(dT >= 0.99 * plateau)]) if plateau > 0 else float("nan")
    rows.append(_row("ΔT between faces: ~8.5 s transition after sunrise at 10 s, plateau after ~60 s (Fig. 4)",
                     "plateau after ~60 s", f"max ΔT {plateau:.2f} K; 99 % of it at t = {t99:.1f} s",
                     "agrees" if 40 <= t99 <= 70 else "differs",
                     "through-thickness FEM (docs/thermal.md); the paper gives no ΔT value, Fig. 4 only"))
    lt = {}
    for m in ("II", "III"):
        dd = _series(res, m)
        x = dd[dd["t"] >= (60.0 if late else 0.0)]["latch_torque"].to_numpy()
        lt[m] = (int(np.sum(x > 1e-9)), int(np.sum(x < -1e-9)))
    bil = lt["II"][0] > 0 and lt["II"][1] > 0
    uni = min(lt["III"]) == 0 and max(lt["III"]) > 0
    rows.append(_row("Model II's latch impacts are bilateral, Model III's lock torque unilateral (Figs 8–9)",
                     "II bilateral, III unilateral",
                     f"samples on lower/upper stop{' after 60 s' if late else ''}: II {lt['II'][0]}/{lt['II'][1]}, "
                     f"III {lt['III'][0]}/{lt['III'][1]}",
                     "agrees" if bil and uni else "differs",
                     "Model III also touches the lower stop once during the thermal transient (docs/models.md)"))
    d3 = _series(res, "III")
    tail = d3[d3["t"] >= t_end - 20]["body_theta"]
    rows.append(_row("Model III residual attitude error (Sect. 7.1)", "about 0.001162 rad",
                     f"mean {tail.mean():.2e} rad, max |θ| {tail.abs().max():.2e} rad over the last 20 s",
                     f"differs (ratio {abs(tail.mean()) / 0.001162:.3f})",
                     "statics: against the stop the spring and latch torques on the panel cancel, so the body "
                     "gets no net hinge torque and the PD loop no steady error; what remains is jitter. A "
                     "static 1.16e-3 rad would need 1.16 N·m on the body — we find no mechanism for it"))
    for col, lab in (("max_abs_body_theta", "rotation"), ("max_abs_body_y_rel", "relative Y"),
                     ("max_abs_body_x", "X")):
        r = s.loc["IJ-M", col] / s.loc["IJ-T", col]
        rows.append(_row(f"Motion-induced attitude oscillation ~10× the thermal one, ideal joint ({lab}, Sect. 7.2)",
                         "about an order of magnitude", f"max|IJ-M| / max|IJ-T| = {r:.1f}",
                         _orders(r, 1), "max over every step; 'an order of magnitude' = log10(ratio) rounds to 1"))
    r = ratio["peak_force_CJM_over_CJT"]
    t_env, f_env = _window(res, "CJ-T", "peak_contact_force", 0.0)
    t_sun = float(s.loc["CJ-T", "thermal.sunrise_time"])
    if len(f_env) and np.isfinite(f_env).any():
        before = f_env[t_env < t_sun]
        where = (f"CJ-T's envelope peaks at t = {t_env[np.nanargmax(f_env)]:.1f} s (sunrise at {t_sun:g} s); "
                 f"its start-up transient before the sunrise reaches "
                 f"{np.nanmax(before) if len(before) else float('nan'):.1f} N")
    else:
        where = "no CJ-T envelope"
    rows.append(_row("CJ-M max contact force ~10× CJ-T's (Sect. 7.4, Fig. 19), whole run", "almost an order of magnitude",
                     f"{s.loc['CJ-M', 'max_abs_contact_force']:.1f} N / {s.loc['CJ-T', 'max_abs_contact_force']:.1f} N "
                     f"= {r:.1f}", _orders(r, 1), f"peak over every step; {where}: see the next row"))
    if "peak_force_CJM_over_CJT_sunlit" in ratio:
        r = ratio["peak_force_CJM_over_CJT_sunlit"]
        rows.append(_row("CJ-M max contact force ~10× CJ-T's under the sunrise (Sect. 7.4, Fig. 19)",
                         "almost an order of magnitude", f"CJ-T's peak after its sunrise: ratio {r:.1f}", _orders(r, 1),
                         "CJ-T's envelope over t ≥ the sunrise time, after its start-up transient"))
    if late:
        r = ratio["late_force_CJTM_over_CJM"]
        rows.append(_row("After the adjustment, CJ-T-M contact force ~10× CJ-M's (Sect. 7.4, 8)", "an order of magnitude greater",
                         f"max after 60 s: {s.loc['CJ-T-M', 'max_abs_late_contact_force']:.2f} N / "
                         f"{s.loc['CJ-M', 'max_abs_late_contact_force']:.2f} N = {r:.1f}",
                         _orders(r, 1), "per-step maxima over t ≥ 60 s; see docs/paper-reproduction.md"))
        r = ratio["late_impact_rate_CJTM_over_CJM"]
        rows.append(_row("After the adjustment, CJ-T-M's impacts 'much denser' than CJ-M's (Sect. 7.4, Fig. 19b)",
                         "much denser", f"contact onsets per second after 60 s: ratio {r:.2f}", _band(
                             "late_impact_rate_CJTM_over_CJM", r), "'much denser': at least twice"))
    r = ratio["wear_CJTM_over_CJM"]
    rows.append(_row("CJ-T-M wear depth ~100× CJ-M's (Sect. 7.4, Fig. 20), whole run", "about two orders of magnitude",
                     f"{s.loc['CJ-T-M', 'max_wear_depth']:.3e} m / {s.loc['CJ-M', 'max_wear_depth']:.3e} m = {r:.2f}",
                     _orders(r, 2),
                     "Archard with the force law's own (Winkler) pressure over a 50 mm hinge, K_W/H = 6.5e-13 1/Pa "
                     "(docs/wear.md); the ratio does not depend on K_W/H"))
    if late:
        r = ratio["late_wear_CJTM_over_CJM"]
        rows.append(_row("CJ-T-M wear ~100× CJ-M's 'for a period after attitude adjustment' (abstract, Sect. 8)",
                         "about two orders of magnitude", f"wear volume (∫F_N ds) added after 60 s: ratio {r:.2f}",
                         _orders(r, 2), "Archard's volume after 60 s, from the cumulative normal_work channel"))
    for key, what in (("", "body θ (Sect. 7.2, 8)"), ("panel_", "panel deflection (Sect. 7.3, Figs 15–16)")):
        for joint, words in (("IJ", "≈ a superposition"), ("CJ", "far beyond a superposition")):
            name = f"superposition_{key}{joint}"
            if name in ratio:
                sup = ratio[name]
                rows.append(_row(f"Superposition of the thermal and motion responses, {'ideal' if joint == 'IJ' else 'clearance'} "
                                 f"joint, {what}: ‖y_TM − y_T − y_M + y_0‖ / ‖y_TM − y_0‖{' after 60 s' if late else ''}",
                                 words, f"{sup:.3f}", _band(name, sup),
                                 "0 = the responses add exactly; a superposition ≤ 0.2, far beyond it ≥ 0.5"))
    if late:
        r = ratio["panel_hf_CJT_over_IJT"]
        rows.append(_row("Clearance joint avoids the panel's high-frequency vibration under the sunrise (Figs 15b, 16b)",
                         "avoids it", f"RMS above 1 Hz of the tip deflection after 60 s, CJ-T / IJ-T = {r:.2f}",
                         _band("panel_hf_CJT_over_IJT", r), "'avoids': below half"))
        r = ratio["panel_late_CJTM_over_single"]
        rows.append(_row("With both loads the clearance joint's panel shakes far beyond either load alone (Figs 15f, 16f)",
                         "far beyond", f"σ of the tip deflection after 60 s, CJ-T-M / max(CJ-T, CJ-M) = {r:.2f}",
                         _band("panel_late_CJTM_over_single", r), "'far beyond': at least twice"))
        for m_i, m_c, name, words in (("IJ-T", "CJ-T", "late_theta_CJT_over_IJT", "reduces significantly (CJ-T < IJ-T)"),
                                      ("IJ-T-M", "CJ-T-M", "late_theta_CJTM_over_IJTM", "obviously larger (CJ-T-M > IJ-T-M)")):
            a, b = s.loc[m_i, "max_abs_late_body_theta"], s.loc[m_c, "max_abs_late_body_theta"]
            rows.append(_row(f"After 60 s, attitude jitter of {m_c} vs {m_i} (Sect. 7.2: clearance damps the thermal "
                             "case; with motion it does not settle)", words,
                             f"max|θ| after 60 s: {b:.3e} vs {a:.3e} rad = {ratio[name]:.2f}", _band(name, ratio[name]),
                             "'significantly': below 0.7; 'obviously larger': above 1.5"))
    return pd.DataFrame(rows)


def run_paper(out_dir, *, t_end: float = 120.0, figures=None, progress: bool = True, arch: str = "cpu"):
    """Run the nine models and the two baselines as one batch and write the figures and claims."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res = simulate([model_params(m) for m in ALL_MODELS], t_end=t_end, output_dt=0.02, names=ALL_MODELS,
                   progress=progress, arch=arch)
    res.save(out, plot=False)
    files = write_figures(res, out, figures)
    claims = claims_table(res, t_end)
    write_csv(claims, out / "claims.csv")
    lines = ["# The paper's claims against tisolar", "",
             f"t_end = {t_end} s, all nine models in one batch; wall {time.perf_counter() - t0:.1f} s "
             f"(stepping {res.wall_time:.1f} s, compile {res.compile_time:.1f} s).", "",
             "| claim | paper | ours | verdict | comment |", "|---|---|---|---|---|"]
    for _, r in claims.iterrows():
        lines.append(f"| {r.claim} | {r.paper_value} | {r.our_value} | {r.verdict} | {r.comment} |")
    write_text("\n".join(lines) + "\n", out / "claims.md")
    return res, claims, files + [out / "claims.md", out / "claims.csv"]
