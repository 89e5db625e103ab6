"""What an instance reports: the output channels (placed by name, from
:data:`tisolar.sim.dims.OUTPUT_NAMES`), the running-metric quantities (from
:data:`tisolar.sim.dims.METRIC_NAMES`) and the energy/momentum invariants."""

import numpy as np
import taichi as ti

from ..taichi_workarounds import instance_spread
from ...channels import TABLE
from ..dims import ENVELOPE_CHANNELS, METRIC_NAMES, OUTPUT_INDEX, OUTPUT_NAMES, WORK_NAMES
from ..enums import JointKind, Status
from ..kernels.layout import node_base
from ..kernels.worn import NO_START
from .part import Part

__all__ = ["Recorder"]

_METRICS = tuple((OUTPUT_INDEX[source], offset, late) for _name, source, offset, late in TABLE.metric_plan)
"""Per running metric (tisolar.channels.ChannelTable.metric_plan): its channel's slot, the
offset subtracted before |·| and whether it counts only in the late window."""

_O = OUTPUT_INDEX
_N_OUT = len(OUTPUT_NAMES)
_N_METRICS = len(METRIC_NAMES)
_ENV = tuple(OUTPUT_INDEX[c] for c in ENVELOPE_CHANNELS)
_NORMAL_WORK = WORK_NAMES.index("normal_work")
_N_ENV = len(ENVELOPE_CHANNELS)


