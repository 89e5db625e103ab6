"""Models I, II, III in one batch: the paper's Figs 6–9 (connection type and spring preload).

Shows: body attitude (x, y, rotation), panel tip deflection, latch (lock) torque and
deployment angle for the fixed joint (I) and the revolute joint with 0.5π (II) and 0.75π
(III) preload, all under the sunrise thermal load with the attitude controller.

Command:
    python studies/paper/connection_type.py --out out/connection --t-end 120
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tisolar import preset, simulate


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/connection")
    ap.add_argument("--t-end", type=float, default=120.0)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = ["I", "II", "III"]
    res = simulate([preset(n) for n in names], t_end=args.t_end, output_dt=0.02, names=names, progress=True)
    res.save(out, plot=False)
    from tisolar.io.plotting import figure
    import matplotlib.pyplot as plt
    panels = [("body_x", "body x [m]", 1), ("body_y_rel", "body y [m]", 1), ("body_theta", "body rotation [rad]", 1),
              ("tip_y_rel", "tip deflection [m]", 1), ("latch_torque", "lock torque [N·m]", 1),
              ("deploy_angle", "deployment angle [deg]", 180 / np.pi)]
    fig, axes = figure(2, 3)
    for k, name in enumerate(names):
        d = res.instance(k)
        for ax, (col, lab, sc) in zip(axes.flat, panels):
            if name == "I" and col in ("latch_torque",):
                continue
            ax.plot(d["t"], d[col] * sc, lw=0.8, color=f"C{k}", label=f"Model {name}")
    for ax, (col, lab, _) in zip(axes.flat, panels):
        ax.set_xlabel("t [s]")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0, 0].legend()
    fig.tight_layout()
    fig.savefig(out / "connection_type.png", dpi=110)
    plt.close(fig)
    s = res.summary.set_index("model")
    cols = ["max_abs_body_x", "max_abs_body_y_rel", "max_abs_body_theta", "max_abs_latch_torque",
            "max_abs_deploy_angle_dev", "max_abs_tip_y_rel", "final_body_theta", "final_deploy_angle"]
    print(s[cols].to_string(float_format=lambda v: f"{v:.4g}"))
    # latch contact sides: count of output samples at each stop
    for k, name in enumerate(names[1:], start=1):
        d = res.instance(k)
        lt = d["latch_torque"].to_numpy()
        print(f"Model {name}: samples with lower-stop torque (>0): {np.sum(lt > 1e-9)}, "
              f"upper-stop torque (<0): {np.sum(lt < -1e-9)}; after 60 s: "
              f"{np.sum(lt[d['t'] > 60] > 1e-9)} / {np.sum(lt[d['t'] > 60] < -1e-9)}")
    return res


if __name__ == "__main__":
    main()
