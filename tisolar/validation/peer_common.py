"""Plain-Python pieces shared by the Exudyn peer models (no Exudyn import here)."""
from __future__ import annotations

__all__ = ["bistop", "solver_settings"]


def solver_settings(exu, p, t_end: float, h: float):
    """Exudyn's simulation settings the peer builds share: index-3 generalized-α with the
    instance's ρ∞ at the fixed step h; modified Newton (as in the reference timings) with the
    absolute residual tolerance raised to 1e-6 N, since Exudyn's default 1e-10 N is below the
    round-off of EA·ε for EA = 7e7 N (docs/validation.md); no solution file."""
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = int(round(t_end / h))
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.generalizedAlpha.spectralRadius = p.integrator.rho_inf
    ss.timeIntegration.generalizedAlpha.useIndex2Constraints = False
    ss.timeIntegration.generalizedAlpha.useNewmark = False
    ss.timeIntegration.newton.useModifiedNewton = True
    ss.timeIntegration.newton.relativeTolerance = 1e-10
    ss.timeIntegration.newton.absoluteTolerance = 1e-6
    ss.solution.file.write = False
    ss.linearSolver.solverType = exu.LinearSolverType.EXUdense
    return ss


def bistop(phi: float, phid: float, lat) -> float:
    """Eqs (2)–(4), the reading of tisolar.sim.kernels.mechanisms.bistop_torque, written again in
    plain Python for the peer code's torque user functions [N·m]."""
    def step(x, x0, h0, x1, h1):
        if x <= x0:
            return h0
        if x >= x1:
            return h1
        u = (x - x0) / (x1 - x0)
        return h0 + (h1 - h0) * u * u * (3 - 2 * u)
    x1, x2, k, e, c, d = (lat.angle_lower, lat.angle_upper, lat.stiffness, lat.exponent, lat.damping,
                          lat.damping_depth)
    if phi < x1:
        return max(k * (x1 - phi) ** e - phid * step(phi, x1 - d, c, x1, 0.0), 0.0)
    if phi > x2:
        return min(-k * (phi - x2) ** e - phid * step(phi, x2, 0.0, x2 + d, c), 0.0)
    return 0.0
