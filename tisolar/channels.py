"""What an instance reports, declared once: its output channels and its summary results.

Every list that used to name channels by hand derives from :data:`CHANNELS` and
:data:`RESULTS` through :class:`ChannelTable`: the recorder's slots and its running-metric
plan (:mod:`tisolar.sim.system.recorder`), which channels a model has (NaN otherwise), the
summary's columns, the units in the Parquet metadata and on plot axes (:mod:`tisolar.io.units`),
the columns a life study keeps per duty cycle and the golden regression's columns. Adding a
channel is one :class:`Channel` line here plus the line of physics in the recorder that computes it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

__all__ = ["Channel", "Result", "ChannelTable", "CHANNELS", "RESULTS", "TABLE", "NEEDS"]

NEEDS = {"fem": "the thermal FEM (thermal.load = 'fem')", "clearance": "a clearance joint",
         "ledger": "the energy ledger (metrics.energy_balance)"}
"""What a model must have for a channel or result to hold a value (NaN otherwise)."""


@dataclass(frozen=True)
class Channel:
    """One output channel, recorded at every accepted step boundary.

    Args:
        name, unit, meaning: the column's name, SI unit and meaning.
        needs: a key of :data:`NEEDS`, or None (every model has it).
        envelope: an impulsive channel: the series also holds ``peak_<name>``, max |·| over the
            accepted steps of each output interval, so no impact peak falls between two frames.
        running_max: ``""`` (none), ``"max"`` (max |·| over every accepted step, the summary's
            ``max_abs_<metric>``) or ``"late"`` (that and ``max_abs_late_<metric>`` over the
            steps ending at t ≥ ``metrics.late_window_start``).
        metric, metric_meaning, offset: the running metric's name when it is not the channel's,
            its meaning, and the value subtracted before |·| (deploy_angle_dev = φ − π/2).
        series_max: the summary's ``max_<name>`` (signed max over the output frames).
        life: the life study keeps its running max of every duty cycle.
    """
    name: str
    unit: str
    meaning: str
    needs: str | None = None
    envelope: bool = False
    running_max: str = ""
    metric: str = ""
    metric_meaning: str = ""
    offset: float = 0.0
    series_max: bool = False
    life: bool = False

    def __post_init__(self):
        if self.needs is not None and self.needs not in NEEDS:
            raise ValueError(f"channel {self.name}: needs = {self.needs!r}, allowed {sorted(NEEDS)} or None")
        if self.running_max not in ("", "max", "late"):
            raise ValueError(f"channel {self.name}: running_max = {self.running_max!r}, allowed '', 'max', 'late'")

    @property
    def metric_name(self) -> str:
        return self.metric or self.name


@dataclass(frozen=True)
class Result:
    """One per-instance result of the summary that is not a channel's final or maximum."""
    name: str
    unit: str
    meaning: str
    needs: str | None = None


