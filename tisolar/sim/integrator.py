"""Generalized-α (index 3) for a batch: one thread per instance, each with its own t and dt.

Scheme (Arnold & Brüls 2007, Chung & Hulbert 1993 parameters from ρ∞):

    q₊ = q + h v + h²(½ − β) a + h² β a₊,   v₊ = v + h(1 − γ) a + h γ a₊,
    (1 − α_m) a₊ + α_m a = (1 − α_f) q̈₊ + α_f q̈,
    M q̈₊ + Φ_qᵀ λ₊ + f_int(q₊) − Q(q₊, v₊, t₊) = 0,   Φ(q₊) = 0.

Newton unknowns are Δq and the scaled multipliers λ̃ = h²β λ; the dynamic rows are scaled
by h²β so the iteration matrix

    [ M (1−α_m)/(1−α_f) + hγ C + h²β (K + (Φ_qᵀλ)_q)   Φ_qᵀ ]
    [ Φ_q                                             0    ]

is O(1) in both blocks (Bottasso, Bauchau & Cardona 2007). It is solved inside the instance's thread
by its structure (the panel's block-tridiagonal part condensed onto the root block, kernels/linalg.py),
or by dense LU with partial pivoting as the reference, and its factors are reused across iterations
and steps while Newton contracts (newton_step). A step whose Newton loop fails is retried with h/2;
below ``dt_min`` the instance is marked FAILED with a reason and the batch goes on.
"""

import numpy as np
import taichi as ti

from .taichi_workarounds import worker_slots
from .dims import Dims
from .enums import FailReason, JointKind, NewtonStop, Status, ThermalMode
from .model import Model
from .state import State
from .system.assembly import Assembly
from .system.controller import Controller
from .system.energy import EnergyLedger
from .system.hinge import Hinge
from .system.initial import InitialState
from .system.joint import MODE_INIT, MODE_STEP, Joint
from .system.linear import LinearSystem
from .system.recorder import Recorder
from .system.thermal_column import ThermalColumns
from .workspace import Workspace

__all__ = ["GeneralizedAlpha", "MODE_STEP", "MODE_INIT"]

_GROW_AFTER = 8  # consecutive accepted steps before a reduced dt is doubled again
_REUSE_CONTRACTION = 0.1   # slowest accepted contraction of a reused iteration matrix
_SNAP = 1e-6               # relative step change of a landing on an output time (advance_instance)


