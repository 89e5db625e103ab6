"""Convergence of the clearance models' claim quantities in element count (docs/paper-reproduction.md).

Shows: ensemble means (12 members, friction perturbed by 1e-6 relative — single impacts are
chaotic, docs/clearance.md) of CJ-M's peak contact force, max wear depth and max |θ| over
0–5 s with 8 and 16 panel elements. The step convergence is the validation record
`clearance_dt_convergence` (24 members).

Command:
    python studies/paper/clearance_convergence.py
"""
import numpy as np

from tisolar import preset, simulate


def main(members=12, t_end=5.0):
    print("| elements | mean peak F_N [N] | mean max wear [m] | mean max |θ| [rad] |")
    print("|---|---|---|---|")
    out = {}
    for ne in (8, 16):
        ps = [preset("CJ-M", {"panel.elem_count": ne, "joint.friction_coefficient": 0.15 * (1 + 1e-6 * k)})
              for k in range(members)]
        s = simulate(ps, t_end=t_end, output_dt=0.05).summary
        out[ne] = (s["max_abs_contact_force"].mean(), s["max_wear_depth"].mean(), s["max_abs_body_theta"].mean(),
                   s["max_abs_contact_force"].std() / np.sqrt(members))
        print(f"| {ne} | {out[ne][0]:.1f} ± {out[ne][3]:.1f} | {out[ne][1]:.4e} | {out[ne][2]:.5e} |", flush=True)
    return out


if __name__ == "__main__":
    main()
