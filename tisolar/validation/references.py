"""Closed-form and independent reference solutions used by the validation ladder."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["EB_CANTILEVER_BETA_L", "cantilever_frequencies", "elastica_tip", "arc_tip"]

EB_CANTILEVER_BETA_L = (1.8751040687119611, 4.6940911329741745, 7.8547574382376126)
"""Roots of cos(βL) cosh(βL) = −1 (clamped–free Euler–Bernoulli beam)."""


def cantilever_frequencies(ei: float, rho_a: float, length: float, count: int = 3) -> np.ndarray:
    """Euler–Bernoulli cantilever natural frequencies ω_k = (β_k L)² √(EI/(ρA L⁴)) [rad/s]."""
    return np.array([b ** 2 * math.sqrt(ei / (rho_a * length ** 4)) for b in EB_CANTILEVER_BETA_L[:count]])


def elastica_tip(load_parameter: float) -> tuple[float, float]:
    """Tip displacement of an inextensible cantilever under a transverse dead tip load.

    Solves EI θ″ = −P cos θ, θ(0) = 0, θ′(L) = 0 in s/L with scipy's collocation BVP solver
    (tolerance 1e-10) and integrates x′ = cos θ, y′ = sin θ.

    Args:
        load_parameter: P L² / EI.

    Returns:
        (u/L, w/L): axial shortening and transverse deflection, both divided by L.
    """
    from scipy.integrate import solve_bvp

    k = load_parameter

    def rhs(s, y):
        th, dth, x, w = y
        return np.vstack([dth, -k * np.cos(th), np.cos(th), np.sin(th)])

    def bc(ya, yb):
        return np.array([ya[0], yb[1], ya[2], ya[3]])

    s = np.linspace(0.0, 1.0, 201)
    guess = np.vstack([k * (s - 0.5 * s ** 2), k * (1 - s), s, k * s ** 2 / 2])
    sol = solve_bvp(rhs, bc, s, guess, tol=1e-10, max_nodes=200000)
    if not sol.success:
        raise RuntimeError(f"elastica BVP did not converge: {sol.message}")
    _, _, x, w = sol.sol(1.0)
    return 1.0 - x, w


def arc_tip(curvature: float, length: float) -> tuple[float, float]:
    """Tip of an inextensible beam bent to a circular arc of constant curvature κ: (x, y) [m]."""
    k = curvature
    return math.sin(k * length) / k, (1.0 - math.cos(k * length)) / k


def thermal_column_reference(panel, thermal, times, *, face_elements: int = 4, core_elements: int = 240,
                             rtol: float = 1e-10):
    """Fine-mesh stiff reference of the sandwich column (flat panel, full incidence).

    The same physics as the tisolar column (eqs 40–45: linear elements, lumped capacity,
    radiation from both faces, sun flux on the top), on a 240-element core and 4-element
    faces, integrated by scipy's Radau with a banded Jacobian at rtol = 1e-10.

    Returns:
        (n_times, n_nodes) nodal temperatures [K], bottom → top, at ``times`` [s].
    """
    from scipy.integrate import solve_ivp
    from scipy.sparse import diags

    from ..sim.thermal import STEFAN_BOLTZMANN as SIG

    layers = [(panel.face_thickness, panel.face_density * panel.face_specific_heat, panel.face_conductivity, face_elements),
              (panel.core_thickness, panel.core_density * panel.core_specific_heat, panel.core_conductivity, core_elements),
              (panel.face_thickness, panel.face_density * panel.face_specific_heat, panel.face_conductivity, face_elements)]
    hs, rcs, ks = [], [], []
    for h, rc, k, n in layers:
        hs += [h / n] * n
        rcs += [rc] * n
        ks += [k] * n
    hs, rcs, ks = map(np.array, (hs, rcs, ks))
    nn = len(hs) + 1
    cap = np.zeros(nn)
    cap[:-1] += 0.5 * rcs * hs
    cap[1:] += 0.5 * rcs * hs
    g = ks / hs
    main = np.zeros(nn)
    main[:-1] += g
    main[1:] += g
    kmat = diags([-g, main, -g], [-1, 0, 1]).toarray()
    s0, t_sun, pen = thermal.solar_flux, thermal.sunrise_time, thermal.penumbra_duration
    smooth = thermal.penumbra_shape == "smooth"

    def flux(t):
        if t >= t_sun + pen:
            return s0
        if t <= t_sun:
            return 0.0
        u = (t - t_sun) / pen
        return s0 * (u * u * (3 - 2 * u) if smooth else u)

    def rhs(t, x):
        f = -kmat @ x
        f[0] -= panel.emissivity_low * SIG * x[0] ** 4
        f[-1] += panel.absorptivity * flux(t) - panel.emissivity_up * SIG * x[-1] ** 4
        return f / cap

    def jac(t, x):
        j = -kmat.copy()
        j[0, 0] -= 4 * panel.emissivity_low * SIG * x[0] ** 3
        j[-1, -1] -= 4 * panel.emissivity_up * SIG * x[-1] ** 3
        return j / cap[:, None]

    x0 = np.full(nn, thermal.initial_temperature)
    # integrate piecewise so the solver sees the kinks of the flux schedule
    breaks = sorted({0.0, t_sun, t_sun + pen, float(times[-1])})
    out = []
    x = x0
    for a, b in zip(breaks[:-1], breaks[1:]):
        if b <= a:
            continue
        sel = [t for t in times if a <= t <= b and (not out or t > a)]
        sol = solve_ivp(rhs, (a, b), x, method="Radau", jac=jac, rtol=rtol, atol=rtol * 300,
                        t_eval=sel if sel else None, dense_output=False)
        if not sol.success:
            raise RuntimeError(sol.message)
        if sel:
            out.append(sol.y.T)
        x = sol.y[:, -1] if not sel or sel[-1] < b else sol.y[:, -1]
        if sel and sel[-1] < b:
            x = solve_ivp(rhs, (sel[-1], b), sol.y[:, -1], method="Radau", jac=jac, rtol=rtol,
                          atol=rtol * 300).y[:, -1]
    res = np.vstack(out)
    if len(res) != len(times):
        raise RuntimeError("reference sampling mismatch")
    return res
