"""Closed-form thermal relations of the sandwich panel (host side).

Used for the default prescribed thermal curvature and as the reference of the thermal
validation records. The through-thickness FEM column lives in :mod:`tisolar.sim.kernels`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import STEFAN_BOLTZMANN

__all__ = ["STEFAN_BOLTZMANN", "steady_curvature", "SteadyProfile", "steady_state", "ThermalLoads",
           "section_thermal_loads", "layer_stack"]



def layer_stack(panel):
    """Layers bottom → top as (thickness, E, α, ρ, c, k) tuples, y measured from mid-plane."""
    f = (panel.face_thickness, panel.face_modulus, panel.face_cte, panel.face_density,
         panel.face_specific_heat, panel.face_conductivity)
    c = (panel.core_thickness, panel.core_modulus, panel.core_cte, panel.core_density,
         panel.core_specific_heat, panel.core_conductivity)
    return [f, c, f]


@dataclass(frozen=True)
class SteadyProfile:
    """Steady through-thickness temperature: piecewise linear through the layers.

    Attributes:
        y: interface coordinates bottom → top [m], shape (4,).
        temperature: temperatures at ``y`` [K].
        heat_flux: conducted flux from the upper to the lower face [W/m²].
    """
    y: np.ndarray
    temperature: np.ndarray
    heat_flux: float

    @property
    def t_up(self) -> float:
        return float(self.temperature[-1])

    @property
    def t_low(self) -> float:
        return float(self.temperature[0])

    @property
    def delta_t(self) -> float:
        return self.t_up - self.t_low


def steady_state(panel, thermal, *, cos_incidence: float = 1.0) -> SteadyProfile:
    """Steady 1-D radiation/conduction balance of the sandwich in full sun.

    Upper face: α_s S_0 cos θ = ε_up σ T_up⁴ + q; lower face: q = ε_low σ T_low⁴;
    conduction: T_up − T_low = q Σ h_i/k_i (series resistances of the three layers).
    Solved by Newton on T_low to machine precision.
    """
    layers = layer_stack(panel)
    resistance = sum(h / k for h, _, _, _, _, k in layers)
    absorbed = panel.absorptivity * thermal.solar_flux * cos_incidence
    s, eu, el = STEFAN_BOLTZMANN, panel.emissivity_up, panel.emissivity_low
    t_low = (absorbed / ((eu + el) * s)) ** 0.25
    for _ in range(50):
        q = el * s * t_low ** 4
        t_up = t_low + q * resistance
        f = eu * s * t_up ** 4 + q - absorbed
        dq = 4.0 * el * s * t_low ** 3
        df = 4.0 * eu * s * t_up ** 3 * (1.0 + dq * resistance) + dq
        step = f / df
        t_low -= step
        if abs(step) < 1e-13 * t_low:
            break
    q = el * s * t_low ** 4
    y = [-0.5 * sum(h for h, *_ in layers)]
    temps = [t_low]
    for h, _, _, _, _, k in layers:
        y.append(y[-1] + h)
        temps.append(temps[-1] + q * h / k)
    return SteadyProfile(y=np.array(y), temperature=np.array(temps), heat_flux=q)


@dataclass(frozen=True)
class ThermalLoads:
    """Thermal stress resultants of a temperature profile.

    Attributes:
        axial_strain: free thermal axial strain ε_T = N_T / EA [-].
        curvature: free thermal curvature κ_T = −M_T / EI [1/m] in the ANCF sign
            convention (counter-clockwise positive; a hotter upper face gives κ_T < 0).
        force: N_T = ∫ E α (T − T_0) dA [N].
        moment: M_T = ∫ E α (T − T_0) y dA [N·m].
    """
    axial_strain: float
    curvature: float
    force: float
    moment: float


def section_thermal_loads(panel, y, temperature, t_ref) -> ThermalLoads:
    """ε_T and κ_T of a piecewise-linear profile given at nodes ``y`` (bottom → top).

    The integrals are exact for a profile linear between nodes, with each node interval
    assigned to the layer that contains it (nodes must include the layer interfaces).
    """
    from ..params.instance import section_properties
    sp = section_properties(panel)
    layers = layer_stack(panel)
    bounds = np.cumsum([0.0] + [h for h, *_ in layers]) - 0.5 * sp.thickness
    y = np.asarray(y, float)
    dt = np.asarray(temperature, float) - t_ref
    n_t = m_t = 0.0
    for a in range(len(y) - 1):
        ya, yb = y[a], y[a + 1]
        mid = 0.5 * (ya + yb)
        k = min(int(np.searchsorted(bounds, mid) - 1), len(layers) - 1)
        _, e, alpha, *_ = layers[k]
        h = yb - ya
        ta, tb = dt[a], dt[a + 1]
        n_t += e * alpha * panel.width * h * 0.5 * (ta + tb)
        # ∫ T(y) y dy for linear T on [ya, yb]
        m_t += e * alpha * panel.width * h * (ta * (2 * ya + yb) + tb * (ya + 2 * yb)) / 6.0
    return ThermalLoads(axial_strain=n_t / sp.ea, curvature=-m_t / sp.ei, force=n_t, moment=m_t)


def steady_curvature(p) -> float:
    """κ_ss [1/m] of an instance (:class:`tisolar.params.InstanceParams`): its
    ``thermal.curvature_steady`` if given, else the closed-form steady sandwich balance
    (the prescribed thermal load's plateau)."""
    if p.thermal.curvature_steady is not None:
        return float(p.thermal.curvature_steady)
    ss = steady_state(p.panel, p.thermal)
    return section_thermal_loads(p.panel, ss.y, ss.temperature, p.thermal.initial_temperature).curvature
