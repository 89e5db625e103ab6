"""Do the paper's claims depend on the readings it leaves open?

The paper's nine models and the two unloaded baselines (IJ-0, CJ-0: the superposition test)
run under each reading of a loose point of the text (DESIGN §3, docs/paper-reproduction.md)
— latch stiffness per degree instead of per radian (K only, and K with C_max), the latch
damping C_max = 1.5 as eq. (2) prints it, the hinge at the face's corner, the controller on θ
only, the contact stiffness from eq. (56), clearance 0.1 and 0.4 mm, a linear penumbra, a 4 s
and a 17 s penumbra, the friction ramp's thresholds v0/v1 ×0.1 and ×10, the LN impact-velocity
floor ×0.1 and ×10, ρ∞ = 0.5 and 1, the thermal load held over each thermal step (a staggered
coupling) and the sun at 45° (so the deformed panel's incidence enters the flux at first
order) — and then, as a second stage, the pairwise combinations of the three readings that
moved the clearance ratios most from the shipped reading. The clearance models (CJ-T, CJ-M,
CJ-T-M, CJ-0) run as ``--members`` members per reading, a Latin hypercube over the joint's
friction coefficient (0.10–0.20) and restitution (0.80–0.95) — the tolerances the paper does
not state and single clearance runs scatter with; the seven other models do not depend on them
and run once per reading. Each stage is one batch.

For every reading and member the claims table of `tisolar paper` is evaluated
(``claims_by_reading.csv``, ``verdicts.csv``) and the clearance claims as numbers
(tisolar.paper.claim_ratios): ``claim_ratios_by_member.csv``, and per reading and ratio the
geometric mean over the members with its Student-t 95 % interval (on the logarithm),
min/max, the paper's value and whether the interval reaches the paper's band
(``claim_ratios.csv``, ``claim_ratios.png``).

Command:
    python studies/paper/claims_robustness.py --out out/claims_robustness [--t-end 120] [--members 8] [--quick]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from tisolar.io.files import write_csv
from tisolar.paper import ALL_MODELS, CLAIM_RATIOS, claim_ratios, claims_table, model_params
from tisolar.io.results import SimulationResult
from tisolar import simulate
from tisolar.study.sampling import Uniform, sample

READINGS = {
    "as shipped": {},
    "latch K per degree^1.5": {"latch.stiffness": 1e5 * (180 / math.pi) ** 1.5},
    "latch K and C_max per degree": {"latch.stiffness": 1e5 * (180 / math.pi) ** 1.5,
                                     "latch.damping": 1e3 * 180 / math.pi},
    "latch C_max 1.5 (eq. 2 as printed)": {"latch.damping": 1.5},
    "hinge at the face corner": {"body.hinge_y": 0.5},
    "controller on θ only": {"controller.control_x": False, "controller.control_y": False},
    "contact K from eq. (56)": {"joint.contact_stiffness_model": "hertz"},
    "clearance 0.1 mm": {"joint.clearance": 1e-4},
    "clearance 0.4 mm": {"joint.clearance": 4e-4},
    "linear penumbra": {"thermal.penumbra_shape": "linear"},
    "penumbra 4 s": {"thermal.penumbra_duration": 4.0},
    "penumbra 17 s": {"thermal.penumbra_duration": 17.0},
    "friction v0/v1 ×0.1": {"joint.friction_v0": 1e-5, "joint.friction_v1": 1e-4},
    "friction v0/v1 ×10": {"joint.friction_v0": 1e-3, "joint.friction_v1": 1e-2},
    "impact-velocity floor ×0.1": {"joint.min_impact_velocity": 1e-5},
    "impact-velocity floor ×10": {"joint.min_impact_velocity": 1e-3},
    "ρ∞ = 0.5": {"integrator.rho_inf": 0.5},
    "ρ∞ = 1": {"integrator.rho_inf": 1.0},
    "thermal load held (staggered)": {"thermal.coupling": "held"},
    "sun at 45°": {"thermal.sun_angle": math.pi / 4},
}
NEW_READINGS = ("as shipped", "latch K and C_max per degree", "latch C_max 1.5 (eq. 2 as printed)",
                "friction v0/v1 ×0.1", "friction v0/v1 ×10", "impact-velocity floor ×0.1",
                "impact-velocity floor ×10", "ρ∞ = 0.5", "ρ∞ = 1", "thermal load held (staggered)", "sun at 45°")
"""``--readings new``: the shipped reading and those first tried in issue 25 (the others ran in issue 13)."""
CLEARANCE_MODELS = ("CJ-T", "CJ-M", "CJ-T-M", "CJ-0")
MOVED = ("late_force_CJTM_over_CJM", "wear_CJTM_over_CJM", "late_wear_CJTM_over_CJM", "superposition_CJ",
         "late_theta_CJTM_over_IJTM", "late_impact_rate_CJTM_over_CJM")
"""The clearance ratios a reading's movement is measured on (second stage)."""
MEMBER_DISTS = {"joint.friction_coefficient": Uniform(0.10, 0.20), "joint.restitution": Uniform(0.80, 0.95)}