@ti.data_oriented
class GeneralizedAlpha:
    """Integrator over a :class:`Model`, advancing a :class:`State` with a :class:`Workspace`.

    The physics lives in :mod:`tisolar.sim.system` (thermal columns, joint, hinge mechanisms,
    controller, assembly, initial state, recorder); this class keeps the time scheme: the
    generalized-α update, Newton with Jacobian reuse, step retry and step-size control and
    the segment kernel (the static and thermal-only solves of the validation cases are
    :class:`tisolar.sim.statics.Statics`).
    """

    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ()
    STATE_WRITES = ("acc", "agen", "dt", "fail_time", "jac_count", "jac_h", "lam", "metric_max",
                    "newton_count", "q", "reason", "reject_count", "status", "step_count", "streak", "t", "v")

    def __init__(self, model: Model, state: State, workspace: Workspace):
        self.model, self.state, self.ws = model, state, workspace
        d: Dims = model.dims
        self.n_elem, self.nq, self.ns = d.elem_count, d.q_count, d.system_size
        parts = (model, state, workspace)
        self.thermal = ThermalColumns(*parts)
        self.joint = Joint(*parts)
        self.hinge = Hinge(*parts)
        self.controller = Controller(*parts)
        self.initial = InitialState(*parts)
        self.linear = LinearSystem(*parts)
        self.assembly = Assembly(*parts, joint=self.joint, hinge=self.hinge, controller=self.controller)
        self.energy = EnergyLedger(*parts, thermal=self.thermal, joint=self.joint, hinge=self.hinge,
                                   controller=self.controller)
        self.recorder = Recorder(*parts, thermal=self.thermal, joint=self.joint, hinge=self.hinge,
                                 controller=self.controller, energy=self.energy)
        self._no_record = self.recorder.segment_arrays(1, 1)    # the arrays of a launch that does not record

    # ------------------------------------------------------------- kernels
    @ti.kernel
    def _initialize(self, n_active: ti.i32):
        """Reference configuration, initial velocities, counters and metrics reset."""
        for i in range(n_active):
            self.initial.configuration(i)
            self.initial.reset(i)

    @ti.kernel
    def _start_outputs(self, n_active: ti.i32):
        """The work ledgers and the output history at the current state."""
        for i in range(n_active):
            if self.model.par[i].joint_kind == JointKind.CLEARANCE:
                self.joint.start_work(i)
            self.energy.start(i, self.state.t[i])
            self.recorder.start(i, self.state.t[i])

    @ti.func
    def newton_step(self, i, t0, h, thermal_ok, init):
        """One generalized-α step from t0 to t0 + h; returns (ok, reason, Newton iterations).

        ``thermal_ok = 0``: the multirate thermal step this step needs did not converge
        (the step is rejected without Newton). Single-rate thermal advances here.
        ``init = 1`` (h = 0): the q̈, λ of the current state that satisfy Φ̈ = 0 (one compiled copy).
        """
        p = self.model.par[i]
        am = p.alpha_m
        af = p.alpha_f
        ga = p.gamma
        be = p.beta
        t1 = t0 + h
        ok = 0
        reason = FailReason.NEWTON_DIVERGED
        it = 0
        th_ok = thermal_ok
        if self.single_rate_fem(i) and init == 0:
            th_ok = self.thermal.advance(i, t0, h)
        self.thermal.element_loads(i, t1)
        for j in range(self.nq):
            if init == 1:   # the residual holds M q̈ + Φ_qᵀλ: from 0 the solve gives q̈, λ themselves
                self.state.acc[i, j] = 0.0
                self.state.lam[i, ti.min(j, 2)] = 0.0
            else:           # the predictor q̈₊ = q̈
                a_new = (self.state.acc[i, j] - am * self.state.agen[i, j]) / (1.0 - am)
                q_j, v_j, a_j = self.state.q[i, j], self.state.v[i, j], self.state.agen[i, j]
                self.state.q[i, j] = q_j + (h * v_j + h * h * ((0.5 - be) * a_j + be * a_new))
                self.state.v[i, j] = v_j + (h * ((1.0 - ga) * a_j + ga * a_new))
                self.state.agen[i, j] = a_new
        s = h * h * be
        cm = (1.0 - am) / (1.0 - af)
        cc, mode = h * ga, MODE_STEP
        if init == 1:
            s, cm, cc, mode = 1.0, 1.0, 0.0, MODE_INIT
        gq = ga / (be * h)
        bq = (1.0 - am) / (be * h * h * (1.0 - af))
        aq = 1.0 / (be * h * h)
        # modified Newton: the factors of an earlier iteration or step of the same size (the last two
        # sizes' are kept) are reused while the corrections contract by _REUSE_CONTRACTION per iteration;
        # fresh ones for a third size, at the first slow contraction, or always without jacobian_reuse
        # or with the dense solver. The converged state meets the same tolerance; only the iterates change.
        structured = self.linear.structured(i)
        can_reuse = p.integrator_jacobian_reuse == 1 and structured
        reuse = 0
        # a step snapped onto an output time differs from the factors' by round-off (≤ 1e-6 h):
        # reuse them (it used to cost a factorisation at every output time)
        if can_reuse and init == 0:
            reuse = self.linear.take_factors_for(i, h, _SNAP)
        d_prev = 0.0
        max_iter = p.integrator_newton_max_iter if init == 0 else 1
        if th_ok == 0:
            reason = FailReason.THERMAL_NOT_CONVERGED     # retried with a shorter step
            max_iter = 0
        while it < max_iter and ok == 0:
            bad = 0
            # one call site with a runtime flag: Taichi inlines every call of assemble
            self.assembly.assemble(i, t1, cm=cm, cc=cc, ck=s * (1 - init), s=s, load_factor=1.0, mode=mode,
                                   with_matrix=1 - reuse)
            finite = self.linear.rhs_finite(i)
            if finite == 0:
                bad = 1
            elif reuse == 0:
                bad = self.linear.factor(i)
                if bad == 0 and structured:
                    self.state.jac_h[i] = h
                self.state.jac_count[i] = self.state.jac_count[i] + (1 - init)
            if bad == 0 and structured:
                self.linear.resolve(i)
            it += 1
            if finite == 0:
                reason = FailReason.NON_FINITE_STATE
                it = max_iter
            elif bad != 0:
                reason = FailReason.SINGULAR_MATRIX
                it = max_iter
            elif init == 1:
                for j in range(self.nq):
                    self.state.acc[i, j] = self.ws.rhs[i, j]
                    self.state.agen[i, j] = self.ws.rhs[i, j]
                for k in ti.static(range(3)):
                    self.state.lam[i, k] = self.ws.rhs[i, self.nq + k]
                ok = 1
            else:
                dmax = 0.0
                qmax = 1.0
                for j in range(self.nq):
                    dq = self.ws.rhs[i, j]
                    self.state.q[i, j] = self.state.q[i, j] + dq
                    self.state.v[i, j] = self.state.v[i, j] + (gq * dq)
                    self.state.acc[i, j] = self.state.acc[i, j] + (bq * dq)
                    self.state.agen[i, j] = self.state.agen[i, j] + (aq * dq)
                    dmax = ti.max(dmax, ti.abs(dq))
                    qmax = ti.max(qmax, ti.abs(self.state.q[i, j]))
                for k in ti.static(range(3)):
                    self.state.lam[i, k] = self.state.lam[i, k] + (self.ws.rhs[i, self.nq + k] / s)
                if ti.math.isnan(dmax):
                    reason = FailReason.NON_FINITE_STATE
                    it = max_iter
                elif dmax <= p.integrator_newton_tol * qmax:
                    ok = 1
                elif (p.integrator_newton_stop == NewtonStop.CONTRACTION and dmax < d_prev
                      and dmax * dmax <= p.integrator_newton_tol * qmax * (d_prev - dmax)):
                    # θ = dmax / d_prev: the iterate is within θ/(1 − θ)·dmax of the solution
                    # (a contraction's geometric tail), so the next correction is not needed
                    ok = 1
                elif reuse == 1 and d_prev > 0.0 and dmax > _REUSE_CONTRACTION * d_prev:
                    reuse = 0       # stale matrix converging too slowly: rebuild it
                elif can_reuse:
                    reuse = 1
                d_prev = dmax
        return ok, reason, it

    @ti.func
    def on_ladder(self, x, p):
        """The step the controller's proposal x [s] is rounded down to: the largest
        dt · r^-k ≤ x to round-off (k = 0, 1, …; r = integrator.step_ratio), not below dt_min
        while x is not; x itself for r = 1. Steps on a ladder repeat, and a repeated step reuses the
        factorised iteration matrix (newton_step)."""
        y = x
        r = p.integrator_step_ratio
        if r > 1.0:
            k = ti.max(0.0, ti.ceil(ti.log(p.integrator_dt / x) / ti.log(r) - 1e-9))
            y = p.integrator_dt * r ** (-k)
            if y < p.integrator_dt_min and x >= p.integrator_dt_min:
                y = p.integrator_dt_min
        return y

    @ti.func
    def single_rate_fem(self, i):
        p = self.model.par[i]
        return p.thermal_load == ThermalMode.FEM and p.thermal_step == 0.0

    @ti.func
    def save_step_start(self, i):
        for j in range(self.nq):
            self.ws.q0[i, j] = self.state.q[i, j]
            self.ws.v0[i, j] = self.state.v[i, j]
            self.ws.acc0[i, j] = self.state.acc[i, j]
            self.ws.agen0[i, j] = self.state.agen[i, j]
        for k in ti.static(range(3)):
            self.ws.lam0[i, k] = self.state.lam[i, k]
        if self.single_rate_fem(i):
            self.thermal.save_start(i)

    @ti.func
    def restore_step_start(self, i):
        for j in range(self.nq):
            self.state.q[i, j] = self.ws.q0[i, j]
            self.state.v[i, j] = self.ws.v0[i, j]
            self.state.acc[i, j] = self.ws.acc0[i, j]
            self.state.agen[i, j] = self.ws.agen0[i, j]
        for k in ti.static(range(3)):
            self.state.lam[i, k] = self.ws.lam0[i, k]
        if self.single_rate_fem(i):
            self.thermal.restore_start(i)

    @ti.kernel
    def _advance(self, n_active: ti.i32, times: ti.types.ndarray(dtype=ti.f64, ndim=1), slots: ti.i32,
                 per_worker: ti.i32, init: ti.i32, recording: ti.i32,
                 frame: ti.types.ndarray(dtype=ti.f64, ndim=3), grid: ti.types.ndarray(dtype=ti.f64, ndim=3),
                 failed_at: ti.types.ndarray(dtype=ti.i32, ndim=2)):
        """Every running instance steps on its own to each of ``times`` in turn (or until it fails);
        ``recording = 1`` records each segment's end (Recorder.segment_row); ``init = 1`` solves
        for consistent accelerations instead (newton_step) and takes no step."""
        # workers take instances from a queue: a fixed share per thread left a core idle (worker_slots)
        self.ws.next_instance[None] = 0
        for j in range(slots):
            if j % per_worker == 0:
                i = ti.atomic_add(self.ws.next_instance[None], 1)
                while i < n_active:
                    for k in range(times.shape[0]):
                        self.advance_instance(i, times[k], init)
                        if recording == 1:
                            self.recorder.segment_row(i, times[k], k, frame, grid, failed_at)
                    i = ti.atomic_add(self.ws.next_instance[None], 1)

    @ti.func
    def advance_instance(self, i, t_target, init):
        """Instance i's own step loop to t_target: Newton, error control, retries, metrics (or init)."""
        p = self.model.par[i]
        # per-instance scalars live in registers during the segment: written every step
        # into fields, neighbouring instances on different cores would share cache lines
        t = self.state.t[i]
        dt = self.state.dt[i]
        status = self.state.status[i]
        streak = self.state.streak[i]
        steps = 0
        rejects = 0
        iters = 0
        mets = ti.Vector.zero(ti.f64, self.model.dims.metric_count)
        for m in ti.static(range(self.model.dims.metric_count)):
            mets[m] = self.state.metric_max[i, m]
        while status == Status.RUNNING and (t < t_target or init == 1):
            # the step is never shortened to hit t_target (the output schedule would change the
            # trajectory); a fixed step only snaps onto t_target when the remaining time is one step
            # to within round-off. An adaptive step never does: its ladder sums meet output times to
            # round-off anyway, and the snapped step's round-off would make the rattling depend on them
            h = dt * (1 - init)
            landing = 0
            if p.integrator_adaptive == 0 and ti.abs(t_target - t - h) <= _SNAP * h:
                h = t_target - t
                landing = 1
            thermal_ok = 1
            if p.thermal_load == ThermalMode.FEM and p.thermal_step > 0.0 and init == 0:
                # multirate: the columns run ahead on their own step, from accepted states only,
                # so a rejected mechanical step never has to undo them
                thermal_ok = self.thermal.catch_up(i, t + h)
            self.save_step_start(i)
            ok, reason, it = self.newton_step(i, t, h, thermal_ok, init)
            if init == 1:
                if ok == 0:
                    status = Status.FAILED
                    self.state.reason[i] = reason
                break
            iters += it
            grow = 2.0
            if ok == 1 and p.integrator_adaptive == 1:
                # Zienkiewicz–Xie local error of the pin–sleeve motion: h²|β − 1/6| |Δd̈|
                a1 = self.joint.pin_relative_accel(self.state.q, self.state.v, self.state.acc, i, p)
                a0 = self.joint.pin_relative_accel(self.ws.q0, self.ws.v0, self.ws.acc0, i, p)
                err = h * h * ti.abs(p.beta - 1.0 / 6.0) * (a1 - a0).norm() / p.integrator_error_tol
                grow = ti.min(2.0, 0.9 * ti.max(err, 1e-12) ** (-1.0 / 3.0))
                if err > 1.0:
                    ok = 0
                    reason = FailReason.STEP_TOO_SMALL
            if ok == 1:
                t_old = t
                t = t_target if landing == 1 else t + h
                steps += 1
                streak += 1
                if p.integrator_adaptive == 1:
                    dt = self.on_ladder(ti.min(p.integrator_dt, ti.max(h * grow, p.integrator_dt_min)), p)
                elif streak >= _GROW_AFTER and dt < p.integrator_dt:
                    dt = ti.min(2.0 * dt, p.integrator_dt)
                    streak = 0
                if p.joint_kind == JointKind.CLEARANCE:
                    self.joint.after_step(i, h)
                self.energy.after_step(i, t, h)
                o = self.recorder.outputs(i, t)
                self.recorder.after_step(i, t_old, o)
                vals = self.recorder.metric_values(i, t, o)
                for m in ti.static(range(self.model.dims.metric_count)):
                    mets[m] = ti.max(mets[m], ti.abs(vals[m]))
            else:
                self.restore_step_start(i)
                rejects += 1
                streak = 0
                if reason == FailReason.STEP_TOO_SMALL:
                    dt = self.on_ladder(h * ti.max(0.2, grow), p)
                else:
                    dt = 0.5 * ti.min(dt, h)
                if dt < p.integrator_dt_min:
                    status = Status.FAILED
                    self.state.reason[i] = reason
                    self.state.fail_time[i] = t
        self.state.t[i] = t
        self.state.dt[i] = dt
        self.state.status[i] = status
        self.state.streak[i] = streak
        self.state.step_count[i] = self.state.step_count[i] + steps
        self.state.reject_count[i] = self.state.reject_count[i] + rejects
        self.state.newton_count[i] = self.state.newton_count[i] + iters
        for m in ti.static(range(self.model.dims.metric_count)):
            self.state.metric_max[i, m] = mets[m]

    @ti.kernel
    def _finish(self, n_active: ti.i32):
        """Instances still running at the end of the run have finished."""
        for i in range(n_active):
            if self.state.status[i] == Status.RUNNING:
                self.state.status[i] = Status.FINISHED

    # --------------------------------------------------------- host launchers
    @property
    def n_active(self) -> int:
        return self.model.n_active

    def initialize(self) -> None:
        """Reference configuration and consistent initial accelerations for the loaded batch."""
        self._initialize(self.n_active)
        self.consistent_accelerations()

    def consistent_accelerations(self) -> None:
        """Recompute q̈, λ at the current state (after loading new parameters onto a state)
        and restart the output history there: the stepping kernel's solve (init = 1)."""
        self._advance(self.n_active, np.zeros(1), *worker_slots(self.n_active), 1, 0, *self._no_record)
        self._start_outputs(self.n_active)

    def advance(self, t_target: float) -> None:
        """Advance every running instance to ``t_target`` [s]."""
        self._advance(self.n_active, np.array([float(t_target)]), *worker_slots(self.n_active), 0, 0,
                      *self._no_record)

    def advance_recording(self, times):
        """Advance through the output times ``times`` [s] (increasing) in one launch: (frames
        (n_active, K, output_count), grid rows (n_active, K, output_count + 3), the number failed
        at the last), each segment's end as :meth:`record_segment` gives it."""
        times = np.ascontiguousarray(times, dtype=np.float64)
        frame, grid, failed_at = self.recorder.segment_arrays(self.n_active, len(times))
        self._advance(self.n_active, times, *worker_slots(self.n_active), 0, 1, frame, grid, failed_at)
        failed = self.recorder.refresh_failed(self.n_active, frame, failed_at)
        return frame, grid, failed

    def finish(self) -> None:
        """Mark the instances still running as finished (the end of a run)."""
        self._finish(self.n_active)

    def record(self):
        """Output channels (n_active, output_count) at each instance's current time."""
        return self.recorder.record(self.n_active)

    def record_segment(self, t_grid: float):
        """The end of a segment, after advance(t_grid): (record(), the channels on the output
        time ``t_grid`` and the envelopes of the interval it closes, (n_active,
        len(SERIES_NAMES)), the number of failed instances); call once per output time."""
        return self.recorder.record_segment(self.n_active, t_grid)

    def invariants(self):
        """(n_active, 5): kinetic energy [J], strain energy [J], P_x, P_y [N·s], L_z [N·m·s]."""
        return self.recorder.invariants(self.n_active)
