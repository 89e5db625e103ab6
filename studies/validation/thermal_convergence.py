"""Mesh and step convergence of the through-thickness thermal column (docs/thermal.md).

Shows: the max error of ΔT(t) over 0–120 s (relative to the steady ΔT) and of t90 against
a 248-element scipy Radau reference, for core meshes of 4–48 elements and steps of 1e-2 and
1e-3 s (flat panel, full sun after the 8.5 s penumbra; Crank–Nicolson).

Command:
    python studies/validation/thermal_convergence.py
"""
from __future__ import annotations

import numpy as np

from tisolar.sim.thermal import steady_state
from tisolar.validation.ladder import t90, thermal_history, thermal_panel
from tisolar.validation.references import thermal_column_reference


def main():
    times = np.round(np.arange(0.0, 120.0 + 1e-9, 0.25), 10)
    p0 = thermal_panel()
    dss = steady_state(p0.panel, p0.thermal).delta_t
    ref_nodes = thermal_column_reference(p0.panel, p0.thermal, times)
    ref = ref_nodes[:, -1] - ref_nodes[:, 0]
    ref2 = thermal_column_reference(p0.panel, p0.thermal, times, core_elements=480, face_elements=8)
    ref2 = ref2[:, -1] - ref2[:, 0]
    t90_ref = t90(times, ref, dss, p0.thermal.sunrise_time)
    print(f"reference: 240 vs 480 core elements differ by {np.max(np.abs(ref - ref2)) / dss:.2e} (rel. to ΔT_ss)")
    print(f"steady ΔT (closed form) = {dss:.6f} K; reference t90 = {t90_ref:.4f} s after sunrise; "
          f"ΔT(60 s) = {np.interp(60, times, ref):.4f} K, ΔT(120 s) = {np.interp(120, times, ref):.4f} K")
    print("| core elements | dt [s] | max abs ΔT error / ΔT_ss | t90 error [s] |")
    print("|---|---|---|---|")
    for nc in (4, 8, 12, 24, 48):
        for dt in (1e-2, 1e-3):
            d = thermal_history(thermal_panel(**{"thermal.core_elements": nc}), times, dt)
            err = np.max(np.abs(d - ref)) / dss
            print(f"| {nc} | {dt:g} | {err:.2e} | {t90(times, d, dss, p0.thermal.sunrise_time) - t90_ref:+.4f} |",
                  flush=True)


if __name__ == "__main__":
    main()
