"""Static sizes of a batch (compile-time constants of its kernels)."""
from __future__ import annotations

from typing import NamedTuple

from ..channels import TABLE

__all__ = ["Dims", "OUTPUT_NAMES", "OUTPUT_INDEX", "METRIC_NAMES", "ENVELOPE_CHANNELS", "PEAK_NAMES",
           "SERIES_NAMES", "BODY_COORDS", "NODE_COORDS", "WORK_NAMES", "CONTACT_WORK_NAMES",
           "LEDGER_WORK_NAMES"]

BODY_COORDS = 3
"""Coordinates of the rigid body (x, y, θ), first in q."""
NODE_COORDS = 4
"""Coordinates of an ANCF node (x, y, x′, y′); node k starts at BODY_COORDS + NODE_COORDS·k."""

OUTPUT_NAMES = TABLE.output_names
"""Per-instance output channels, in the order of the recorder buffer (declared with their units
and meanings in :data:`tisolar.channels.CHANNELS`)."""

OUTPUT_INDEX = {name: k for k, name in enumerate(OUTPUT_NAMES)}
"""Channel name → its index in the recorder buffer."""

ENVELOPE_CHANNELS = TABLE.envelope_channels
"""Impulsive channels whose max |·| over every step of each output interval is recorded
beside the sampled value, so that no impact peak falls between two output times."""

PEAK_NAMES = TABLE.peak_names
"""Time-series columns of the envelopes: ``peak_<channel>`` at t is max |channel| over the
accepted steps in (t − output_dt, t]."""

SERIES_NAMES = TABLE.series_names
"""The columns of a time series: the channels on the output grid, then the envelopes."""

METRIC_NAMES = TABLE.metric_names
"""Running max |·| over every accepted step (not only at output times); the ``late_*`` ones
only over steps ending at t ≥ ``metrics.late_window_start`` (:attr:`ChannelTable.metric_plan`)."""

WORK_NAMES = TABLE.work_names
"""The per-instance work accumulators (State.work), in order."""

CONTACT_WORK_NAMES = tuple(w for w in WORK_NAMES if TABLE.needs(w) == "clearance")
"""What a clearance joint accumulates over every accepted step: ∫F_N ds over the slip (the
Archard integral, N·m; its wear volume is K_W/H times it) and the work of the contact's
Lankarani–Nikravesh damping and of its friction on the system (≤ 0: dissipated) [J]."""

LEDGER_WORK_NAMES = tuple(w for w in WORK_NAMES if TABLE.needs(w) == "ledger")
"""The rest of the energy ledger (``metrics.energy_balance``): the work done on the system by the
latch's damping, the PD controller, the driving force, the tip load and the time-varying thermal
load (∂U/∂t at fixed configuration) [J]."""


class Dims(NamedTuple):
    """Sizes shared by every instance of a batch.

    A named tuple rather than a frozen dataclass: the kernels read these sizes as attributes,
    and gstaichi (one of the Taichi forks measured in docs/performance.md) resolves a
    dataclass instance met inside a kernel as a struct type, not as Python values.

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
        :func:`tisolar.sim.kernels.layout.node_base`)."""
        return BODY_COORDS + NODE_COORDS * k