@ti.data_oriented
class Recorder(Part):
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ("impact_count", "q", "status", "t", "wear", "work")
    STATE_WRITES = ("envelope", "out_last", "out_prev", "t_prev")

    def __init__(self, model, state, ws, *, thermal, joint, hinge, controller, energy):
        super().__init__(model, state, ws)
        self.thermal, self.joint, self.hinge, self.controller = thermal, joint, hinge, controller
        self.energy = energy
        d = self.dims
        self.n_elem, self.n_tn, self.n_bins = d.elem_count, d.thermal_node_count, d.wear_bin_count

    @ti.func
    def outputs(self, i, t):
        """The :data:`tisolar.sim.dims.OUTPUT_NAMES` channels of instance i at time t."""
        p = self.model.par[i]
        o = ti.Vector.zero(ti.f64, _N_OUT)
        ref, _ref_v = self.controller.reference(i, t)
        phi, g, _hphi, v3 = self.hinge.angle(i)
        ts, _dts = self.hinge.spring(i, phi)
        tl, _dl, _dld = self.hinge.latch(i, phi, g.dot(v3))
        fc = self.controller.force(i, t)
        tip = node_base(self.n_elem)
        tip_rel = self.joint.hinge_offset_body(i, tip)
        o[_O["t"]] = t
        o[_O["body_x"]] = self.state.q[i, 0]
        o[_O["body_y"]] = self.state.q[i, 1]
        o[_O["body_theta"]] = self.state.q[i, 2]
        o[_O["body_y_rel"]] = self.state.q[i, 1] - ref[1]
        o[_O["deploy_angle"]] = phi
        o[_O["spring_torque"]] = ts
        o[_O["latch_torque"]] = tl
        o[_O["control_force_x"]] = fc[0]
        o[_O["control_force_y"]] = fc[1]
        o[_O["control_torque"]] = fc[2]
        o[_O["drive_force"]] = self.controller.drive(i, t)
        o[_O["tip_x"]] = self.state.q[i, tip]
        o[_O["tip_y"]] = self.state.q[i, tip + 1]
        o[_O["tip_y_rel"]] = tip_rel[1]
        o[_O["thermal_curvature"]] = self.ws.elem_load[i, 0, 1]
        o[_O["thermal_axial_strain"]] = self.ws.elem_load[i, 0, 0]
        nt = self.n_tn
        t_up_m = 0.0
        t_low_m = 0.0
        w, is_open = self.thermal.window_weight(i, t)
        for e in range(self.n_elem):
            t_up_m += self.thermal.node_temperature(i, e, nt - 1, w, is_open) / self.n_elem
            t_low_m += self.thermal.node_temperature(i, e, 0, w, is_open) / self.n_elem
        t_up_r = self.thermal.node_temperature(i, 0, nt - 1, w, is_open)
        t_low_r = self.thermal.node_temperature(i, 0, 0, w, is_open)
        o[_O["T_up_root"]] = t_up_r
        o[_O["T_low_root"]] = t_low_r
        o[_O["dT_root"]] = t_up_r - t_low_r
        o[_O["T_up_mean"]] = t_up_m
        o[_O["T_low_mean"]] = t_low_m
        o[_O["dT_mean"]] = t_up_m - t_low_m
        if p.joint_kind == JointKind.CLEARANCE:
            x, xd = self.joint.local(i)
            _jq, fn, ft, _jd, _jv, _jdd, _jphi, _jarm = self.joint.contact_force(i, x, xd, NO_START)
            wmax = 0.0
            for k in range(self.n_bins):
                wmax = ti.max(wmax, self.state.wear[i, k])
            o[_O["contact_force"]] = fn
            o[_O["friction_force"]] = ft
            o[_O["wear_depth_max"]] = wmax
            o[_O["impact_count"]] = ti.cast(self.state.impact_count[i], ti.f64)
            o[_O["normal_work"]] = self.state.work[i, _NORMAL_WORK]
        pin = self.joint.hinge_offset_body(i, 3)   # pin centre relative to the sleeve centre
        o[_O["pin_dx"]] = pin[0]
        o[_O["pin_dy"]] = pin[1]
        if p.metrics_energy_balance == 1:
            e = self.energy.mechanical_energy(i)
            o[_O["mechanical_energy"]] = e
            o[_O["energy_residual"]] = self.energy.residual(i, e)
        return o

    @ti.func
    def metric_values(self, i, t, o):
        """The :data:`tisolar.sim.dims.METRIC_NAMES` quantities (before |·|) at time t, from the
        instance's outputs ``o`` at t."""
        late = 0.0
        if t >= self.model.par[i].metrics_late_window_start:
            late = 1.0
        m = ti.Vector.zero(ti.f64, _N_METRICS)
        for k in ti.static(range(_N_METRICS)):
            src, offset, is_late = ti.static(_METRICS[k])
            v = o[src]
            if ti.static(offset != 0.0):
                v = o[src] - offset
            if ti.static(is_late):
                v = late * v
            m[k] = v
        return m

    @ti.func
    def start(self, i, t):
        """The output history at the initial state: both boundaries at t, envelopes |o(t)|."""
        o = self.outputs(i, t)
        for k in ti.static(range(_N_OUT)):
            self.state.out_last[i, k] = o[k]
            self.state.out_prev[i, k] = o[k]
        self.state.t_prev[i] = t
        for k in ti.static(range(_N_ENV)):
            self.state.envelope[i, k] = ti.abs(o[_ENV[k]])

    @ti.func
    def after_step(self, i, t_old, o):
        """An accepted step ended at the state's time with outputs ``o``: shift the boundary
        history and widen the envelopes."""
        for k in ti.static(range(_N_OUT)):
            self.state.out_prev[i, k] = self.state.out_last[i, k]
            self.state.out_last[i, k] = o[k]
        self.state.t_prev[i] = t_old
        for k in ti.static(range(_N_ENV)):
            self.state.envelope[i, k] = ti.max(self.state.envelope[i, k], ti.abs(o[_ENV[k]]))

    @ti.func
    def segment_row(self, i, t_grid, k, frame: ti.template(), grid: ti.template(), failed_at: ti.template()):
        """The end of instance i's segment to ``t_grid``, as row k of ``frame`` (n, K, output
        count), ``grid`` (n, K, output count + envelopes) and ``failed_at`` (n, K): the frame at
        the instance's own time (the outputs of its last accepted step, ``out_last``, which are
        outputs(t) of its current state) and the grid row — the channels at t_grid, linear
        between the two step boundaries around it (exactly the boundary's values when a step
        ends on t_grid; NaN for an instance that stopped before it), then the envelopes, which
        restart for the next interval; failed_at = 1 for a failed instance, whose thermal
        columns may have run ahead of its last accepted state, so that its frame must be
        computed afresh (record)."""
        failed_at[i, k] = 1 if self.state.status[i] == Status.FAILED else 0
        for c in ti.static(range(_N_OUT)):
            frame[i, k, c] = self.state.out_last[i, c]
        t1 = self.state.t[i]
        t0 = self.state.t_prev[i]
        if t1 < t_grid - 1e-9 * ti.max(1.0, ti.abs(t_grid)):
            for c in ti.static(range(_N_OUT)):
                grid[i, k, c] = ti.math.nan
        elif t1 == t_grid or t1 <= t0:
            for c in ti.static(range(_N_OUT)):
                grid[i, k, c] = self.state.out_last[i, c]
        else:
            w = (t_grid - t0) / (t1 - t0)
            for c in ti.static(range(_N_OUT)):
                a = self.state.out_prev[i, c]
                grid[i, k, c] = a + w * (self.state.out_last[i, c] - a)
        grid[i, k, 0] = t_grid
        for c in ti.static(range(_N_ENV)):
            grid[i, k, _N_OUT + c] = self.state.envelope[i, c]
            self.state.envelope[i, c] = 0.0

    @ti.kernel
    def _record_segment(self, n_active: ti.i32, t_grid: ti.f64, frame: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        grid: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        failed_at: ti.types.ndarray(dtype=ti.i32, ndim=2)):
        """:meth:`segment_row` of every instance, in one launch."""
        for i in range(n_active):
            self.segment_row(i, t_grid, 0, frame, grid, failed_at)

    def segment_arrays(self, n_active: int, n_times: int):
        """Empty (frame, grid, failed_at) arrays for ``n_times`` segment ends (segment_row)."""
        return (np.empty((n_active, n_times, _N_OUT)), np.empty((n_active, n_times, _N_OUT + _N_ENV)),
                np.empty((n_active, n_times), dtype=np.int32))

    def refresh_failed(self, n_active: int, frame, failed_at) -> int:
        """Frames of the failed instances computed afresh (segment_row); the number failed at
        the last segment end."""
        rows, ends = np.nonzero(failed_at)
        if len(rows):
            frame[rows, ends] = self.record(n_active)[rows]
        return int(failed_at[:, -1].sum())

    def record_segment(self, n_active: int, t_grid: float):
        """(frame, grid row, failed) at the end of the segment to ``t_grid``: the frame as
        :meth:`record` gives it, (n_active, output_count), the channels on the output time
        and the envelopes of the interval it closes, (n_active, output_count + 3)
        (:data:`tisolar.sim.dims.SERIES_NAMES`), and the number of failed instances. One launch, and
        no outputs computed again while no instance has failed (a segment of a step or two of a
        large batch paid more for recording than for stepping); a run records in the stepping
        launch itself (GeneralizedAlpha.advance_recording)."""
        # written straight into arrays of the active rows: copying the capacity-sized field at
        # every output time cost ~0.5 ms, more than a step of a small batch
        frame, grid, failed_at = self.segment_arrays(n_active, 1)
        self._record_segment(n_active, float(t_grid), frame, grid, failed_at)
        failed = self.refresh_failed(n_active, frame, failed_at)
        return frame[:, 0], grid[:, 0], failed

    @ti.kernel
    def _record(self, n_active: ti.i32, out: ti.types.ndarray(dtype=ti.f64, ndim=2), spread: ti.i32):
        for j in range(n_active * spread):     # outputs cost µs each: every thread
            if j % spread == 0:
                i = j // spread
                if self.state.status[i] == Status.FAILED:
                    # the Workspace holds the loads of the step it last attempted, not of its state
                    self.thermal.element_loads(i, self.state.t[i])
                o = self.outputs(i, self.state.t[i])
                for k in ti.static(range(_N_OUT)):
                    out[i, k] = o[k]

    @ti.kernel
    def _invariants(self, n_active: ti.i32, out: ti.types.ndarray(dtype=ti.f64, ndim=2)):
        """Kinetic energy, strain energy, linear momentum (x, y) and angular momentum (z, about the origin)."""
        for i in range(n_active):
            kin, px, py, lz = self.energy.kinetic_and_momenta(i)
            self.thermal.element_loads(i, self.state.t[i])
            out[i, 0] = kin
            out[i, 1] = self.energy.strain_energy(i)
            out[i, 2] = px
            out[i, 3] = py
            out[i, 4] = lz

    def record(self, n_active: int):
        """Output channels (n_active, output_count) at each instance's current time."""
        out = np.empty((n_active, _N_OUT))
        self._record(n_active, out, instance_spread(n_active))
        return out

    def invariants(self, n_active: int):
        """(n_active, 5): kinetic energy [J], strain energy [J], P_x, P_y [N·s], L_z [N·m·s]."""
        out = np.empty((n_active, 5))
        self._invariants(n_active, out)
        return out
