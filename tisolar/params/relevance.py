"""Which parameters a model reads: a value given for one it ignores (a friction coefficient on
an ideal joint, a latch stiffness with the latch off) changes nothing, and a user who sets it
means something else. :func:`inert_reason` says why a parameter has no effect on an instance;
studies and ``tisolar run`` warn with that reason (:class:`InertParameterWarning`)."""
from __future__ import annotations

__all__ = ["InertParameterWarning", "inert_reason", "warn_inert", "inert_warning"]

# the switches that make a section's other fields inert when off
_SWITCHED = {"spring": "spring.enabled", "latch": "latch.enabled", "controller": "controller.enabled",
             "drive": "drive.enabled"}
_THERMAL_FEM_ONLY = {"face_elements", "core_elements", "theta", "step", "coupling"}
_THERMAL_PRESCRIBED_ONLY = {"time_constant", "curvature_steady", "axial_strain_steady"}


class InertParameterWarning(UserWarning):
    """A parameter was given a value that the chosen model does not read."""


def inert_reason(p, path: str) -> str | None:
    """Why parameter ``path`` (a dotted path, ``joint.clearance`` included) has no effect on
    instance ``p``; None when it has one."""
    sec, _, name = path.partition(".")
    if sec in ("joint", "wear") and path != "joint.kind" and p.joint.kind != "clearance":
        return f"the joint is {p.joint.kind!r}; only a clearance joint (joint.kind = 'clearance') reads it"
    if sec in _SWITCHED and name != "enabled" and not getattr(p, sec).enabled:
        return f"{_SWITCHED[sec]} is false"
    if sec == "thermal" and name != "load":
        load = p.thermal.load
        if load == "none":
            return "thermal.load is 'none'"
        if load == "prescribed" and name in _THERMAL_FEM_ONLY:
            return "thermal.load is 'prescribed'; only the FEM columns (thermal.load = 'fem') read it"
        if load == "fem" and name in _THERMAL_PRESCRIBED_ONLY:
            return "thermal.load is 'fem'; only the prescribed history (thermal.load = 'prescribed') reads it"
    return None


def warn_inert(source: str, key: str, instances, *, stacklevel: int = 3) -> bool:
    """Warn when ``key`` (given by ``source``) has no effect on any of ``instances``; True if so."""
    import warnings

    from .instance import column_path
    path = column_path(key)
    reasons = {inert_reason(p, path) for p in instances}
    if None in reasons or not reasons:
        return False
    warnings.warn(inert_warning(source, path, reasons), stacklevel=stacklevel)
    return True


def inert_warning(source: str, path: str, reasons) -> InertParameterWarning:
    return InertParameterWarning(f"{source} sets {path}, which has no effect here: " + "; ".join(sorted(reasons)))
