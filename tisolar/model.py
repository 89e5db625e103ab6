"""Model: the static per-instance data of a batch, in Taichi fields (never written by a step)."""
from __future__ import annotations

from enum import IntEnum

import math

import numpy as np
import taichi as ti

from .dims import Dims
from .kernels.ancf import element_mass_pattern
from .params.instance import InstanceParams
from .thermal import steady_curvature

__all__ = ["JointKind", "ThermalMode", "Model", "build_model", "check_batch", "KERNEL_PARAMS"]


class JointKind(IntEnum):
    FIXED = 0
    IDEAL = 1
    CLEARANCE = 2


class ThermalMode(IntEnum):
    NONE = 0
    PRESCRIBED = 1
    FEM = 2


def _alpha_coefficients(rho: float):
    """Chung–Hulbert generalized-α parameters from ρ∞ (Arnold–Brüls notation)."""
    alpha_m = (2.0 * rho - 1.0) / (rho + 1.0)
    alpha_f = rho / (rho + 1.0)
    gamma = 0.5 + alpha_f - alpha_m
    beta = 0.25 * (gamma + 0.5) ** 2
    return alpha_m, alpha_f, gamma, beta


def _row(p: InstanceParams) -> dict:
    sp = p.section
    am, af, ga, be = _alpha_coefficients(p.integrator.rho_inf)
    fixed = p.joint.kind == "fixed"
    return dict(
        body_mass=p.body.mass, body_inertia=p.body.inertia,
        hinge_x=p.body.hinge_x, hinge_y=p.body.hinge_y, body_fixed=int(p.body.fixed),
        body_vx0=p.body.velocity_x, body_vy0=p.body.velocity_y, body_omega0=p.body.angular_velocity,
        elem_length=p.panel.length / p.panel.elem_count, ea=sp.ea, ei=sp.ei, rho_a=sp.rho_a,
        joint_kind=int({"fixed": JointKind.FIXED, "ideal": JointKind.IDEAL,
                        "clearance": JointKind.CLEARANCE}[p.joint.kind]),
        sleeve_r=p.joint.sleeve_radius, pin_r=p.joint.pin_radius, clearance=p.joint.clearance,
        contact_k=p.joint.effective_stiffness, contact_n=p.joint.contact_exponent,
        restitution=p.joint.restitution, v_impact_min=p.joint.min_impact_velocity,
        friction_cf=p.joint.friction_coefficient, friction_v0=p.joint.friction_v0,
        friction_v1=p.joint.friction_v1,
        wear_k=p.wear.wear_coefficient / p.wear.hardness, hinge_length=p.wear.hinge_length,
        e_star=1.0 / ((1 - p.joint.pin_poisson ** 2) / p.joint.pin_modulus
                      + (1 - p.joint.sleeve_poisson ** 2) / p.joint.sleeve_modulus),
        adaptive=int(p.integrator.adaptive), error_tol=p.integrator.error_tol,
        dense_solver=int(p.integrator.linear_solver == "dense"),
        jacobian_reuse=int(p.integrator.jacobian_reuse),
        late_start=p.metrics.late_window_start,
        spring_on=int(p.spring.enabled and not fixed), spring_k=p.spring.stiffness,
        spring_preload=p.spring.preload_angle,
        latch_on=int(p.latch.enabled and not fixed), latch_x1=p.latch.angle_lower,
        latch_x2=p.latch.angle_upper, latch_k=p.latch.stiffness, latch_e=p.latch.exponent,
        latch_c=p.latch.damping, latch_d=p.latch.damping_depth,
        ctrl_on=int(p.controller.enabled), kp=p.controller.kp, kd=p.controller.kd,
        ctrl_x=int(p.controller.control_x), ctrl_y=int(p.controller.control_y),
        ctrl_theta=int(p.controller.control_theta),
        ctrl_maneuver=int(p.controller.reference == "maneuver"),
        total_mass=p.body.mass + p.panel_mass,
        drive_on=int(p.drive.enabled), drive_f=p.drive.force_amplitude,
        drive_ramp=p.drive.ramp_time, drive_hold_end=p.drive.hold_end,
        thermal_mode=int({"none": ThermalMode.NONE, "prescribed": ThermalMode.PRESCRIBED,
                          "fem": ThermalMode.FEM}[p.thermal.load]),
        sunrise_time=p.thermal.sunrise_time, thermal_tau=p.thermal.time_constant,
        kappa_ss=steady_curvature(p) if p.thermal.load == "prescribed" else 0.0,
        eps_t_ss=p.thermal.axial_strain_steady,
        penumbra=p.thermal.penumbra_duration, penumbra_smooth=int(p.thermal.penumbra_shape == "smooth"),
        sun_ux=math.cos(p.thermal.sun_angle), sun_uy=math.sin(p.thermal.sun_angle),
        solar_flux=p.thermal.solar_flux, t_ref=p.thermal.initial_temperature, theta_th=p.thermal.theta,
        absorptivity=p.panel.absorptivity, emis_up=p.panel.emissivity_up, emis_low=p.panel.emissivity_low,
        face_h=p.panel.face_thickness, core_h=p.panel.core_thickness,
        face_rhoc=p.panel.face_density * p.panel.face_specific_heat,
        core_rhoc=p.panel.core_density * p.panel.core_specific_heat,
        face_k=p.panel.face_conductivity, core_k=p.panel.core_conductivity,
        face_eab=p.panel.face_modulus * p.panel.face_cte * p.panel.width,
        core_eab=p.panel.core_modulus * p.panel.core_cte * p.panel.width,
        tip_fx=p.tip_load.force_x, tip_fy=p.tip_load.force_y,
        dt_max=p.integrator.dt, dt_min=p.integrator.dt_min,
        alpha_m=am, alpha_f=af, gamma=ga, beta=be,
        newton_tol=p.integrator.newton_tol, newton_max_iter=p.integrator.newton_max_iter,
    )


