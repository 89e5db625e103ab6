"""Static sizes of a batch (compile-time constants of its kernels)."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Dims", "OUTPUT_NAMES", "OUTPUT_INDEX", "METRIC_NAMES", "ENVELOPE_CHANNELS", "PEAK_NAMES",
           "SERIES_NAMES", "BODY_COORDS", "NODE_COORDS", "WORK_NAMES", "CONTACT_WORK_NAMES",
           "LEDGER_WORK_NAMES"]

BODY_COORDS = 3
"""Coordinates of the rigid body (x, y, θ), first in q."""
NODE_COORDS = 4
"""Coordinates of an ANCF node (x, y, x′, y′); node k starts at BODY_COORDS + NODE_COORDS·k."""

OUTPUT_NAMES = (
    "t", "body_x", "body_y", "body_theta", "body_y_rel", "deploy_angle", "spring_torque",
    "latch_torque", "control_force_x", "control_force_y", "control_torque", "drive_force",
    "tip_x", "tip_y", "tip_y_rel", "thermal_curvature", "thermal_axial_strain",
    "T_up_root", "T_low_root", "dT_root", "T_up_mean", "T_low_mean", "dT_mean",
    "contact_force", "friction_force", "pin_dx", "pin_dy", "wear_depth_max", "impact_count", "normal_work",
    "mechanical_energy", "energy_residual",
)
"""Per-instance output channels, in the order of the recorder buffer.

``body_y_rel`` is y minus the controller's reference (the rigid manoeuvre), the paper's
"relative displacement in Y" (Fig. 11); ``tip_y_rel`` is the tip's y relative to the
hinge, rotated into the body frame (the panel deflection seen from the body, Fig. 16).
``thermal_curvature``/``thermal_axial_strain`` are the root element's κ_T, ε_T. The
temperature channels [K] are the upper/lower face temperatures and their difference of
the root element's column and the means over the elements (``fem`` thermal load only;
NaN otherwise). Clearance joint [N, m]: normal and friction force, the pin centre relative
to the sleeve centre in the body frame (Figs 17–18), the deepest wear of the profile, and
the contact onsets and ∫F_N ds so far (cumulative: a window's impacts and Archard volume are
differences; NaN for fixed and ideal joints; `tisolar.runner.CLEARANCE_CHANNELS`). Energy balance [J]
(``metrics.energy_balance`` only, NaN otherwise; :mod:`tisolar.system.energy`): the mechanical
energy (kinetic, strain, spring, latch and contact potentials) and its residual against the
ledger, E(t) − E(0) − ΣW(t) over :data:`WORK_NAMES` but ``normal_work``.
"""

OUTPUT_INDEX = {name: k for k, name in enumerate(OUTPUT_NAMES)}
"""Channel name → its index in the recorder buffer."""

ENVELOPE_CHANNELS = ("contact_force", "friction_force", "latch_torque")
"""Impulsive channels whose max |·| over every step of each output interval is recorded
beside the sampled value, so that no impact peak falls between two output times."""

PEAK_NAMES = tuple(f"peak_{c}" for c in ENVELOPE_CHANNELS)
"""Time-series columns of the envelopes: ``peak_<channel>`` at t is max |channel| over the
accepted steps in (t − output_dt, t]."""

SERIES_NAMES = OUTPUT_NAMES + PEAK_NAMES
"""The columns of a time series: the channels on the output grid, then the envelopes."""

METRIC_NAMES = ("body_x", "body_y_rel", "body_theta", "deploy_angle_dev", "spring_torque",
                "latch_torque", "tip_y_rel", "dT_root", "contact_force",
                "late_body_theta", "late_body_y_rel", "late_deploy_angle_dev", "late_latch_torque",
                "late_tip_y_rel", "late_contact_force", "energy_residual")
"""Running max |·| over every accepted step (not only at output times); the ``late_*`` ones
only over steps ending at t ≥ ``metrics.late_window_start``."""

CONTACT_WORK_NAMES = ("normal_work", "contact_damping_work", "friction_work")
"""What a clearance joint accumulates over every accepted step: ∫F_N ds over the slip (the
Archard integral, N·m; its wear volume is K_W/H times it) and the work of the contact's
Lankarani–Nikravesh damping and of its friction on the system (≤ 0: dissipated) [J]."""

LEDGER_WORK_NAMES = ("latch_damping_work", "controller_work", "drive_work", "tip_load_work", "thermal_work")
"""The rest of the energy ledger (``metrics.energy_balance``): the work done on the system by the
latch's damping, the PD controller, the driving force, the tip load and the time-varying thermal
load (∂U/∂t at fixed configuration) [J]."""

WORK_NAMES = CONTACT_WORK_NAMES + LEDGER_WORK_NAMES
"""The per-instance work accumulators (State.work), in order."""


@dataclass(frozen=True)
class Dims:
    """Sizes shared by every instance of a batch.

    Coordinates: q[0:3] = body (x, y, θ); q[3 + 4k : 7 + 4k] = node k (x, y, x′, y′).
    Three constraint rows follow in the Newton system (joint x, joint y, root slope);
    rows a joint does not use become identity rows with zero right-hand side.
    """
    instance_count: int
    elem_count: int = 8
    thermal_face_elements: int = 1
    thermal_core_elements: int = 12
    wear_bin_count: int = 360

    @property
    def thermal_node_count(self) -> int:
        """Nodes of one through-thickness column (bottom face → core → top face)."""
        return 2 * self.thermal_face_elements + self.thermal_core_elements + 1

    @property
    def node_count(self) -> int:
        return self.elem_count + 1

    @property
    def q_count(self) -> int:
        return self.node_base(self.node_count)

    @property
    def constraint_count(self) -> int:
        return 3

    @property
    def system_size(self) -> int:
        return self.q_count + self.constraint_count

    @property
    def output_count(self) -> int:
        return len(OUTPUT_NAMES)

    @property
    def metric_count(self) -> int:
        return len(METRIC_NAMES)

    @staticmethod
    def node_base(k: int) -> int:
        """Index of node k's first coordinate in q (host side; kernels use
        :func:`tisolar.kernels.layout.node_base`)."""
        return BODY_COORDS + NODE_COORDS * k
