"""Do the after-60 s quantities converge? (issues 24 and 25)

The paper's disputed claims sit in the late window (t ≥ 60 s): the contact force, the impact
rate and the wear added there, and the attitude jitter. CJ-T-M and CJ-M over 120 s, each as
``--members`` members (friction × (1 + 1e-6 k): the same design, independent samples of its
chaotic phase), under

- ``base``: 8 elements, the adaptive step's error_tol 1e-8 m;
- ``16 elements``: the mesh refined;
- ``error_tol / 4``: the step refined (2.5e-9 m),

and per model × variant the member mean with its 95 % Student-t interval, and the change
from ``base`` with a Welch interval (``late_window.csv``, ``late_window_members.csv``).

Command:
    python studies/validation/late_window_convergence.py --out out/late_window [--members 8]
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from tisolar import preset, simulate
from tisolar.io.files import write_csv

VARIANTS = {"base": {}, "16 elements": {"panel.elem_count": 16}, "error_tol / 4": {"integrator.error_tol": 2.5e-9}}
MODELS = ("CJ-T-M", "CJ-M")
LATE = 60.0
QUANTITIES = {
    "late_peak_force": ("N", "max F_N over every step after 60 s"),
    "late_impacts_per_s": ("1/s", "contact onsets per second after 60 s"),
    "late_normal_work_per_s": ("N·m/s", "∫F_N ds per second after 60 s (Archard's volume rate × H/K_W)"),
    "late_wear_depth_added": ("m", "growth of the deepest wear bin after 60 s"),
    "late_max_abs_theta": ("rad", "max |body θ| after 60 s"),
}


def member_quantities(res, t_end: float) -> pd.DataFrame:
    s = res.summary
    ts = res.timeseries
    rows = []
    for i in s["instance"]:
        d = ts[ts["instance"] == i]
        late = d[d["t"] >= LATE - 1e-9]
        span = float(late["t"].iloc[-1] - late["t"].iloc[0])
        rows.append(dict(instance=int(i),
                         late_peak_force=float(s.loc[i, "max_abs_late_contact_force"]),
                         late_impacts_per_s=float(late["impact_count"].iloc[-1] - late["impact_count"].iloc[0]) / span,
                         late_normal_work_per_s=float(late["normal_work"].iloc[-1] - late["normal_work"].iloc[0]) / span,
                         late_wear_depth_added=float(late["wear_depth_max"].iloc[-1] - late["wear_depth_max"].iloc[0]),
                         late_max_abs_theta=float(s.loc[i, "max_abs_late_body_theta"]),
                         steps=int(s.loc[i, "steps"]), status=s.loc[i, "status"]))
    return pd.DataFrame(rows)


def welch(a, b, level=0.95):
    """mean(b) − mean(a) with its Welch t interval."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = math.sqrt(va + vb)
    dof = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1)) if se > 0 else 1.0
    half = stats.t.ppf(0.5 + level / 2, dof) * se
    d = b.mean() - a.mean()
    return d, d - half, d + half


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/late_window")
    ap.add_argument("--members", type=int, default=8)
    ap.add_argument("--t-end", type=float, default=120.0)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    frames, walls = [], {}
    for variant, over in VARIANTS.items():
        params, labels = [], []
        for model in MODELS:
            for k in range(args.members):
                p = preset(model, over)
                params.append(p.replace({"joint.friction_coefficient": p.joint.friction_coefficient * (1 + 1e-6 * k)}))
                labels.append(model)
        res = simulate(params, t_end=args.t_end, output_dt=0.05, names=labels, progress=True)
        walls[variant] = res.wall_time + res.compile_time
        q = member_quantities(res, args.t_end)
        q.insert(0, "model", labels)
        q.insert(0, "variant", variant)
        frames.append(q)
    members = pd.concat(frames, ignore_index=True)
    write_csv(members, out / "late_window_members.csv")
    rows = []
    for model in MODELS:
        base = members[(members["model"] == model) & (members["variant"] == "base")]
        for variant in VARIANTS:
            g = members[(members["model"] == model) & (members["variant"] == variant)]
            for qname in QUANTITIES:
                v = g[qname].to_numpy(float)
                m = v.mean()
                half = stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else math.nan
                d, dlo, dhi = welch(base[qname], v) if variant != "base" else (0.0, math.nan, math.nan)
                rows.append(dict(model=model, variant=variant, quantity=qname, unit=QUANTITIES[qname][0],
                                 members=len(v), mean=m, mean_low=m - half, mean_high=m + half,
                                 change=d / base[qname].mean() if base[qname].mean() else math.nan,
                                 change_low=dlo / base[qname].mean() if base[qname].mean() else math.nan,
                                 change_high=dhi / base[qname].mean() if base[qname].mean() else math.nan,
                                 mean_steps=float(g["steps"].mean())))
    table = pd.DataFrame(rows)
    write_csv(table, out / "late_window.csv")
    with pd.option_context("display.width", 220, "display.max_columns", 20):
        print(table.to_string(index=False))
    print("wall per variant [s]:", {k: round(v, 1) for k, v in walls.items()},
          f"total {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