def member_table(n: int, seed: int = 2029) -> pd.DataFrame:
    """The members' joint tolerances (the same for every reading, so readings compare paired)."""
    return sample("lhs", MEMBER_DISTS, n, seed)


def ratio_interval(values, level: float = 0.95):
    """Geometric mean of positive ratios with a Student-t interval on their logarithms."""
    from scipy import stats
    v = np.asarray([x for x in values if np.isfinite(x) and x > 0], float)
    if len(v) == 0:
        return math.nan, math.nan, math.nan
    lv = np.log(v)
    m = float(np.clip(np.exp(lv.mean()), v.min(), v.max()))    # the mean lies within them; round-off aside
    if len(v) < 2:
        return m, math.nan, math.nan
    half = stats.t.ppf(0.5 + level / 2, len(v) - 1) * lv.std(ddof=1) / math.sqrt(len(v))
    return m, min(m, float(np.exp(lv.mean() - half))), max(m, float(np.exp(lv.mean() + half)))


def _sub_result(res, ids):
    """The instances ``ids`` (in ALL_MODELS order) as a result of their own, numbered from 0."""
    renum = {old: new for new, old in enumerate(ids)}
    summ = res.summary[res.summary["instance"].isin(ids)].copy()
    summ["instance"] = summ["instance"].map(renum)
    ts = res.timeseries[res.timeseries["instance"].isin(ids)].copy()
    ts["instance"] = ts["instance"].map(renum)
    return SimulationResult(summary=summ.sort_values("instance").reset_index(drop=True),
                            timeseries=ts.sort_values(["instance", "t"]).reset_index(drop=True))


def summarise(by_member: pd.DataFrame) -> pd.DataFrame:
    """Per reading and ratio: geometric mean, interval, range, the paper's value and band."""
    rows = []
    for (reading, name), g in by_member.groupby(["reading", "ratio"], sort=False):
        what, paper, (lo_band, hi_band) = CLAIM_RATIOS[name]
        gm, lo, hi = ratio_interval(g["value"])
        reaches = bool(np.isfinite(lo) and hi >= lo_band and lo <= hi_band) if len(g) > 1 else \
            bool(lo_band <= gm <= hi_band)
        rows.append(dict(reading=reading, ratio=name, what=what, members=int(g["value"].notna().sum()),
                         geo_mean=gm, geo_mean_low=lo, geo_mean_high=hi, min=float(g["value"].min()), max=float(g["value"].max()),
                         paper=paper, band_low=lo_band, band_high=hi_band, reaches_paper=reaches))
    return pd.DataFrame(rows)


def plot_ratios(table: pd.DataFrame, path: Path) -> Path:
    """One panel per ratio: each reading's geometric mean and 95 % interval (log axis) against
    the paper's band (shaded)."""
    from matplotlib.ticker import NullFormatter

    from tisolar.io.plotting import figure, save
    names = list(dict.fromkeys(table["ratio"]))
    ncols = (len(names) + 1) // 2
    fig, axes = figure(2, ncols, size=(3.6, 3.4))
    readings = list(dict.fromkeys(table["reading"]))
    for panel, (ax, name) in enumerate(zip(axes.flat, names)):
        t = table[table["ratio"] == name].set_index("reading").reindex(readings)
        y = np.arange(len(readings))
        gm = t["geo_mean"].to_numpy()
        err = np.vstack([gm - t["geo_mean_low"].to_numpy(), t["geo_mean_high"].to_numpy() - gm])
        ax.errorbar(gm, y, xerr=np.nan_to_num(np.clip(err, 0, None)), fmt="o", ms=3, capsize=2,
                    label="geometric mean, 95 % interval over members")
        ax.scatter(t["min"], y, marker="|", color="k", s=20, label="member min / max")
        ax.scatter(t["max"], y, marker="|", color="k", s=20)
        lo_band, hi_band = CLAIM_RATIOS[name][2]
        data = t[["geo_mean_low", "geo_mean_high", "min", "max", "geo_mean"]].to_numpy(float)
        data = data[np.isfinite(data) & (data > 0)]
        finite = [b for b in (lo_band, hi_band) if 0 < b < math.inf]
        x_lo = min([*data, *finite]) / 2 if len(data) or finite else 0.1
        x_hi = max([*data, *finite]) * 2 if len(data) or finite else 10.0
        ax.axvspan(max(lo_band, x_lo), min(hi_band, x_hi), color="tab:green", alpha=0.15,
                   label="the paper's claim")
        ax.set_xscale("log")
        ax.set_xlim(x_lo, x_hi)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.invert_yaxis()
        ax.set_yticks(y, readings if panel % ncols == 0 else [""] * len(readings), fontsize=6)
        ax.set_title(CLAIM_RATIOS[name][0], fontsize=7)
        ax.set_xlabel("ratio [-]", fontsize=7)
        ax.grid(alpha=0.3, axis="x")
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=5, loc="lower right")
    return save(fig, path)


