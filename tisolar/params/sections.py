"""Frozen parameter sections for one spacecraft instance.

Defaults are the paper's values (Li, Wang, Huang 2019, Table 1 and Section 6) unless a
docstring says otherwise. Angles are radians, everything SI. Deviations and readings of
loose passages are recorded in ``docs/parameters.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .fields import param, validate_section

__all__ = [
    "BodyParams", "PanelParams", "JointParams", "SpringParams", "LatchParams",
    "ControllerParams", "DriveParams", "ThermalParams", "TipLoadParams", "IntegratorParams", "WearParams",
    "MetricsParams",
    "SECTION_TYPES", "parameter_lines",
]

DEG = math.pi / 180.0


class _Section:
    _name = ""

    def __post_init__(self):
        validate_section(self, self._name)


@dataclass(frozen=True)
class BodyParams(_Section):
    """Rigid spacecraft main body (planar: x, y, rotation about z)."""
    _name = "body"
    mass: float = param(2000.0, "kg", "body mass m_b (Sect. 6)", lo=0.0, lo_open=True, kernel=True)
    size_x: float = param(1.0, "m", "body edge length along body x (Sect. 6: 1 m cube)", lo=0.0, lo_open=True)
    size_y: float = param(1.0, "m", "body edge length along body y", lo=0.0, lo_open=True)
    hinge_x: float = param(0.5, "m", "hinge position in body frame, x (on the +x face)", lo=-10.0, hi=10.0,
                           kernel=True)
    hinge_y: float = param(0.0, "m", "hinge position in body frame, y", lo=-10.0, hi=10.0, kernel=True)
    fixed: bool = param(False, "-", "clamp the body to the ground (validation cases only)", kernel=True)
    velocity_x: float = param(0.0, "m/s", "initial body velocity, x", lo=-100.0, hi=100.0, kernel=True)
    velocity_y: float = param(0.0, "m/s", "initial body velocity, y", lo=-100.0, hi=100.0, kernel=True)
    angular_velocity: float = param(0.0, "rad/s", "initial rigid spin of the whole spacecraft", lo=-10.0, hi=10.0,
                                    kernel=True)

    @property
    def inertia(self) -> float:
        """Moment of inertia about the centre of mass, m (a² + b²)/12 [kg·m²]."""
        return self.mass * (self.size_x ** 2 + self.size_y ** 2) / 12.0


@dataclass(frozen=True)
class PanelParams(_Section):
    """Sandwich panel: aluminium face sheets on an aluminium honeycomb core (Table 1).

    Section properties (EA, EI, ρA) are derived from the layers in
    :mod:`tisolar.params.instance`, never typed in.
    """
    _name = "panel"
    length: float = param(8.0, "m", "panel length L", lo=0.0, lo_open=True)
    width: float = param(2.0, "m", "panel width b", lo=0.0, lo_open=True)
    elem_count: int = param(8, "-", "number of planar ANCF elements (Sect. 6: 8)", lo=1, hi=64)
    face_thickness: float = param(2.54e-4, "m", "thickness of each face sheet h_f", lo=0.0, lo_open=True,
                                  kernel=True)
    core_thickness: float = param(0.0254, "m", "honeycomb core thickness h_c", lo=0.0, lo_open=True,
                                  kernel=True)
    face_density: float = param(2800.0, "kg/m³", "face sheet density ρ_f", lo=0.0, lo_open=True)
    core_density: float = param(30.0, "kg/m³", "core density ρ_c", lo=0.0, lo_open=True)
    face_modulus: float = param(6.89e10, "Pa", "face sheet Young's modulus E_f", lo=0.0, lo_open=True)
    core_modulus: float = param(4.23e5, "Pa", "core Young's modulus E_c", lo=0.0)
    face_cte: float = param(2.32e-5, "1/K", "face sheet thermal expansion α_f", lo=0.0)
    core_cte: float = param(2.38e-5, "1/K", "core thermal expansion α_c", lo=0.0)
    face_specific_heat: float = param(960.0, "J/(kg·K)", "face sheet specific heat c_f", lo=0.0, lo_open=True)
    core_specific_heat: float = param(920.0, "J/(kg·K)", "core specific heat c_c", lo=0.0, lo_open=True)
    face_conductivity: float = param(168.0, "W/(m·K)", "face sheet conductivity k_f", lo=0.0, lo_open=True,
                                     kernel=True)
    core_conductivity: float = param(1.2, "W/(m·K)", "core through-thickness conductivity k_c", lo=0.0, lo_open=True,
                                     kernel=True)
    absorptivity: float = param(0.79, "-", "solar absorptivity of the upper face α_s", lo=0.0, hi=1.0,
                                kernel=True)
    emissivity_up: float = param(0.81, "-", "emissivity of the upper face ε_up", lo=0.0, hi=1.0, kernel=True)
    emissivity_low: float = param(0.86, "-", "emissivity of the lower face ε_low", lo=0.0, hi=1.0,
                                  kernel=True)


@dataclass(frozen=True)
class JointParams(_Section):
    """Connection between body and panel root: fixed, ideal revolute, or revolute with clearance.

    Clearance joint (paper Sect. 4): the sleeve (radius R_s, on the body at the hinge point)
    and the pin (radius R_p, at the panel root node) interact through the Lankarani–Nikravesh
    normal force F_N = K δⁿ [1 + 3(1 − c_e²) δ̇ / (4 δ̇⁻)] (eq 55) and the modified Coulomb
    friction F_T = −c_f c_d(|v_t|) F_N sign(v_t) (eqs 57–58). Defaults: the paper's K, n,
    c_e, c_f; v0, v1 and the material data are ours (docs/clearance.md).
    """
    _name = "joint"
    kind: str = param("ideal", "-", "fixed | ideal (revolute) | clearance (revolute with clearance)",
                      choices=("fixed", "ideal", "clearance"), kernel=True)
    pin_radius: float = param(0.01, "m", "hinge pin radius R_p (Sect. 6)", lo=0.0, lo_open=True, kernel=True)
    sleeve_radius: float = param(0.0102, "m", "sleeve radius R_s (Sect. 6)", lo=0.0, lo_open=True,
                                 kernel=True)
    contact_stiffness_model: str = param("paper", "-", "paper: K = contact_stiffness | hertz: eq (56) from the materials",
                                         choices=("paper", "hertz"))
    contact_stiffness: float = param(7.39e10, "N/m^n", "contact stiffness K (Sect. 6)", lo=0.0, lo_open=True)
    contact_exponent: float = param(1.5, "-", "force exponent n (1.5 for metals)", lo=1.0, hi=3.0,
                                    kernel=True)
    restitution: float = param(0.9, "-", "coefficient of restitution c_e (Sect. 6)", lo=0.0, hi=1.0,
                               kernel=True)
    min_impact_velocity: float = param(1e-4, "m/s", "floor on δ̇⁻ in eq (55) (grazing contacts)", lo=1e-12, hi=1.0,
                                       kernel=True)
    friction_coefficient: float = param(0.15, "-", "friction coefficient c_f (Sect. 6)", lo=0.0, hi=2.0,
                                        kernel=True)
    friction_v0: float = param(1e-4, "m/s", "slip speed below which friction vanishes, eq (58)", lo=0.0,
                               kernel=True)
    friction_v1: float = param(1e-3, "m/s", "slip speed above which friction is fully developed, eq (58)", lo=0.0, lo_open=True,
                               kernel=True)
    pin_modulus: float = param(2.07e11, "Pa", "pin (steel) Young's modulus, eq (56)", lo=0.0, lo_open=True)
    pin_poisson: float = param(0.3, "-", "pin (steel) Poisson ratio, eq (56)", lo=0.0, hi=0.5, hi_open=True)
    sleeve_modulus: float = param(9.6e10, "Pa", "sleeve (brass) Young's modulus, eq (56)", lo=0.0, lo_open=True)
    sleeve_poisson: float = param(0.34, "-", "sleeve (brass) Poisson ratio, eq (56)", lo=0.0, hi=0.5, hi_open=True)

    def __post_init__(self):
        super().__post_init__()
        from .fields import ParamError
        if self.sleeve_radius < self.pin_radius:
            raise ParamError(f"joint.sleeve_radius = {self.sleeve_radius!r} must be >= "
                             f"joint.pin_radius = {self.pin_radius!r}")
        if self.kind == "clearance" and self.sleeve_radius == self.pin_radius:
            raise ParamError("joint.kind = 'clearance' needs joint.sleeve_radius > joint.pin_radius")
        if self.friction_v1 <= self.friction_v0:
            raise ParamError(f"joint.friction_v1 = {self.friction_v1!r} must exceed "
                             f"joint.friction_v0 = {self.friction_v0!r}")

    @property
    def clearance(self) -> float:
        """Radial clearance c = R_s − R_p [m]."""
        return self.sleeve_radius - self.pin_radius

    @property
    def hertz_stiffness(self) -> float:
        """Eq (56): K = 4/(3π(σ_s + σ_p)) · (R_s R_p/(R_s − R_p))^½, σ_k = (1 − ν_k²)/(π E_k) [N/m^1.5]."""
        sig_s = (1 - self.sleeve_poisson ** 2) / (math.pi * self.sleeve_modulus)
        sig_p = (1 - self.pin_poisson ** 2) / (math.pi * self.pin_modulus)
        r = self.sleeve_radius * self.pin_radius / max(self.sleeve_radius - self.pin_radius, 1e-300)
        return 4.0 / (3.0 * math.pi * (sig_s + sig_p)) * math.sqrt(r)

    @property
    def effective_stiffness(self) -> float:
        """The K used by the contact law [N/m^n]."""
        return self.contact_stiffness if self.contact_stiffness_model == "paper" else self.hertz_stiffness


@dataclass(frozen=True)
class WearParams(_Section):
    """Archard wear of the sleeve, eqs (59)–(60): dh = (K_W/H) p ds, as a profile around the sleeve.

    The contact pressure is the Hertz line-contact pressure of a pin in a conforming
    sleeve over the hinge length (the paper gives neither; docs/clearance.md).
    """
    _name = "wear"
    hinge_length: float = param(0.05, "m", "axial length of the pin–sleeve contact", lo=0.0, lo_open=True,
                                kernel=True)
    wear_coefficient: float = param(6e-4, "-", "dimensionless Archard coefficient K_W (60/40 brass on steel)", lo=0.0)
    hardness: float = param(0.93e9, "Pa", "hardness H of the softer (brass) sleeve", lo=0.0, lo_open=True)
    bin_count: int = param(360, "-", "angular bins of the wear profile around the sleeve", lo=8, hi=3600)


@dataclass(frozen=True)
class SpringParams(_Section):
    """Torsional deployment spring, eq (1): T = K_s (θ_pre − φ)."""
    _name = "spring"
    enabled: bool = param(True, "-", "apply the spring torque (ignored for a fixed joint)")
    stiffness: float = param(0.075, "N·m/rad", "torsional stiffness K_s (Sect. 6)", lo=0.0, kernel=True)
    preload_angle: float = param(0.75 * math.pi, "rad", "preload angle θ_pre (Model III: 0.75π)", lo=0.0, hi=4 * math.pi,
                                 kernel=True)


@dataclass(frozen=True)
class LatchParams(_Section):
    """BISTOP latch, eqs (2)–(4), ADAMS reading (angles in radians, see docs/parameters.md)."""
    _name = "latch"
    enabled: bool = param(True, "-", "apply the latch torque (ignored for a fixed joint)")
    angle_lower: float = param(89.5 * DEG, "rad", "lower stop x1 (89.5°)", lo=0.0, hi=2 * math.pi,
                               kernel=True)
    angle_upper: float = param(90.5 * DEG, "rad", "upper stop x2 (90.5°)", lo=0.0, hi=2 * math.pi,
                               kernel=True)
    stiffness: float = param(1.0e5, "N·m/rad^e", "stop stiffness K_bs", lo=0.0, kernel=True)
    exponent: float = param(1.5, "-", "force exponent e", lo=1.0, hi=3.0, kernel=True)
    damping: float = param(1.0e3, "N·m·s/rad", "maximum damping C_max", lo=0.0, kernel=True)
    damping_depth: float = param(0.1 * DEG, "rad", "penetration d at which full damping is reached (0.1°)", lo=0.0, lo_open=True,
                                 kernel=True)

    def __post_init__(self):
        super().__post_init__()
        if self.angle_upper <= self.angle_lower:
            from .fields import ParamError
            raise ParamError(f"latch.angle_upper = {self.angle_upper!r} must exceed "
                             f"latch.angle_lower = {self.angle_lower!r}")


@dataclass(frozen=True)
class ControllerParams(_Section):
    """PD attitude controller, eq (5), acting on the body coordinates.

    The paper does not say which coordinates are controlled; by default x, y and the
    rotation all are, each with F = K_p (e_ref − e) + K_d (ė_ref − ė) (units N/m, N·s/m on
    translation; N·m/rad, N·m·s/rad on rotation). The reference is the initial pose plus,
    for ``reference = "maneuver"``, the rigid-spacecraft response to the commanded drive
    force, so that the controller damps the flexible deviation from the commanded
    manoeuvre instead of fighting it (see docs/parameters.md).
    """
    _name = "controller"
    enabled: bool = param(True, "-", "apply the PD controller", kernel=True)
    kp: float = param(1000.0, "N/m | N·m/rad", "proportional gain K_p", lo=0.0, kernel=True)
    kd: float = param(200.0, "N·s/m | N·m·s/rad", "derivative gain K_d", lo=0.0, kernel=True)
    control_x: bool = param(True, "-", "control body x", kernel=True)
    control_y: bool = param(True, "-", "control body y", kernel=True)
    control_theta: bool = param(True, "-", "control body rotation", kernel=True)
    reference: str = param("maneuver", "-", "maneuver | hold", choices=("maneuver", "hold"), kernel=True)


@dataclass(frozen=True)
class DriveParams(_Section):
    """Adjustment driving force F_M on the body along global Y, eq (62)."""
    _name = "drive"
    enabled: bool = param(False, "-", "apply the driving force (the 'M' load case)", kernel=True)
    force_amplitude: float = param(1017.5, "N", "plateau force f_m", lo=-1e7, hi=1e7, kernel=True)
    ramp_time: float = param(0.2, "s", "duration of each cubic ramp", lo=0.0, lo_open=True, kernel=True)
    hold_end: float = param(1.0, "s", "time at which the ramp-down starts", lo=0.0, kernel=True)

    def __post_init__(self):
        super().__post_init__()
        if self.hold_end < self.ramp_time:
            from .fields import ParamError
            raise ParamError(f"drive.hold_end = {self.hold_end!r} must be >= drive.ramp_time = {self.ramp_time!r}")


@dataclass(frozen=True)
class ThermalParams(_Section):
    """Thermal load on the panel (paper Sect. 2.4 and 3.2).

    ``load = "fem"``: a through-thickness finite-element column per panel element (face /
    core / face layers, eqs 40–45) under the sunrise flux history and radiation to space at
    0 K, integrated with a θ-method; the column's layer-wise thermal force and moment give
    ε_T and κ_T of its element (two-way coupled through the deformed incidence angle).

    ``load = "prescribed"``: per-element κ_T(t) = κ_ss (1 − exp(−(t − t_sun)/τ)) for
    t > t_sun (else 0), and the same history for ε_T. κ_ss defaults (``None``) to the
    closed-form steady balance (:func:`tisolar.sim.thermal.steady_state`).

    Sign convention: positive curvature is counter-clockwise (ANCF κ = r′×r″/|r′|³); the
    sunlit upper face (+y side of the undeployed panel) expands, so κ_T < 0.
    """
    _name = "thermal"
    load: str = param("none", "-", "none | prescribed | fem", choices=("none", "prescribed", "fem"),
                      kernel=True)
    sunrise_time: float = param(10.0, "s", "end of total shadow t_sun (Sect. 2.4)", lo=0.0, kernel=True)
    penumbra_duration: float = param(8.5, "s", "shadow-to-full-sun transition time (Sect. 2.4, ref. [27])", lo=0.0,
                                     kernel=True)
    penumbra_shape: str = param("smooth", "-", "flux transition: smooth (cubic) | linear",
                                choices=("smooth", "linear"), kernel=True)
    sun_angle: float = param(math.pi / 2, "rad", "direction towards the sun, from global +x (π/2: sun above the panel)",
                             lo=-2 * math.pi, hi=2 * math.pi)
    solar_flux: float = param(1350.0, "W/m²", "full-sun flux S_0 (Sect. 2.4)", lo=0.0, kernel=True)
    initial_temperature: float = param(290.0, "K", "initial/reference temperature T_0", lo=0.0, lo_open=True,
                                       kernel=True)
    face_elements: int = param(1, "-", "thermal elements through each face sheet", lo=1, hi=8)
    core_elements: int = param(12, "-", "thermal elements through the core", lo=1, hi=64)
    theta: float = param(0.5, "-", "θ of the time integration (0.5: Crank–Nicolson, 1: backward Euler)", lo=0.5, hi=1.0,
                         kernel=True)
    step: float = param(0.01, "s", "the columns' own step (multirate, the loads interpolated between its ends); "
                        "0: advanced with every mechanical step (single-rate reference)", lo=0.0, hi=10.0, kernel=True)
    coupling: str = param("interpolated", "-", "how the structure reads the loads of a multirate thermal step: "
                          "interpolated between its ends | held at its end over the whole step (a staggered "
                          "scheme, one reading of the paper's 'interactive' solution)",
                          choices=("interpolated", "held"), kernel=True)
    time_constant: float = param(15.0, "s", "time constant τ of the prescribed curvature history", lo=0.0, lo_open=True,
                                 kernel=True)
    curvature_steady: float | None = param(None, "1/m", "prescribed steady thermal curvature κ_ss (None: closed form)", lo=-10.0, hi=10.0)
    axial_strain_steady: float = param(0.0, "-", "prescribed steady thermal axial strain ε_T,ss", lo=-0.1, hi=0.1,
                                       kernel=True)


@dataclass(frozen=True)
class TipLoadParams(_Section):
    """Dead load on the panel tip node (validation cases)."""
    _name = "tip_load"
    force_x: float = param(0.0, "N", "tip force, global x", lo=-1e9, hi=1e9, kernel=True)
    force_y: float = param(0.0, "N", "tip force, global y", lo=-1e9, hi=1e9, kernel=True)


@dataclass(frozen=True)
class IntegratorParams(_Section):
    """Generalized-α (index 3, Arnold–Brüls) with Newton and step-size retry."""
    _name = "integrator"
    dt: float = param(1.0e-3, "s", "nominal (maximum) step size", lo=1e-9, hi=1.0, kernel=True)
    dt_min: float = param(1.0e-7, "s", "smallest step before the instance is marked failed", lo=1e-12, hi=1.0,
                          kernel=True)
    rho_inf: float = param(0.9, "-", "spectral radius at infinity ρ∞", lo=0.0, hi=1.0)
    newton_tol: float = param(1.0e-10, "-", "Newton tolerance relative to max(1, max|q|), on the measure "
                              "newton_stop names", lo=1e-15, hi=1e-2, kernel=True)
    newton_stop: str = param("correction", "-", "when Newton stops: correction (the last correction "
                             "max|Δq| ≤ newton_tol · max(1, max|q|)) | contraction (the error the corrections' "
                             "contraction θ predicts for the iterate, θ/(1 − θ) max|Δq|, within the same bound; "
                             "Hairer & Wanner IV.8): an iteration less at large steps, for ideal and fixed "
                             "joints — a clearance joint counts 10 % more impacts with it (docs/validation.md)",
                             choices=("correction", "contraction"), kernel=True)
    newton_max_iter: int = param(12, "-", "Newton iterations before the step is retried with dt/2", lo=1, hi=100,
                                 kernel=True)
    adaptive: bool = param(False, "-", "per-instance step control by the local error of the pin–sleeve motion",
                           kernel=True)
    error_tol: float = param(1e-8, "m", "local error tolerance on the pin–sleeve relative displacement", lo=1e-15, hi=1.0,
                             kernel=True)
    step_ratio: float = param(2.0, "-", "adaptive step: the steps are dt, dt/r, dt/r², … (r = step_ratio), "
                              "so that steps repeat and reuse the factorised matrix; 1: any step", lo=1.0, hi=4.0, kernel=True)
    linear_solver: str = param("structured", "-", "Newton's linear solve: structured (panel block-tridiagonal "
                               "condensed onto the 10×10 root block) | dense (LU, the reference)",
                               choices=("structured", "dense"), kernel=True)
    jacobian_reuse: bool = param(True, "-", "modified Newton: reuse the factorised iteration matrix across "
                                 "iterations and steps while the corrections contract (structured solver only)", kernel=True)

    def __post_init__(self):
        super().__post_init__()
        if self.dt_min > self.dt:
            from .fields import ParamError
            raise ParamError(f"integrator.dt_min = {self.dt_min!r} must be <= integrator.dt = {self.dt!r}")


@dataclass(frozen=True)
class MetricsParams(_Section):
    """Running reductions over every accepted step."""
    _name = "metrics"
    late_window_start: float = param(60.0, "s", "start of the 'late' window of the late_* maxima "
                                     "(the paper's stable stage after 60 s)", lo=0.0, kernel=True)
    energy_balance: bool = param(False, "-", "keep the energy ledger: mechanical energy, the work of "
                                 "every non-conservative load and its residual at every step (docs/validation.md)", kernel=True)


SECTION_TYPES = {
    "body": BodyParams, "panel": PanelParams, "joint": JointParams, "spring": SpringParams,
    "latch": LatchParams, "controller": ControllerParams, "drive": DriveParams,
    "thermal": ThermalParams, "tip_load": TipLoadParams, "integrator": IntegratorParams,
    "wear": WearParams, "metrics": MetricsParams,
}


def parameter_lines() -> list[str]:
    """Every parameter as one line: path, default, unit and meaning (``tisolar params``), and
    the keys that are not fields but set one."""
    import dataclasses
    lines = [f"{sec}.{f.name:22s} {f.default!r:>22}  [{f.metadata['unit']}]  {f.metadata['doc']}"
             for sec, cls in SECTION_TYPES.items() for f in dataclasses.fields(cls)]
    lines.append(f"{'clearance':30s} {'(derived)':>22}  [m]  radial clearance c: sets joint.sleeve_radius = "
                 "joint.pin_radius + c (alias joint.clearance)")
    return lines
