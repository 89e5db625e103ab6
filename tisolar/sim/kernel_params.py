"""The per-instance parameters the kernels read (the members of ``Model.par``), declared once.

Each member is either

- a **plain path** of a section field: its kernel name is the path with the dot replaced
  (``joint.friction_coefficient`` → ``p.joint_friction_coefficient``), its type follows the
  field's (bool and int → i32, float → f64, a choice → i32 code of the enum in :data:`ENUMS`,
  matched by name), and its value is the field's; or
- a **named derivation**: a quantity of the physics computed from several fields (EA, E*,
  the α-coefficients…), each with its unit and formula in :data:`DERIVED`.

Nothing else writes a kernel parameter, so a section field and its kernel member cannot
drift apart, and the kernels read the user's names.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable, NamedTuple

from .enums import (JointKind, LinearSolver, NewtonStop, PenumbraShape, ReferenceKind,
                    ThermalCoupling, ThermalMode)
from ..params.instance import InstanceParams
from ..params.sections import SECTION_TYPES

__all__ = ["PLAIN_PATHS", "ENUMS", "DERIVED", "Derived", "kernel_name", "member_types", "kernel_row",
           "alpha_coefficients"]

PLAIN_PATHS = tuple(f"{section}.{f.name}" for section, cls in SECTION_TYPES.items()
                    for f in dataclasses.fields(cls) if f.metadata.get("kernel"))
"""Section fields the kernels read as they are: those declared with ``param(..., kernel=True)``."""

ENUMS = {"joint.kind": JointKind, "thermal.load": ThermalMode, "controller.reference": ReferenceKind,
         "thermal.penumbra_shape": PenumbraShape, "integrator.linear_solver": LinearSolver,
         "thermal.coupling": ThermalCoupling, "integrator.newton_stop": NewtonStop}
"""Choice-valued fields → the enum whose member names are their choices, upper-cased."""


def alpha_coefficients(rho: float) -> tuple[float, float, float, float]:
    """Chung–Hulbert generalized-α parameters (α_m, α_f, γ, β) from ρ∞ (Arnold–Brüls notation)."""
    alpha_m = (2.0 * rho - 1.0) / (rho + 1.0)
    alpha_f = rho / (rho + 1.0)
    gamma = 0.5 + alpha_f - alpha_m
    beta = 0.25 * (gamma + 0.5) ** 2
    return alpha_m, alpha_f, gamma, beta


class Derived(NamedTuple):
    integer: bool
    doc: str
    value: Callable[[InstanceParams], float]


def _e_star(p: InstanceParams) -> float:
    j = p.joint
    return 1.0 / ((1 - j.pin_poisson ** 2) / j.pin_modulus + (1 - j.sleeve_poisson ** 2) / j.sleeve_modulus)


def _steady_curvature(p: InstanceParams) -> float:
    from .thermal import steady_curvature
    return steady_curvature(p) if p.thermal.load == "prescribed" else 0.0


def _hinge_mechanism_on(p: InstanceParams, section: str) -> int:
    # a fixed joint has no hinge: its spring and latch do not act
    return int(getattr(p, section).enabled and p.joint.kind != "fixed")


DERIVED: dict[str, Derived] = {
    "body_inertia": Derived(False, "body moment of inertia m (a² + b²)/12 [kg·m²]", lambda p: p.body.inertia),
    "elem_length": Derived(False, "element length l = L / n_e [m]", lambda p: p.panel.length / p.panel.elem_count),
    "ea": Derived(False, "axial stiffness EA of the sandwich [N]", lambda p: p.section.ea),
    "ei": Derived(False, "bending stiffness EI of the sandwich [N·m²]", lambda p: p.section.ei),
    "rho_a": Derived(False, "mass per length ρA [kg/m]", lambda p: p.section.rho_a),
    "total_mass": Derived(False, "body + panel mass [kg] (the rigid manoeuvre's reference)",
                          lambda p: p.body.mass + p.panel_mass),
    "joint_clearance": Derived(False, "radial clearance c = R_s − R_p [m]", lambda p: p.joint.clearance),
    "contact_k": Derived(False, "contact stiffness K used by eq (55) [N/m^n]: the paper's or eq (56)",
                         lambda p: p.joint.effective_stiffness),
    "e_star": Derived(False, "contact modulus E* = 1/((1−ν_p²)/E_p + (1−ν_s²)/E_s) [Pa]", _e_star),
    "wear_k": Derived(False, "Archard K_W / H [1/Pa]", lambda p: p.wear.wear_coefficient / p.wear.hardness),
    "spring_on": Derived(True, "torsional spring acts (enabled and the joint is not fixed)",
                         lambda p: _hinge_mechanism_on(p, "spring")),
    "latch_on": Derived(True, "latch acts (enabled and the joint is not fixed)",
                        lambda p: _hinge_mechanism_on(p, "latch")),
    "kappa_ss": Derived(False, "steady thermal curvature of the prescribed load [1/m] (0 otherwise)",
                        _steady_curvature),
    "sun_ux": Derived(False, "sun direction, x component [-]", lambda p: math.cos(p.thermal.sun_angle)),
    "sun_uy": Derived(False, "sun direction, y component [-]", lambda p: math.sin(p.thermal.sun_angle)),
    "face_rhoc": Derived(False, "face-sheet ρc [J/(m³·K)]",
                         lambda p: p.panel.face_density * p.panel.face_specific_heat),
    "core_rhoc": Derived(False, "core ρc [J/(m³·K)]", lambda p: p.panel.core_density * p.panel.core_specific_heat),
    "face_eab": Derived(False, "face-sheet E·α·b [N/K]",
                        lambda p: p.panel.face_modulus * p.panel.face_cte * p.panel.width),
    "core_eab": Derived(False, "core E·α·b [N/K]", lambda p: p.panel.core_modulus * p.panel.core_cte * p.panel.width),
    "alpha_m": Derived(False, "generalized-α α_m from ρ∞", lambda p: alpha_coefficients(p.integrator.rho_inf)[0]),
    "alpha_f": Derived(False, "generalized-α α_f from ρ∞", lambda p: alpha_coefficients(p.integrator.rho_inf)[1]),
    "gamma": Derived(False, "generalized-α γ from ρ∞", lambda p: alpha_coefficients(p.integrator.rho_inf)[2]),
    "beta": Derived(False, "generalized-α β from ρ∞", lambda p: alpha_coefficients(p.integrator.rho_inf)[3]),
}
"""Kernel members that are quantities derived from several fields."""


def kernel_name(path: str) -> str:
    """``section.field`` → the kernel member name ``section_field``."""
    return path.replace(".", "_")


def _field(path: str) -> dataclasses.Field:
    sec, name = path.split(".")
    return {f.name: f for f in dataclasses.fields(SECTION_TYPES[sec])}[name]


def member_types() -> dict[str, bool]:
    """Kernel member name → whether it is an integer (i32; else f64), in declaration order."""
    out = {}
    for path in PLAIN_PATHS:
        default = _field(path).default
        out[kernel_name(path)] = path in ENUMS or isinstance(default, (bool, int))
    for name, d in DERIVED.items():
        if name in out:
            raise ValueError(f"derived kernel parameter {name!r} shadows a plain path")
        out[name] = d.integer
    return out


def kernel_row(p: InstanceParams) -> dict[str, float | int]:
    """One instance's kernel parameters."""
    row = {}
    for path in PLAIN_PATHS:
        sec, name = path.split(".")
        v = getattr(getattr(p, sec), name)
        if path in ENUMS:
            v = int(ENUMS[path][v.upper()])
        elif isinstance(v, bool):
            v = int(v)
        row[kernel_name(path)] = v
    for name, d in DERIVED.items():
        row[name] = d.value(p)
    return row
