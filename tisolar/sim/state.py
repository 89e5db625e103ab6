"""State: what evolves per instance, in Taichi fields, with snapshot/restore."""
from __future__ import annotations

import numpy as np
import taichi as ti

from .dims import ENVELOPE_CHANNELS, WORK_NAMES, Dims
from .kernels.linalg import inverse_size, pivot_count

__all__ = ["State", "FIELDS", "GROUPS"]


def _n(d):
    return (d.instance_count,)


def _nq(d):
    return (d.instance_count, d.q_count)


def _columns(d):
    return (d.instance_count, d.elem_count, d.thermal_node_count)


def _matrix(d):
    return (d.instance_count, d.system_size, d.system_size)


def _pivots(d):
    return (d.instance_count, pivot_count(d.elem_count))


def _inverses(d):
    return (d.instance_count, inverse_size(d.elem_count))


FIELDS = {
    # the configuration and everything the equations of motion, the thermal columns and the joint evolve
    "physics": {
        "q": ("f64", _nq), "v": ("f64", _nq), "acc": ("f64", _nq), "agen": ("f64", _nq),
        "lam": ("f64", lambda d: (d.instance_count, 3)), "t": ("f64", _n),
        "temp": ("f64", _columns), "temp_prev": ("f64", _columns),
        "thermal_window": ("f64", lambda d: (d.instance_count, 2)),
        "thermal_loads": ("f64", lambda d: (d.instance_count, d.elem_count, 4)),
        "wear": ("f64", lambda d: (d.instance_count, d.wear_bin_count)),
        "contact_on": ("i32", _n), "contact_vel0": ("f64", _n), "impact_count": ("i32", _n), "slip_total": ("f64", _n),
        "work": ("f64", lambda d: (d.instance_count, len(WORK_NAMES))),
        "power_prev": ("f64", lambda d: (d.instance_count, len(WORK_NAMES))),
        "energy_start": ("f64", _n), "loads_prev": ("f64", lambda d: (d.instance_count, d.elem_count, 2)),
    },
    # the integrator's step control, status, counters and the factorisation it carries from step to step
    "stepper": {
        "dt": ("f64", _n), "status": ("i32", _n), "reason": ("i32", _n), "fail_time": ("f64", _n),
        "step_count": ("i32", _n), "reject_count": ("i32", _n), "newton_count": ("i32", _n), "jac_count": ("i32", _n),
        "streak": ("i32", _n), "mat": ("f64", _matrix), "pivots": ("i32", _pivots), "jac_h": ("f64", _n),
        "factor_inverse": ("f64", _inverses), "factor_inverse_ready": ("i32", _n),
        "mat_spare": ("f64", _matrix), "pivots_spare": ("i32", _pivots), "jac_h_spare": ("f64", _n),
        "factor_inverse_spare": ("f64", _inverses), "factor_inverse_ready_spare": ("i32", _n),
    },
    # what the outputs need between records: the boundaries, the envelopes, the running metrics
    "recorder": {
        "metric_max": ("f64", lambda d: (d.instance_count, d.metric_count)),
        "out_last": ("f64", lambda d: (d.instance_count, d.output_count)),
        "out_prev": ("f64", lambda d: (d.instance_count, d.output_count)),
        "t_prev": ("f64", _n), "envelope": ("f64", lambda d: (d.instance_count, len(ENVELOPE_CHANNELS))),
    },
}
"""The State's fields by owner, each with its type and shape, in allocation order (see the
attributes of :class:`State`). Each part of :mod:`tisolar.sim.system` declares the fields it
reads and writes (``STATE_READS``/``STATE_WRITES``); a snapshot holds every group."""

GROUPS = {group: tuple(fields) for group, fields in FIELDS.items()}
"""Group → its field names."""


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
        mat, pivots, jac_h: the iteration matrix (N, n, n), n = ``dims.system_size``, the
            row exchanges of its structured factors (N, 4 elem_count + 10) and the step size
            the stored factors were built for (N,; 0: none stored).
        factor_inverse, factor_inverse_ready: the inverses of the structured factors'
            diagonal blocks, which the re-solve multiplies by once the factors outlive their
            step (N, 16 elem_count + 100; :func:`tisolar.sim.kernels.linalg.inverse_size`),
            and whether they belong to the stored factors (N,; 1: yes). With Jacobian reuse the
            factors carry over from step to step, so they are part of the state: a
            checkpoint without them would continue with other Newton iterates.
        mat_spare, pivots_spare, jac_h_spare, factor_inverse_spare, factor_inverse_ready_spare:
            a second stored factorisation, the last one built for another step size, with
            its row exchanges, step size (0: none), block inverses and their flag; an
            adaptive step alternates between neighbouring rungs of its ladder, and each
            rung's factors are kept (LinearSystem.take_factors_for).
    """

    def __init__(self, dims: Dims):
        self.dims = dims
        types = {"f64": ti.f64, "i32": ti.i32}
        self._fields = {name: ti.field(types[dtype], shape=shape(dims))
                        for fields in FIELDS.values() for name, (dtype, shape) in fields.items()}
        for k, f in self._fields.items():
            setattr(self, k, f)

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
