"""Do the paper's claims depend on the readings it leaves open?

The paper's nine models run under each reading of a loose point of the text (DESIGN §3,
docs/paper-reproduction.md) — latch stiffness per degree instead of per radian, the hinge at
the face's corner, the controller on θ only, the contact stiffness from eq. (56), clearance
0.1 and 0.4 mm, a linear penumbra, a 4 s and a 17 s penumbra. The clearance models (CJ-T,
CJ-M, CJ-T-M) run as ``--members`` members per reading, a Latin hypercube over the joint's
friction coefficient (0.10–0.20) and restitution (0.80–0.95) — the tolerances the paper does
not state and single clearance runs scatter with; the six other models do not depend on them
and run once per reading. All as one batch.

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

from tisolar import preset
from tisolar.files import write_csv
from tisolar.paper import CLAIM_RATIOS, MODELS, claim_ratios, claims_table
from tisolar.results import SimulationResult
from tisolar.runner import simulate
from tisolar.sampling import Uniform, sample

READINGS = {
    "as shipped": {},
    "latch K per degree^1.5": {"latch.stiffness": 1e5 * (180 / math.pi) ** 1.5},
    "hinge at the face corner": {"body.hinge_y": 0.5},
    "controller on θ only": {"controller.control_x": False, "controller.control_y": False},
    "contact K from eq. (56)": {"joint.contact_stiffness_model": "hertz"},
    "clearance 0.1 mm": {"joint.clearance": 1e-4},
    "clearance 0.4 mm": {"joint.clearance": 4e-4},
    "linear penumbra": {"thermal.penumbra_shape": "linear"},
    "penumbra 4 s": {"thermal.penumbra_duration": 4.0},
    "penumbra 17 s": {"thermal.penumbra_duration": 17.0},
}
CLEARANCE_MODELS = ("CJ-T", "CJ-M", "CJ-T-M")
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
    m = float(np.exp(lv.mean()))
    if len(v) < 2:
        return m, math.nan, math.nan
    half = stats.t.ppf(0.5 + level / 2, len(v) - 1) * lv.std(ddof=1) / math.sqrt(len(v))
    return m, float(np.exp(lv.mean() - half)), float(np.exp(lv.mean() + half))


def _sub_result(res, ids):
    """The nine instances ``ids`` (in MODELS order) as a result of their own, numbered 0–8."""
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
                         geo_mean=gm, low=lo, high=hi, min=float(g["value"].min()), max=float(g["value"].max()),
                         paper=paper, band_low=lo_band, band_high=hi_band, reaches_paper=reaches))
    return pd.DataFrame(rows)


def plot_ratios(table: pd.DataFrame, path: Path) -> Path:
    """One panel per ratio: each reading's geometric mean and 95 % interval (log axis) against
    the paper's band (shaded)."""
    from matplotlib.ticker import NullFormatter

    from tisolar.plotting import figure, save
    names = list(dict.fromkeys(table["ratio"]))
    ncols = (len(names) + 1) // 2
    fig, axes = figure(2, ncols, size=(3.6, 3.4))
    readings = list(dict.fromkeys(table["reading"]))
    for panel, (ax, name) in enumerate(zip(axes.flat, names)):
        t = table[table["ratio"] == name].set_index("reading").reindex(readings)
        y = np.arange(len(readings))
        gm = t["geo_mean"].to_numpy()
        err = np.vstack([gm - t["low"].to_numpy(), t["high"].to_numpy() - gm])
        ax.errorbar(gm, y, xerr=np.nan_to_num(np.clip(err, 0, None)), fmt="o", ms=3, capsize=2,
                    label="geometric mean, 95 % interval over members")
        ax.scatter(t["min"], y, marker="|", color="k", s=20, label="member min / max")
        ax.scatter(t["max"], y, marker="|", color="k", s=20)
        lo_band, hi_band = CLAIM_RATIOS[name][2]
        data = t[["low", "high", "min", "max", "geo_mean"]].to_numpy(float)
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/claims_robustness")
    ap.add_argument("--t-end", type=float, default=120.0)
    ap.add_argument("--members", type=int, default=8, help="clearance-model members per reading")
    ap.add_argument("--quick", action="store_true", help="two readings, two members, 5 s (a smoke run)")
    args = ap.parse_args(argv)
    if args.members < 1:
        ap.error("--members must be >= 1")
    readings = dict(list(READINGS.items())[:2]) if args.quick else READINGS
    t_end = 5.0 if args.quick else args.t_end
    members = member_table(2 if args.quick else args.members)
    params, names, index = [], [], {}
    for r, over in readings.items():
        for model in MODELS:
            for k in (range(len(members)) if model in CLEARANCE_MODELS else [None]):
                mo = {} if k is None else {c: float(members.loc[k, c]) for c in members.columns}
                index[(r, model, k)] = len(params)
                params.append(preset(model, {**over, **mo}))
                names.append(model)
    t0 = time.perf_counter()
    res = simulate(params, t_end=t_end, output_dt=0.02, progress=True, names=names)
    wall = time.perf_counter() - t0
    claims_rows, ratio_rows = [], []
    for reading in readings:
        for k in range(len(members)):
            ids = [index[(reading, m, k if m in CLEARANCE_MODELS else None)] for m in MODELS]
            sub = _sub_result(res, ids)
            member = ", ".join(f"{c.split('.')[-1]} {members.loc[k, c]:.3f}" for c in members.columns)
            claims = claims_table(sub, t_end)
            claims.insert(0, "member", member)
            claims.insert(0, "reading", reading)
            claims_rows.append(claims)
            for name, v in claim_ratios(sub, t_end).items():
                if name in CLAIM_RATIOS:
                    ratio_rows.append(dict(reading=reading, member=member, ratio=name, value=v))
    table = pd.concat(claims_rows, ignore_index=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(table, out / "claims_by_reading.csv")
    by_member = pd.DataFrame(ratio_rows)
    write_csv(by_member, out / "claim_ratios_by_member.csv")
    ratios = summarise(by_member)
    write_csv(ratios, out / "claim_ratios.csv")
    plot_ratios(ratios, out / "claim_ratios.png")
    verdicts = table.pivot_table(index="claim", columns="reading", values="verdict",
                                 aggfunc=lambda v: " / ".join(x.split(" ")[0] for x in v))
    write_csv(verdicts.reset_index(), out / "verdicts.csv")
    print(f"{len(params)} instances ({len(readings)} readings, {len(members)} members of the clearance models), "
          f"t_end {t_end:g} s: wall {wall:.1f} s (+ compile {res.compile_time:.1f} s); {out / 'claim_ratios.csv'}")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(ratios[["reading", "ratio", "members", "geo_mean", "low", "high", "paper", "reaches_paper"]]
              .to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