def run_readings(readings: dict, members: pd.DataFrame, t_end: float):
    """One batch of every model under every reading: (claims table, ratios by member, wall [s],
    compile [s], instances)."""
    params, names, index = [], [], {}
    for r, over in readings.items():
        for model in ALL_MODELS:
            for k in (range(len(members)) if model in CLEARANCE_MODELS else [None]):
                mo = {} if k is None else {c: float(members.loc[k, c]) for c in members.columns}
                index[(r, model, k)] = len(params)
                params.append(model_params(model, {**over, **mo}))
                names.append(model)
    t0 = time.perf_counter()
    res = simulate(params, t_end=t_end, output_dt=0.02, progress=True, names=names)
    wall = time.perf_counter() - t0
    claims_rows, ratio_rows = [], []
    for reading in readings:
        for k in range(len(members)):
            ids = [index[(reading, m, k if m in CLEARANCE_MODELS else None)] for m in ALL_MODELS]
            sub = _sub_result(res, ids)
            member = ", ".join(f"{c.split('.')[-1]} {members.loc[k, c]:.3f}" for c in members.columns)
            claims = claims_table(sub, t_end)
            claims.insert(0, "member", member)
            claims.insert(0, "reading", reading)
            claims_rows.append(claims)
            for name, v in claim_ratios(sub, t_end).items():
                if name in CLAIM_RATIOS:
                    ratio_rows.append(dict(reading=reading, member=member, ratio=name, value=v))
    return pd.concat(claims_rows, ignore_index=True), pd.DataFrame(ratio_rows), wall, res.compile_time, len(params)


def most_moving(ratios: pd.DataFrame, count: int = 3) -> list[str]:
    """The readings whose geometric means move the clearance ratios (:data:`MOVED`) most from the
    shipped reading: mean |log10(reading / as shipped)| over the ratios both have."""
    t = ratios[ratios["ratio"].isin(MOVED)].pivot_table(index="reading", columns="ratio", values="geo_mean")
    base = t.loc["as shipped"]
    moved = (np.log10(t / base)).abs().mean(axis=1).drop("as shipped", errors="ignore")
    return list(moved.sort_values(ascending=False).index[:count])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/claims_robustness")
    ap.add_argument("--t-end", type=float, default=120.0)
    ap.add_argument("--members", type=int, default=8, help="clearance-model members per reading")
    ap.add_argument("--readings", default="all",
                    help="all, new (the shipped reading and those added in issue 25) or names joined by ';'")
    ap.add_argument("--quick", action="store_true", help="three readings, two members, 5 s (a smoke run)")
    args = ap.parse_args(argv)
    if args.members < 1:
        ap.error("--members must be >= 1")
    chosen = list(READINGS) if args.readings == "all" else list(NEW_READINGS) if args.readings == "new" \
        else [r.strip() for r in args.readings.split(";")]
    unknown = [r for r in chosen if r not in READINGS]
    if unknown:
        ap.error(f"unknown readings {unknown}; known: {list(READINGS)}")
    if "as shipped" not in chosen:
        chosen.insert(0, "as shipped")     # the pairs and the movement are measured from it
    readings = dict(list(READINGS.items())[:3]) if args.quick else {r: READINGS[r] for r in chosen}
    t_end = 5.0 if args.quick else args.t_end
    members = member_table(2 if args.quick else args.members)
    table, by_member, wall, compile_s, count = run_readings(readings, members, t_end)
    ratios = summarise(by_member)
    top = most_moving(ratios, 2 if args.quick else 3)
    pairs = {f"{a} + {b}": {**READINGS[a], **READINGS[b]} for i, a in enumerate(top) for b in top[i + 1:]}
    if pairs:
        t2, m2, w2, c2, n2 = run_readings(pairs, members, t_end)
        table, by_member = pd.concat([table, t2], ignore_index=True), pd.concat([by_member, m2], ignore_index=True)
        wall, compile_s, count = wall + w2, compile_s + c2, count + n2
        ratios = summarise(by_member)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(table, out / "claims_by_reading.csv")
    write_csv(by_member, out / "claim_ratios_by_member.csv")
    write_csv(ratios, out / "claim_ratios.csv")
    plot_ratios(ratios, out / "claim_ratios.png")
    verdicts = table.pivot_table(index="claim", columns="reading", values="verdict",
                                 aggfunc=lambda v: " / ".join(x.split(" ")[0] for x in v))
    write_csv(verdicts.reset_index(), out / "verdicts.csv")
    print(f"{count} instances ({len(readings)} readings + {len(pairs)} pairs of {top}, {len(members)} members of "
          f"the clearance models), t_end {t_end:g} s: wall {wall:.1f} s (+ compile {compile_s:.1f} s); "
          f"{out / 'claim_ratios.csv'}")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(ratios[["reading", "ratio", "members", "geo_mean", "geo_mean_low", "geo_mean_high", "paper", "reaches_paper"]]
              .to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