CHANNELS = (
    Channel("t", "s", "time"),
    Channel("body_x", "m", "body x", running_max="max"),
    Channel("body_y", "m", "body y"),
    Channel("body_theta", "rad", "body rotation", running_max="late", life=True),
    Channel("body_y_rel", "m", "body y minus the controller's reference", running_max="late"),
    Channel("deploy_angle", "rad", "deployment angle", running_max="late", metric="deploy_angle_dev",
            metric_meaning="deployment angle − π/2", offset=0.5 * math.pi),
    Channel("spring_torque", "N·m", "torsional spring torque", running_max="max"),
    Channel("latch_torque", "N·m", "latch (BISTOP) torque", envelope=True, running_max="late"),
    Channel("control_force_x", "N", "PD force, x"),
    Channel("control_force_y", "N", "PD force, y"),
    Channel("control_torque", "N·m", "PD torque"),
    Channel("drive_force", "N", "driving force F_M"),
    Channel("tip_x", "m", "panel tip x"),
    Channel("tip_y", "m", "panel tip y"),
    Channel("tip_y_rel", "m", "tip deflection relative to the hinge, body frame", running_max="late"),
    Channel("thermal_curvature", "1/m", "root element's thermal curvature κ_T"),
    Channel("thermal_axial_strain", "-", "root element's thermal strain ε_T"),
    Channel("T_up_root", "K", "upper face temperature, root element", needs="fem", series_max=True),
    Channel("T_low_root", "K", "lower face temperature, root element", needs="fem", series_max=True),
    Channel("dT_root", "K", "upper − lower face temperature, root element", needs="fem", running_max="max"),
    Channel("T_up_mean", "K", "upper face temperature, mean over elements", needs="fem"),
    Channel("T_low_mean", "K", "lower face temperature, mean over elements", needs="fem"),
    Channel("dT_mean", "K", "upper − lower face temperature, mean over elements", needs="fem", series_max=True),
    Channel("contact_force", "N", "pin–sleeve normal force F_N", needs="clearance", envelope=True,
            running_max="late", life=True),
    Channel("friction_force", "N", "pin–sleeve friction force F_T", needs="clearance", envelope=True),
    Channel("pin_dx", "m", "pin centre − sleeve centre, body x", needs="clearance"),
    Channel("pin_dy", "m", "pin centre − sleeve centre, body y", needs="clearance"),
    Channel("wear_depth_max", "m", "deepest wear of the sleeve profile", needs="clearance"),
    Channel("impact_count", "-", "contact onsets so far", needs="clearance"),
    Channel("normal_work", "N·m", "∫F_N ds over the slip so far: the Archard integral (wear volume = K_W/H × it)",
            needs="clearance"),
    Channel("mechanical_energy", "J", "kinetic + strain + spring + latch + contact potential energy", needs="ledger"),
    Channel("energy_residual", "J", "E(t) − E(0) − work of the non-conservative loads (energy ledger)",
            needs="ledger", running_max="max"),
)
"""The output channels, in the order of the recorder's slots.

``body_y_rel`` is y minus the controller's reference (the rigid manoeuvre), the paper's
"relative displacement in Y" (Fig. 11); ``tip_y_rel`` is the tip's y relative to the hinge,
rotated into the body frame (Fig. 16); ``pin_dx``/``pin_dy`` are in the body frame (Figs 17–18).
``impact_count`` and ``normal_work`` are cumulative: a window's impacts and Archard volume are
differences. The energy residual is E(t) − E(0) − ΣW(t) over the work accumulators but
``normal_work`` (:mod:`tisolar.sim.system.energy`)."""

RESULTS = (
    Result("status", "-", "finished | failed"),
    Result("fail_reason", "-", "why a failed instance stopped"),
    Result("fail_time", "s", "time of failure"),
    Result("steps", "-", "accepted steps"),
    Result("rejected_steps", "-", "rejected steps"),
    Result("newton_iterations", "-", "Newton iterations"),
    Result("newton_per_step", "-", "Newton iterations per step"),
    Result("jacobian_factorizations", "-", "iteration matrices factorised"),
    Result("impacts", "-", "contact onsets", needs="clearance"),
    Result("slip_distance", "m", "accumulated pin–sleeve slip", needs="clearance"),
    Result("max_wear_depth", "m", "deepest wear of the sleeve", needs="clearance"),
    Result("wear_peak_angle_deg", "deg", "angle of the deepest wear, body frame", needs="clearance"),
    Result("wear_volume", "m³", "volume of the run's sleeve wear (profile over the arc and the hinge length)",
           needs="clearance"),
    Result("normal_work", "N·m", "∫F_N ds over the slip: the Archard integral (wear volume = K_W/H × it)",
           needs="clearance"),
    Result("contact_damping_work", "J", "work of the contact's Lankarani–Nikravesh damping on the system (≤ 0)",
           needs="clearance"),
    Result("friction_work", "J", "work of the pin–sleeve friction on the system (≤ 0)", needs="clearance"),
    Result("latch_damping_work", "J", "work of the latch's damping on the system (energy ledger)", needs="ledger"),
    Result("controller_work", "J", "work of the PD controller on the system (energy ledger)", needs="ledger"),
    Result("drive_work", "J", "work of the driving force on the system (energy ledger)", needs="ledger"),
    Result("tip_load_work", "J", "work of the tip load on the system (energy ledger)", needs="ledger"),
    Result("thermal_work", "J", "work of the time-varying thermal load, ∫∂U/∂t dt (energy ledger)", needs="ledger"),
)
"""The summary's per-instance results besides the channels' finals and maxima: the run's
status and counters, the clearance joint's impacts, slip and wear, and the work accumulators
(``State.work``, from ``normal_work`` on, in that order)."""

