"""One instance's parameters: the composition of all sections plus derived quantities."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping

from .fields import ParamError
from .sections import (SECTION_TYPES, BodyParams, ControllerParams, DriveParams,
                       IntegratorParams, JointParams, LatchParams, PanelParams,
                       SpringParams, ThermalParams, TipLoadParams, WearParams,
                       MetricsParams)

__all__ = ["InstanceParams", "SectionProperties", "section_properties", "param_paths",
           "resolve_path", "DERIVED_ALIASES", "column_path", "field_set_by", "conflicting_keys",
           "first_conflict"]

DERIVED_ALIASES = {"clearance": "joint.clearance", "joint.clearance": "joint.clearance",
                   "joint_clearance": "joint.clearance"}
"""Keys that are not fields but set one: ``clearance`` c [m] sets ``joint.sleeve_radius`` = R_p + c."""


def column_path(column: str) -> str:
    """The parameter path a column names (an alias such as ``clearance`` → ``joint.clearance``);
    a column that names no parameter is returned as it is."""
    if column in DERIVED_ALIASES:
        return DERIVED_ALIASES[column]
    try:
        return ".".join(resolve_path(column))
    except ParamError:
        return column


def field_set_by(key: str) -> str:
    """The field a key sets: its path, or for ``clearance`` the sleeve radius it sets."""
    path = column_path(key)
    return "joint.sleeve_radius" if path == "joint.clearance" else path


def conflicting_keys(first, second) -> list[tuple[str, str, str]]:
    """``(key in first, key in second, field)`` for every field that keys of both set."""
    by_field = {}
    for k in first:
        by_field.setdefault(field_set_by(str(k)), k)
    return [(by_field[field_set_by(str(k))], k, field_set_by(str(k))) for k in second
            if field_set_by(str(k)) in by_field]


def first_conflict(sources) -> tuple[str, str, str] | None:
    """``(label, label, field)`` of the first two of ``sources`` — ``(label, key)`` pairs, in
    order — whose keys set one field; None when every field is set once."""
    seen: dict[str, str] = {}
    for label, key in sources:
        fld = field_set_by(str(key))
        if fld in seen:
            return seen[fld], label, fld
        seen[fld] = label
    return None


@dataclass(frozen=True)
class SectionProperties:
    """Beam section properties of the sandwich, derived from the layer data.

    Attributes:
        ea: axial stiffness EA [N].
        ei: bending stiffness EI about the (symmetric) neutral axis [N·m²].
        rho_a: mass per unit length ρA [kg/m].
        thickness: total thickness h = 2 h_f + h_c [m].
    """
    ea: float
    ei: float
    rho_a: float
    thickness: float


def section_properties(p: PanelParams) -> SectionProperties:
    """EA, EI, ρA of the symmetric face/core/face sandwich (layer-wise integrals)."""
    b, hf, hc = p.width, p.face_thickness, p.core_thickness
    y_face = 0.5 * (hc + hf)  # face-sheet centroid distance from the neutral axis
    ea = b * (2.0 * p.face_modulus * hf + p.core_modulus * hc)
    ei = b * (2.0 * p.face_modulus * (hf ** 3 / 12.0 + hf * y_face ** 2)
              + p.core_modulus * hc ** 3 / 12.0)
    rho_a = b * (2.0 * p.face_density * hf + p.core_density * hc)
    return SectionProperties(ea=ea, ei=ei, rho_a=rho_a, thickness=2.0 * hf + hc)


@dataclass(frozen=True)
class InstanceParams:
    """All parameters of one spacecraft instance (paper defaults = Model III without thermal)."""
    body: BodyParams = field(default_factory=BodyParams)
    panel: PanelParams = field(default_factory=PanelParams)
    joint: JointParams = field(default_factory=JointParams)
    spring: SpringParams = field(default_factory=SpringParams)
    latch: LatchParams = field(default_factory=LatchParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    drive: DriveParams = field(default_factory=DriveParams)
    thermal: ThermalParams = field(default_factory=ThermalParams)
    tip_load: TipLoadParams = field(default_factory=TipLoadParams)
    integrator: IntegratorParams = field(default_factory=IntegratorParams)
    wear: WearParams = field(default_factory=WearParams)
    metrics: MetricsParams = field(default_factory=MetricsParams)

    @property
    def section(self) -> SectionProperties:
        return section_properties(self.panel)

    @property
    def panel_mass(self) -> float:
        """Total panel mass ρA·L [kg]."""
        return self.section.rho_a * self.panel.length

    def replace(self, overrides: Mapping[str, Any]) -> "InstanceParams":
        """Return a copy with ``{"section.field" | "flat_alias": value}`` applied and validated.

        Derived keys (:data:`DERIVED_PARAMS`, e.g. ``clearance``) are translated into the
        fields they set.
        """
        by_section: dict[str, dict[str, Any]] = {}
        given: dict[tuple[str, str], str] = {}     # (section, field) -> the key that set it
        for key, value in overrides.items():
            user_key = key
            if key in DERIVED_ALIASES:
                path = DERIVED_ALIASES[key]
                pin = overrides.get("joint.pin_radius", overrides.get("pin_radius", self.joint.pin_radius))
                if path == "joint.clearance":
                    try:
                        if isinstance(value, bool):
                            raise TypeError
                        c = float(value)
                    except (TypeError, ValueError):
                        raise ParamError(f"joint.clearance = {value!r} is invalid: a number is required") from None
                    if not c > 0:
                        raise ParamError(f"joint.clearance = {value!r} [m] is out of range: allowed (0, inf)")
                    value = float(pin) + c
                    key = "joint.sleeve_radius"
            sec, name = resolve_path(key)
            if (sec, name) in given:
                # two names for one parameter (an alias and its path, or clearance and the
                # sleeve radius it sets): neither may silently win
                raise ParamError(f"{given[sec, name]!r} and {user_key!r} both set {sec}.{name}; give one of them")
            given[sec, name] = user_key
            by_section.setdefault(sec, {})[name] = value
        new = {}
        for sec, vals in by_section.items():
            new[sec] = dataclasses.replace(getattr(self, sec), **vals)
        return dataclasses.replace(self, **new)

    def flat(self) -> dict[str, Any]:
        """``{"section.field": value}`` for every declared parameter, plus the derived ones."""
        out = {}
        for sec in SECTION_TYPES:
            obj = getattr(self, sec)
            for f in dataclasses.fields(obj):
                out[f"{sec}.{f.name}"] = getattr(obj, f.name)
        out["joint.clearance"] = self.joint.clearance
        return out


def param_paths() -> dict[str, tuple[str, str]]:
    """Every accepted parameter key → (section, field).

    Dotted paths ``section.field`` always work; the bare field name is an alias when it is
    unique across sections (``preload_angle``, ``sunrise_time``), and ``section_field``
    (``spring_stiffness``) is an alias for every field.
    """
    counts: dict[str, int] = {}
    for cls in SECTION_TYPES.values():
        for f in dataclasses.fields(cls):
            counts[f.name] = counts.get(f.name, 0) + 1
    paths = {}
    for sec, cls in SECTION_TYPES.items():
        for f in dataclasses.fields(cls):
            paths[f"{sec}.{f.name}"] = (sec, f.name)
            paths[f"{sec}_{f.name}"] = (sec, f.name)
            if counts[f.name] == 1:
                paths[f.name] = (sec, f.name)
    return paths


_PATHS = None


def resolve_path(key: str) -> tuple[str, str]:
    """Map a parameter key to (section, field); unknown keys raise :class:`ParamError`."""
    global _PATHS
    if _PATHS is None:
        _PATHS = param_paths()
    try:
        return _PATHS[key]
    except KeyError:
        import difflib
        close = difflib.get_close_matches(key, list(_PATHS) + list(DERIVED_ALIASES), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise ParamError(f"unknown parameter {key!r}{hint}") from None