_INT_PARAMS = {"body_fixed", "joint_kind", "spring_on", "latch_on", "ctrl_on", "ctrl_x",
               "ctrl_y", "ctrl_theta", "ctrl_maneuver", "drive_on", "thermal_mode",
               "newton_max_iter", "penumbra_smooth", "adaptive", "dense_solver", "jacobian_reuse"}
KERNEL_PARAMS = tuple(_row(InstanceParams()).keys())
"""Names of the per-instance kernel parameters (members of ``Model.par``)."""


@ti.data_oriented
class Model:
    """Static, per-instance data of a batch, in fields of a fixed capacity.

    Fields are allocated once per (element count, capacity) and reloaded for each batch
    (:meth:`load`), so the kernels compile once per process and hit Taichi's offline cache
    across processes; a batch uses slots ``0 … n_active − 1``.

    Attributes:
        dims: sizes; ``dims.instance_count`` is the capacity.
        params: the host-side :class:`InstanceParams` of the loaded batch.
        n_active: number of loaded instances.
        par: struct field (capacity,) with one member per name in :data:`KERNEL_PARAMS`
            (SI units; integer flags/enums for switches).
        mass_pattern: (4, 4) ∫SᵀS dξ of a unit element, shared by all instances.
    """

    def __init__(self, dims: Dims):
        self.dims = dims
        self.params: list[InstanceParams] = []
        self.n_active = 0
        members = {k: (ti.i32 if k in _INT_PARAMS else ti.f64) for k in KERNEL_PARAMS}
        self.par = ti.types.struct(**members).field(shape=dims.instance_count)
        self.mass_pattern = ti.field(ti.f64, shape=(4, 4))
        self.mass_pattern.from_numpy(element_mass_pattern())

    def load(self, params: list[InstanceParams]) -> None:
        """Write a batch's parameters into slots 0 … len(params) − 1."""
        check_batch(params)
        if batch_dims(params, self.dims.instance_count) != self.dims or len(params) > self.dims.instance_count:
            raise ValueError("batch does not fit this model's dims")
        rows = [_row(p) for p in params]
        pad = self.dims.instance_count - len(rows)
        rows = rows + [rows[-1]] * pad
        self.par.from_numpy({k: np.array([r[k] for r in rows],
                                         dtype=np.int32 if k in _INT_PARAMS else np.float64)
                             for k in KERNEL_PARAMS})
        self.params = list(params)
        self.n_active = len(params)


_SIZE_FIELDS = (("panel", "elem_count"), ("thermal", "face_elements"), ("thermal", "core_elements"),
                ("wear", "bin_count"))


def check_batch(params: list[InstanceParams]) -> None:
    """A batch must be non-empty and share the mesh sizes (compile-time constants)."""
    if not params:
        raise ValueError("a batch needs at least one instance")
    for sec, name in _SIZE_FIELDS:
        values = {getattr(getattr(p, sec), name) for p in params}
        if len(values) != 1:
            raise ValueError(f"{sec}.{name} must be equal across a batch (got {sorted(values)}); "
                             f"split the table into batches by {sec}.{name}")


def batch_dims(params: list[InstanceParams], capacity: int) -> Dims:
    """The :class:`Dims` of a (checked) batch for a given slot capacity."""
    p = params[0]
    return Dims(instance_count=capacity, elem_count=p.panel.elem_count,
                thermal_face_elements=p.thermal.face_elements,
                thermal_core_elements=p.thermal.core_elements, wear_bin_count=p.wear.bin_count)


def build_model(params: list[InstanceParams], *, capacity: int | None = None) -> Model:
    """Allocate a Model sized for ``params`` (or ``capacity``) and load them."""
    check_batch(params)
    m = Model(batch_dims(params, capacity or len(params)))
    m.load(params)
    return m