WORK_START = "normal_work"
"""The first of the work accumulators in :data:`RESULTS`; they run to its end."""


class ChannelTable:
    """Everything derived from a tuple of channels and results (:data:`TABLE` is tisolar's)."""

    def __init__(self, channels=CHANNELS, results=RESULTS):
        names = [c.name for c in channels]
        if len(set(names)) != len(names) or names[0] != "t":
            raise ValueError("channel names must be unique, time ('t') first")
        self.channels, self.results = tuple(channels), tuple(results)
        self.by_name = {c.name: c for c in self.channels}

    @cached_property
    def output_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.channels)

    @cached_property
    def envelope_channels(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.channels if c.envelope)

    @cached_property
    def peak_names(self) -> tuple[str, ...]:
        """The envelopes' series columns: ``peak_<channel>`` at t is max |channel| over the accepted
        steps in (t − output_dt, t]."""
        return tuple(f"peak_{c}" for c in self.envelope_channels)

    @cached_property
    def series_names(self) -> tuple[str, ...]:
        """A time series' columns: the channels on the output grid, then the envelopes."""
        return self.output_names + self.peak_names

    @cached_property
    def metric_plan(self) -> tuple[tuple[str, str, float, bool], ...]:
        """The running metrics in the order of ``State.metric_max``: (metric name, source
        channel, offset, late-window only); all-steps metrics first, then the late ones."""
        full = [(c.metric_name, c.name, c.offset, False) for c in self.channels if c.running_max]
        late = [(f"late_{c.metric_name}", c.name, c.offset, True) for c in self.channels if c.running_max == "late"]
        return tuple(full + late)

    @cached_property
    def metric_names(self) -> tuple[str, ...]:
        return tuple(m[0] for m in self.metric_plan)

    @cached_property
    def work_names(self) -> tuple[str, ...]:
        names = [r.name for r in self.results]
        return tuple(names[names.index(WORK_START):])

    @cached_property
    def summary_columns(self) -> tuple[str, ...]:
        """The summary's result columns (after ``instance``, ``model`` and the parameters): the
        run's status and counters (the results every model has), the channels' finals and maxima,
        then the results that need a clearance joint or the ledger."""
        return tuple([r.name for r in self.results if r.needs is None]
                     + [f"final_{n}" for n in self.output_names[1:]]
                     + [f"max_abs_{m}" for m in self.metric_names]
                     + [f"max_{c.name}" for c in self.channels if c.series_max]
                     + [r.name for r in self.results if r.needs is not None])

    def column_channel(self, column: str) -> str | None:
        """The channel a summary column comes from (None for a result that is no channel's)."""
        for prefix in ("final_", "max_", "max_abs_"):
            if column.startswith(prefix) and column[len(prefix):] in self.by_name:
                return column[len(prefix):]
        if column.startswith("max_abs_"):
            for metric, source, _offset, _late in self.metric_plan:
                if column == f"max_abs_{metric}":
                    return source
        return None

    def needs(self, column: str) -> str | None:
        """What a model must have for summary or series column ``column`` to hold a value."""
        for r in self.results:
            if r.name == column:
                return r.needs
        channel = self.column_channel(column) or (column if column in self.by_name else None)
        if channel is None and column.startswith("peak_"):
            channel = column[5:] if column[5:] in self.by_name else None
        return self.by_name[channel].needs if channel else None

    @cached_property
    def units(self) -> dict[str, tuple[str, str]]:
        """(unit, meaning) of every channel and metric quantity (the results carry their own)."""
        out = {c.name: (c.unit, c.meaning) for c in self.channels}
        out.update({c.metric: (c.unit, c.metric_meaning or c.meaning) for c in self.channels if c.metric})
        return out

    @cached_property
    def life_columns(self) -> tuple[str, ...]:
        """The running maxima a life study keeps of every duty cycle."""
        return tuple(f"max_abs_{c.metric_name}" for c in self.channels if c.life)


TABLE = ChannelTable()
"""tisolar's channels and results."""
