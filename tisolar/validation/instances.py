"""The instances the validation cases are built on (a leaf: the ladder and the contact cases
both use them)."""
from __future__ import annotations

from ..params import InstanceParams

__all__ = ["cantilever_params", "free_floating_params"]


def cantilever_params(**overrides) -> InstanceParams:
    """Panel clamped to a clamped body: no hinge mechanisms, controller, drive or thermal load."""
    base = {"body.fixed": True, "joint.kind": "fixed", "spring.enabled": False,
            "latch.enabled": False, "controller.enabled": False, "drive.enabled": False,
            "thermal.load": "none"}
    return InstanceParams().replace({**base, **overrides})


def free_floating_params(**overrides) -> InstanceParams:
    """Free spacecraft, ideal hinge, nothing dissipative: ρ∞ = 1, no latch, spring or controller."""
    base = {"joint.kind": "ideal", "spring.enabled": False, "latch.enabled": False,
            "controller.enabled": False, "drive.enabled": False, "thermal.load": "none",
            "integrator.rho_inf": 1.0}
    return InstanceParams().replace({**base, **overrides})
