"""Step-size and tolerance scan of one CJ-M run (docs/clearance.md, 'what is and is not a
converged quantity').

Shows: steps, peak contact force over every step, impacts, max wear depth and the body
rotation at 5 s for five (dt_max, error_tol) variants of the same instance. The attitude and
the wear converge; the peak of a rattling impact sequence does not (it is chaotic).

Command:
    python studies/validation/clearance_step_scan.py
"""
from tisolar import preset, simulate

CASES = [(1e-3, 1e-8), (5e-4, 1e-8), (1e-3, 1e-9), (5e-4, 1e-9), (1e-3, 1e-10)]


def main(t_end=5.0):
    res = simulate([preset("CJ-M", {"integrator.dt": dt, "integrator.error_tol": tol}) for dt, tol in CASES],
                   t_end=t_end, output_dt=0.01)
    print("| dt_max | error_tol | steps | peak F_N (every step) | impacts | max wear depth | body θ(5 s) |")
    print("|---|---|---|---|---|---|---|")
    for k, (dt, tol) in enumerate(CASES):
        s = res.summary.iloc[k]
        print(f"| {dt:g} | {tol:g} | {int(s['steps']):,} | {s['max_abs_contact_force']:.1f} N | {int(s['impacts'])} | "
              f"{s['max_wear_depth']:.4e} m | {s['final_body_theta']:.5e} |")
    return res


if __name__ == "__main__":
    main()
