"""The instance's linear solve of the Newton system: the structured bordered
block-tridiagonal factorisation (kernels/linalg.py), whose factors stay in State.mat (and
their block inverses in State.factor_inverse) for reuse, or dense LU with partial pivoting as the reference."""
import taichi as ti

from ..enums import LinearSolver
from ..kernels.linalg import (bordered_tridiagonal_factor, bordered_tridiagonal_resolve,
                              bordered_tridiagonal_resolve_by_inverses, inverse_size, lu_solve_inplace, pivot_count,
                              store_block_inverses, swap_structured_entries)
from .part import Part

__all__ = ["LinearSystem"]


@ti.data_oriented
class LinearSystem(Part):
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ()
    STATE_WRITES = ("factor_inverse", "factor_inverse_ready", "factor_inverse_ready_spare", "factor_inverse_spare",
                    "jac_h", "jac_h_spare", "mat", "mat_spare", "pivots", "pivots_spare")

    def __init__(self, model, state, ws):
        super().__init__(model, state, ws)
        d = self.dims
        self.n_elem, self.nq, self.ns = d.elem_count, d.q_count, d.system_size
        self.n_inverse, self.n_pivots = inverse_size(d.elem_count), pivot_count(d.elem_count)

    @ti.func
    def structured(self, i):
        return self.model.par[i].integrator_linear_solver == LinearSolver.STRUCTURED

    @ti.func
    def factor(self, i):
        """Dense LU: solves mat[i] x = rhs[i] (x → rhs[i]) as it factorises; structured:
        factorises mat[i] in place for :meth:`resolve`. Returns 1 if singular."""
        bad = 0
        if self.model.par[i].integrator_linear_solver == LinearSolver.DENSE:
            bad = lu_solve_inplace(self.state.mat, self.ws.rhs, i, self.ns)
        else:
            bad = bordered_tridiagonal_factor(self.state.mat, self.state.pivots, i, self.n_elem, self.nq)
            self.state.factor_inverse_ready[i] = 0
        return bad

    @ti.func
    def invert_blocks(self, i):
        """The stored factors' block inverses, once per factorisation: for factors that
        outlive the step that built them (their re-solves then multiply, 1.3–1.6× faster alone;
        the inverses cost two to three re-solves, more than a step that refactorises would
        get back)."""
        if self.structured(i) and self.state.factor_inverse_ready[i] == 0:
            store_block_inverses(self.state.mat, self.state.pivots, self.state.factor_inverse, i,
                                 self.n_elem, self.nq)
            self.state.factor_inverse_ready[i] = 1

    @ti.func
    def take_factors_for(self, i, h, snap):
        """1 if stored factors were built for the step h [s] (to a relative ``snap``): the
        current ones, or the spare, which then becomes current — an adaptive step moves
        between neighbouring rungs of its ladder and back, and each rung's last factors are
        kept. They get their block inverses (they outlive their step). 0: none; the
        current factors, if any, become the spare, and a new factorisation replaces the
        current."""
        reuse = 0
        jh = self.state.jac_h[i]
        hs = self.state.jac_h_spare[i]
        if ti.abs(h - jh) > snap * jh and (jh > 0.0 or ti.abs(h - hs) <= snap * hs):
            self.swap_factors(i)
            jh = hs
        if ti.abs(h - jh) <= snap * jh:
            reuse = 1
            self.invert_blocks(i)
        return reuse

    @ti.func
    def swap_factors(self, i):
        """Exchanges the stored factorisation (the structured factors' entries, row
        exchanges, block inverses, step size) with the spare. Only the factors' entries move
        (:func:`swap_structured_entries`): the whole matrix made the clearance step 1.15×
        instead of 1.20× (docs/performance.md)."""
        swap_structured_entries(self.state.mat, self.state.mat_spare, i, self.n_elem, self.nq)
        for k in range(self.n_pivots):
            x = self.state.pivots[i, k]
            self.state.pivots[i, k] = self.state.pivots_spare[i, k]
            self.state.pivots_spare[i, k] = x
        ready = self.state.factor_inverse_ready[i]
        if ready == 1 or self.state.factor_inverse_ready_spare[i] == 1:
            for k in range(self.n_inverse):
                x = self.state.factor_inverse[i, k]
                self.state.factor_inverse[i, k] = self.state.factor_inverse_spare[i, k]
                self.state.factor_inverse_spare[i, k] = x
        self.state.factor_inverse_ready[i] = self.state.factor_inverse_ready_spare[i]
        self.state.factor_inverse_ready_spare[i] = ready
        h = self.state.jac_h[i]
        self.state.jac_h[i] = self.state.jac_h_spare[i]
        self.state.jac_h_spare[i] = h

    @ti.func
    def resolve(self, i):
        """rhs[i] ← mat[i]⁻¹ rhs[i] with the stored structured factors: by their block
        inverses where :meth:`invert_blocks` made them, else by substitution."""
        if self.state.factor_inverse_ready[i] == 1:
            bordered_tridiagonal_resolve_by_inverses(self.state.mat, self.state.factor_inverse, self.ws.rhs, i,
                                                     self.n_elem, self.nq)
        else:
            bordered_tridiagonal_resolve(self.state.mat, self.ws.rhs, self.state.pivots, i, self.n_elem, self.nq)

    @ti.func
    def solve(self, i):
        """mat[i] x = rhs[i], x → rhs[i], by the instance's linear solver; 1 if singular.
        The structured solver leaves its factors in mat[i] (see GeneralizedAlpha.newton_step)."""
        bad = self.factor(i)
        if bad == 0 and self.model.par[i].integrator_linear_solver == LinearSolver.STRUCTURED:
            # fresh factors have no block inverses yet (factor() resets them): substitution
            bordered_tridiagonal_resolve(self.state.mat, self.ws.rhs, self.state.pivots, i, self.n_elem, self.nq)
        return bad

    @ti.func
    def rhs_finite(self, i):
        """1 if the assembled right-hand side holds no NaN or Inf (a non-finite state gives one)."""
        ok = 1
        for r in range(self.ns):
            # ti.math.isnan, not v != v: Taichi's simplifier folds a self-comparison to False
            if ti.math.isnan(self.ws.rhs[i, r]) or ti.math.isinf(self.ws.rhs[i, r]):
                ok = 0
        return ok
