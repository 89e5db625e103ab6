"""Solves beside the time integration, for the validation cases and tests: static
equilibrium with load stepping, the thermal columns alone with the structure frozen, and
assembly or solution of the Newton system without a step. They use the integrator's physics
(:mod:`tisolar.sim.system`) on the same Model, State and Workspace."""
import numpy as np
import taichi as ti

from .enums import FailReason, Status
from .system.joint import MODE_STEP

__all__ = ["Statics"]


@ti.data_oriented
class Statics:
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ("mat",)
    STATE_WRITES = ("acc", "fail_time", "lam", "newton_count", "q", "reason", "status", "t")

    def __init__(self, integrator):
        self.integrator = integrator
        self.model, self.state, self.ws = integrator.model, integrator.state, integrator.ws
        self.nq = self.model.dims.q_count

    @property
    def n_active(self) -> int:
        return self.model.n_active

    @ti.kernel
    def _static_solve(self, n_active: ti.i32, t_eval: ti.f64, load_steps: ti.i32, max_iter: ti.i32, tol: ti.f64):
        """Static equilibrium by Newton with load stepping (validation cases); an instance
        that does not converge within max_iter at some load step is FAILED."""
        for i in range(n_active):
            for j in range(self.nq):
                self.state.acc[i, j] = 0.0
            self.integrator.thermal.element_loads(i, t_eval)
            for ls in range(load_steps):
                lf = (ls + 1.0) / load_steps
                it = 0
                done = 0
                while it < max_iter and done == 0:
                    self.integrator.assembly.assemble(i, t_eval, cm=0.0, cc=0.0, ck=1.0, s=1.0, load_factor=lf,
                                                      mode=MODE_STEP)
                    finite = self.integrator.linear.rhs_finite(i)
                    bad = 0
                    if finite == 1:
                        bad = self.integrator.linear.solve(i)
                    dmax = 0.0
                    if finite == 1 and bad == 0:
                        for j in range(self.nq):
                            self.state.q[i, j] = self.state.q[i, j] + self.ws.rhs[i, j]
                            dmax = ti.max(dmax, ti.abs(self.ws.rhs[i, j]))
                        for k in ti.static(range(3)):
                            self.state.lam[i, k] = self.state.lam[i, k] + self.ws.rhs[i, self.nq + k]
                    it += 1
                    if finite == 0:
                        self.fail(i, FailReason.NON_FINITE_STATE, t_eval)
                        done = 1
                    elif bad != 0:
                        self.fail(i, FailReason.SINGULAR_MATRIX, t_eval)
                        done = 1
                    elif ti.math.isnan(dmax):
                        self.fail(i, FailReason.NON_FINITE_STATE, t_eval)
                        done = 1
                    elif dmax < tol:
                        done = 1
                if done == 0:
                    self.fail(i, FailReason.STATIC_NOT_CONVERGED, t_eval)
                self.state.newton_count[i] = self.state.newton_count[i] + it

    @ti.func
    def fail(self, i, reason, t):
        """Mark instance i FAILED with the first reason that stopped it."""
        if self.state.status[i] != Status.FAILED:
            self.state.status[i] = Status.FAILED
            self.state.reason[i] = reason
            self.state.fail_time[i] = t

    @ti.kernel
    def _thermal_only(self, n_active: ti.i32, t_end: ti.f64, dt: ti.f64):
        """Advance only the thermal columns (structure frozen) to t_end: validation cases."""
        for i in range(n_active):
            t = self.state.t[i]
            while t < t_end:
                h = ti.min(dt, t_end - t)
                self.integrator.thermal.save_start(i)
                if self.integrator.thermal.advance(i, t, h) == 0:
                    self.fail(i, FailReason.THERMAL_NOT_CONVERGED, t)
                t = t_end if t_end - t <= dt * (1.0 + 1e-9) else t + h
            self.state.t[i] = t
            self.integrator.thermal.close_window(i, t)
            self.integrator.thermal.element_loads(i, t)

    @ti.kernel
    def _assemble_all(self, n_active: ti.i32, t: ti.f64, cm: ti.f64, cc: ti.f64, ck: ti.f64, s: ti.f64):
        """Assemble (without solving) for every instance: tests and modal analysis. The
        whole matrix is cleared first, so entries outside the structure read as zero for
        either solver (the structured assembly clears only the structure)."""
        for i in range(n_active):
            self.integrator.assembly.zero_matrix(i, 1)
            self.integrator.thermal.element_loads(i, t)
            self.integrator.assembly.assemble(i, t, cm=cm, cc=cc, ck=ck, s=s, load_factor=1.0, mode=MODE_STEP)

    @ti.kernel
    def _solve_all(self, n_active: ti.i32, out_bad: ti.types.ndarray()):
        for i in range(n_active):
            out_bad[i] = self.integrator.linear.solve(i)

    def static_solve(self, *, t_eval: float = 0.0, load_steps: int = 1, max_iter: int = 50,
                     tol: float = 1e-12, require: bool = False) -> np.ndarray:
        """Static equilibrium under the loads at ``t_eval``, applied in ``load_steps``
        increments; returns which instances converged (n_active,) bool — the others are
        FAILED with their reason. ``require``: raise RuntimeError unless all converged."""
        self._static_solve(self.n_active, float(t_eval), int(load_steps), int(max_iter), float(tol))
        n = self.n_active
        ok = self.state.status.to_numpy()[:n] != Status.FAILED
        if require and not ok.all():
            reasons = [FailReason(r).name.lower() for r in self.state.reason.to_numpy()[:n][~ok]]
            raise RuntimeError(f"static solve: {int((~ok).sum())} of {n} instances did not converge ({reasons}); "
                               f"{load_steps} load steps × {max_iter} iterations, tol {tol:g}")
        return ok

    def thermal_only(self, t_end: float, dt: float) -> None:
        """Advance only the thermal columns to ``t_end`` with step ``dt`` (structure frozen)."""
        self._thermal_only(self.n_active, float(t_end), float(dt))

    def assemble_all(self, t: float, cm: float, cc: float, ck: float, s: float):
        """Iteration matrices and right-hand sides of the active instances (numpy copies)."""
        self._assemble_all(self.n_active, float(t), float(cm), float(cc), float(ck), float(s))
        n = self.n_active
        return self.state.mat.to_numpy()[:n], self.ws.rhs.to_numpy()[:n]

    def solve_all(self):
        """Solve the assembled systems in place with each instance's linear solver: the
        solutions (n_active, system_size) and a singular flag per instance (tests)."""
        n = self.n_active
        bad = np.zeros(n, dtype=np.int32)
        self._solve_all(n, bad)
        return self.ws.rhs.to_numpy()[:n], bad
