"""The integer codes the kernels use for choices and outcomes (a leaf module: no imports).

Values are only ever appended, never renumbered: they are stored in checkpoints. The
choice-valued parameters map onto these by name (the choice, upper-cased), so each enum
lists its parameter's choices in their declared order (tested in tests/unit/test_params.py).
"""
from enum import IntEnum

__all__ = ["JointKind", "ThermalMode", "ReferenceKind", "PenumbraShape", "LinearSolver",
           "ThermalCoupling", "Status", "FailReason"]


class JointKind(IntEnum):
    """``joint.kind``."""
    FIXED = 0
    IDEAL = 1
    CLEARANCE = 2


class ThermalMode(IntEnum):
    """``thermal.load``."""
    NONE = 0
    PRESCRIBED = 1
    FEM = 2


class ReferenceKind(IntEnum):
    """``controller.reference``: the controller follows the rigid manoeuvre, or holds 0."""
    MANEUVER = 0
    HOLD = 1


class PenumbraShape(IntEnum):
    """``thermal.penumbra_shape``."""
    SMOOTH = 0
    LINEAR = 1


class LinearSolver(IntEnum):
    """``integrator.linear_solver``."""
    STRUCTURED = 0
    DENSE = 1


class NewtonStop(IntEnum):
    """``integrator.newton_stop``: Newton stops on the last correction, or on the error that
    the corrections' contraction predicts for the iterate it leaves."""
    CORRECTION = 0
    CONTRACTION = 1


class ThermalCoupling(IntEnum):
    """``thermal.coupling``: the structure reads the thermal loads interpolated over the
    multirate thermal step, or held at the step's end over the whole step (staggered)."""
    INTERPOLATED = 0
    HELD = 1


class Status(IntEnum):
    RUNNING = 0
    FINISHED = 1
    FAILED = 2


class FailReason(IntEnum):
    NONE = 0
    NEWTON_DIVERGED = 1          # no convergence even at dt_min
    SINGULAR_MATRIX = 2          # zero pivot even at dt_min
    NON_FINITE_STATE = 3         # NaN or Inf in a Newton correction or the state
    STEP_TOO_SMALL = 4           # the error control asked for a step below dt_min
    THERMAL_NOT_CONVERGED = 5    # a column's Newton on T⁴ did not converge, even at dt_min
    STATIC_NOT_CONVERGED = 6     # the static equilibrium Newton ran out of iterations
