"""How much do the mission-wear depths depend on the regularisation? (issue 24, item 5)

The shipped life study (studies/wear_life.toml) smooths each duty cycle's increment with a
periodic Gaussian of σ = 5° and lets the contact meet the wear record within the pin's
curvature with a margin m = 0.5 (docs/wear.md §2), on 360 bins. This script runs the same
study with one of them changed at a time — σ = 2.5° and 10°, m = 0.25 and 0.75, 180 and 720
bins — and tabulates, per clearance × friction cell, the record depth and the contact depth
after 10⁵ cycles (mean over the three restitution members, with their min–max spread: the
members are a fixed grid, not a random sample), against the shipped settings
(``regularisation.csv``; the shipped run's folder is read with ``--base``, or run first).

Command:
    python studies/validation/life_regularisation.py --out out/life_regularisation [--base out/wear_life]
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import pandas as pd

from tisolar.io.files import write_csv
from tisolar.life.mission import run_life
from tisolar.studyfile import load_study

STUDY = Path(__file__).parents[1] / "wear_life.toml"
VARIANTS = {"σ 2.5°": dict(smoothing_deg=2.5), "σ 10°": dict(smoothing_deg=10.0),
            "m 0.25": dict(conformity_margin=0.25), "m 0.75": dict(conformity_margin=0.75),
            "180 bins": dict(bins=180), "720 bins": dict(bins=720)}
CELL = ["joint.clearance", "joint.friction_coefficient"]


def run_variant(name: str, change: dict, out: Path):
    overrides = {"wear.bin_count": change["bins"]} if "bins" in change else None
    spec = load_study(STUDY, overrides=overrides)
    settings = dataclasses.replace(spec.life["settings"], **{k: v for k, v in change.items() if k != "bins"})
    t0 = time.perf_counter()
    res = run_life(spec.study, settings, out_dir=out / name.replace(" ", "_").replace("°", "deg"),
                   progress=False, force=True)
    return res.summary, time.perf_counter() - t0


def cells(summary: pd.DataFrame, variant: str) -> pd.DataFrame:
    g = summary.groupby(CELL)
    t = pd.DataFrame({"record_depth": g["life_wear_depth"].mean(), "record_min": g["life_wear_depth"].min(),
                      "record_max": g["life_wear_depth"].max(), "contact_depth": g["life_contact_depth"].mean(),
                      "contact_min": g["life_contact_depth"].min(), "contact_max": g["life_contact_depth"].max(),
                      "members": g.size()}).reset_index()
    t.insert(0, "variant", variant)
    return t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/life_regularisation")
    ap.add_argument("--base", default=None, help="folder of the shipped life study's run (else it is run here)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.base:
        base = pd.read_parquet(Path(args.base) / "life_summary.parquet")
        walls = {}
    else:
        base, w = run_variant("shipped", {}, out)
        walls = {"shipped": w}
    tables = [cells(base, "shipped (σ 5°, m 0.5, 360 bins)")]
    for name, change in VARIANTS.items():
        s, walls[name] = run_variant(name, change, out)
        tables.append(cells(s, name))
        print(f"{name}: {walls[name]:.1f} s", flush=True)
    table = pd.concat(tables, ignore_index=True)
    ref = table[table["variant"].str.startswith("shipped")].set_index(CELL)
    for col in ("record_depth", "contact_depth"):
        table[f"{col}_vs_shipped"] = [r[col] / ref.loc[(r[CELL[0]], r[CELL[1]]), col] for _, r in table.iterrows()]
    write_csv(table, out / "regularisation.csv")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.to_string(index=False))
    print("wall [s]:", {k: round(v, 1) for k, v in walls.items()})


if __name__ == "__main__":
    main()
