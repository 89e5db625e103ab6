"""State: what evolves per instance, in Taichi fields, with snapshot/restore."""
from __future__ import annotations

import numpy as np
import taichi as ti

from .dims import ENVELOPE_CHANNELS, WORK_NAMES, Dims

__all__ = ["State", "GROUPS"]


GROUPS = {
    "physics": ("q", "v", "acc", "agen", "lam", "t", "temp", "temp_prev", "thermal_window", "thermal_loads",
                "wear", "contact_on", "contact_vel0", "impact_count", "slip_total", "work", "power_prev",
                "energy_start", "loads_prev"),
    "stepper": ("dt", "status", "reason", "fail_time", "step_count", "reject_count", "newton_count", "jac_count",
                "streak", "mat", "pivots", "jac_h"),
    "recorder": ("metric_max", "out_last", "out_prev", "t_prev", "envelope"),
}
"""The State's fields by owner: the physics (what the equations of motion, the thermal columns
and the joint evolve), the stepper (the integrator's step control, status, counters and the
factorisation it carries from step to step) and the recorder (what the outputs need between
records). Each part of :mod:`tisolar.sim.system` declares the fields it reads and writes
(``STATE_READS``/``STATE_WRITES``); a snapshot holds every group."""


@ti.data_oriented
class State:
    """Per-instance dynamic fields, leading axis N.

    Attributes:
        q, v, acc: coordinates, velocities, accelerations (N, q_count) [m, -, m/s, …].
        agen: generalized-α acceleration-like variable a (N, q_count).
        lam: Lagrange multipliers of the 3 constraint rows (N, 3) [N, N, N·m].
        t, dt: time [s] and current step size [s] (N,).
        status, reason, fail_time: :class:`Status`, :class:`FailReason`, time of failure [s].
        step_count, reject_count, newton_count: accepted steps, rejected (retried) steps
            and Newton iterations (N,).
        jac_count: iteration matrices built and factorised (N,): equal to newton_count
            without Jacobian reuse, far fewer with it.
        metric_max: running max |·| of the :data:`tisolar.sim.dims.METRIC_NAMES` (N, metric_count).
        temp: through-thickness nodal temperatures, bottom → top, per panel element
            (N, elem_count, thermal_node_count) [K].
        temp_prev, thermal_window, thermal_loads: the multirate thermal step (``thermal.step``
            > 0) the mechanical steps are inside: its start and end times [t_a, t_b] [s], the
            temperatures at t_a (``temp`` holds those at t_b) [K] and (ε_T, κ_T) of every
            element at t_a then at t_b [-, 1/m]; the structure reads the loads interpolated
            linearly in t. An empty window (t_a = t_b, the single-rate path) means the loads
            are read from ``temp`` directly.
        wear: Archard wear depth of the sleeve per angular bin, body frame, bin k centred at
            −π + (k + ½)·2π/bins (N, wear_bin_count) [m].
        contact_on, contact_vel0: clearance-joint contact flag at the last accepted step and
            the impact velocity δ̇⁻ of eq (55) captured at its onset [m/s].
        impact_count, slip_total: contact onsets and accumulated slip distance [m].
        work: the work accumulators of :data:`tisolar.sim.dims.WORK_NAMES` (N, len(WORK_NAMES))
            [N·m = J]: the contact's every accepted step (clearance joints), the ledger's with
            ``metrics.energy_balance``; power_prev: each term's power at the last accepted
            step (the trapezoidal rule over the next) [W]; energy_start: the mechanical energy
            at the start of the run [J]; loads_prev: (ε_T, κ_T) of every element at the last
            accepted step (the thermal load's work over the next) (N, elem_count, 2).
        streak: accepted steps since the step size was last reduced (fixed-step control) (N,).
        out_last, out_prev, t_prev: the output channels at the last accepted step boundary
            (time t) and at the one before (time t_prev): a recorder interpolates between
            them onto the output grid (N, output_count) [SI].
        envelope: max |·| of :data:`tisolar.sim.dims.ENVELOPE_CHANNELS` over the accepted steps
            since the last record (N, 3).
        mat, pivots, jac_h: the iteration matrix (N, n, n), n = ``dims.system_size``, the row
            exchanges of its structured factors (N, 4 elem_count + 10) and the step size the
            stored factors were built for (N,; 0: none stored). With Jacobian reuse the
            factors carry over from step to step, so they are part of the state: a
            checkpoint without them would continue with other Newton iterates.
    """

    def __init__(self, dims: Dims):
        n, nq = dims.instance_count, dims.q_count
        self.dims = dims
        f64, i32 = ti.f64, ti.i32
        self._fields = {
            # physics: the configuration and everything that evolves with it
            "q": ti.field(f64, shape=(n, nq)), "v": ti.field(f64, shape=(n, nq)),
            "acc": ti.field(f64, shape=(n, nq)), "agen": ti.field(f64, shape=(n, nq)),
            "lam": ti.field(f64, shape=(n, 3)),
            "t": ti.field(f64, shape=n),
            "temp": ti.field(f64, shape=(n, dims.elem_count, dims.thermal_node_count)),
            "temp_prev": ti.field(f64, shape=(n, dims.elem_count, dims.thermal_node_count)),
            "thermal_window": ti.field(f64, shape=(n, 2)),
            "thermal_loads": ti.field(f64, shape=(n, dims.elem_count, 4)),
            "wear": ti.field(f64, shape=(n, dims.wear_bin_count)),
            "contact_on": ti.field(i32, shape=n), "contact_vel0": ti.field(f64, shape=n),
            "impact_count": ti.field(i32, shape=n), "slip_total": ti.field(f64, shape=n),
            "work": ti.field(f64, shape=(n, len(WORK_NAMES))),
            "power_prev": ti.field(f64, shape=(n, len(WORK_NAMES))),
            "energy_start": ti.field(f64, shape=n),
            "loads_prev": ti.field(f64, shape=(n, dims.elem_count, 2)),
            # stepper: step control, status, counters and the reusable factorisation
            "dt": ti.field(f64, shape=n),
            "status": ti.field(i32, shape=n), "reason": ti.field(i32, shape=n),
            "fail_time": ti.field(f64, shape=n),
            "step_count": ti.field(i32, shape=n), "reject_count": ti.field(i32, shape=n),
            "newton_count": ti.field(i32, shape=n), "jac_count": ti.field(i32, shape=n),
            "streak": ti.field(i32, shape=n),
            "mat": ti.field(f64, shape=(n, dims.system_size, dims.system_size)),
            "pivots": ti.field(i32, shape=(n, 4 * dims.elem_count + 10)),
            "jac_h": ti.field(f64, shape=n),
            # recorder: the output boundaries, envelopes and running metrics
            "metric_max": ti.field(f64, shape=(n, dims.metric_count)),
            "out_last": ti.field(f64, shape=(n, dims.output_count)),
            "out_prev": ti.field(f64, shape=(n, dims.output_count)),
            "t_prev": ti.field(f64, shape=n),
            "envelope": ti.field(f64, shape=(n, len(ENVELOPE_CHANNELS))),
        }
        fields = [k for g in GROUPS.values() for k in g]
        if sorted(fields) != sorted(self._fields) or len(set(fields)) != len(fields):
            raise AssertionError("every State field belongs to exactly one of State.GROUPS")
        for k, f in self._fields.items():
            setattr(self, k, f)

    def group(self, name: str) -> dict:
        """The fields of one of :data:`GROUPS`, by name."""
        return {k: self._fields[k] for k in GROUPS[name]}

    def snapshot(self) -> dict[str, np.ndarray]:
        """Every field of every group as numpy (a checkpoint)."""
        return {k: f.to_numpy() for k, f in self._fields.items()}

    def restore(self, snap: dict[str, np.ndarray]) -> None:
        """Load a :meth:`snapshot`; names and shapes must match exactly."""
        missing = set(self._fields) - set(snap)
        extra = set(snap) - set(self._fields)
        if missing or extra:
            raise ValueError(f"snapshot mismatch: missing {sorted(missing)}, unexpected {sorted(extra)}")
        for k, f in self._fields.items():
            if snap[k].shape != f.shape:
                raise ValueError(f"snapshot field {k!r} has shape {snap[k].shape}, expected {f.shape}")
            f.from_numpy(snap[k])
