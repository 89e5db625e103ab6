"""The Newton system of one instance (eq 61 in generalized-α form): iteration matrix into
State.mat and right-hand side into Workspace.rhs, as a sequence of short steps — clear,
body inertia, panel, hinge mechanisms, controller and drive, tip load, joint rows, the
residual's sign, constraint right-hand sides, clamp."""
import taichi as ti

from ..enums import LinearSolver
from ..kernels.ancf import ancf_element_tabulated, ancf_forces_lanes, gauss_tables
from ..kernels.layout import node_base
from ..kernels.linalg import ROOT_SIZE, root_index
from .part import Part

__all__ = ["Assembly"]


@ti.data_oriented
class Assembly(Part):
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ("acc", "q")
    STATE_WRITES = ("jac_h", "mat")

    def __init__(self, model, state, ws, *, joint, hinge, controller):
        super().__init__(model, state, ws)
        self.joint, self.hinge, self.controller = joint, hinge, controller
        d = self.dims
        self.n_elem, self.nq, self.ns = d.elem_count, d.q_count, d.system_size

    @ti.func
    def zero_matrix(self, i, dense):
        """Clear mat[i]: all of it for the dense LU, only the bordered block-tridiagonal
        structure for the structured solve (which reads nothing else): the structure is a
        quarter of the 42×42 entries, and clearing the rest every iteration was a third of
        the assembly time."""
        mat = ti.static(self.state.mat)
        if dense == 1:
            for r in range(self.ns):
                for c in range(self.ns):
                    mat[i, r, c] = 0.0
        else:
            for r in range(ROOT_SIZE):
                for c in range(ROOT_SIZE):
                    mat[i, root_index(r, self.nq), root_index(c, self.nq)] = 0.0
            for k in range(1, self.n_elem + 1):
                r0 = node_base(k)
                for r in ti.static(range(4)):
                    for c in ti.static(range(4)):
                        mat[i, r0 + r, r0 + c] = 0.0
                        mat[i, r0 + r, r0 - 4 + c] = 0.0
                        mat[i, r0 - 4 + c, r0 + r] = 0.0

    @ti.func
    def body_inertia(self, i, cm, s, with_matrix):
        """diag(m, m, J) q̈ of the rigid body."""
        p = self.model.par[i]
        for j in ti.static(range(3)):
            mj = p.body_mass if j < 2 else p.body_inertia
            if with_matrix == 1:
                self.state.mat[i, j, j] = self.state.mat[i, j, j] + cm * mj
            self.ws.rhs[i, j] = self.ws.rhs[i, j] + (s * mj * self.state.acc[i, j])

    @ti.func
    def element_mass(self, rl, l, k, m):
        """An element's consistent mass between shape coefficients k and m of one direction,
        ρA l P[k, m] · scale_k · scale_m with scale = (1, l, 1, l) (the slope coefficients carry
        l; kernels/ancf.element_mass_pattern) [kg, kg·m, kg·m²]; rl = ρA l [kg]."""
        return rl * self.model.mass_pattern[k, m] * (1.0 if k % 2 == 0 else l) * (1.0 if m % 2 == 0 else l)

    @ti.func
    def panel_residual(self, i, s, load_factor):
        """:meth:`panel` without the matrix (a reused-matrix Newton iteration) with the
        elements as the lanes of vectors: their forces (kernels/ancf.py, ancf_forces_lanes)
        and consistent mass times q̈ for all elements at once, then added to the rows element
        by element in :meth:`panel`'s order, so the right-hand side is the same bit for bit."""
        p = self.model.par[i]
        l = p.elem_length
        ne = ti.static(self.n_elem)
        gw, d1, d2 = gauss_tables(l)
        xs = ti.Matrix([[self.state.q[i, node_base(c) + a] for c in range(ne)] for a in range(8)])
        ac = ti.Matrix([[self.state.acc[i, node_base(c) + a] for c in range(ne)] for a in range(8)])
        et = ti.Vector([load_factor * self.ws.elem_load[i, c, 0] for c in range(ne)])
        kt = ti.Vector([load_factor * self.ws.elem_load[i, c, 1] for c in range(ne)])
        f = ancf_forces_lanes(xs, gw, d1, d2, p.ea, p.ei, et, kt)
        rl = p.rho_a * l
        r = ti.Matrix.zero(ti.f64, 8, ne)
        for a in ti.static(range(8)):
            k, d = ti.static(a // 2, a % 2)
            r_a = s * f[a, :]
            for m in ti.static(range(4)):
                r_a += s * self.element_mass(rl, l, k, m) * ac[2 * m + d, :]
            r[a, :] = r_a
        for c in ti.static(range(ne)):
            base = node_base(c)
            for a in ti.static(range(8)):
                self.ws.rhs[i, base + a] = self.ws.rhs[i, base + a] + r[a, c]

    @ti.func
    def panel(self, i, cm, ck, s, load_factor, with_matrix):
        """Consistent mass and elastic + thermal forces of the ANCF elements, element by
        element in a fixed order (the thermal loads are Workspace.elem_load). The sums into
        the fields are written x = x + v: ``x += v`` on a field is an atomic add, which costs
        and keeps LLVM from vectorising (benchmarks/lanes.py). The engine calls it with the
        matrix; without it (``with_matrix = 0``) it is the reference that
        :meth:`panel_residual`, the engine's residual path, is tested against."""
        p = self.model.par[i]
        l = p.elem_length
        gw, d1, d2 = gauss_tables(l)      # once per panel: the elements are of equal length
        for e in range(self.n_elem):
            eps_t = load_factor * self.ws.elem_load[i, e, 0]
            kap_t = load_factor * self.ws.elem_load[i, e, 1]
            base = node_base(e)
            ev = ti.Vector.zero(ti.f64, 8)
            acc = ti.Vector.zero(ti.f64, 8)
            for a in ti.static(range(8)):
                ev[a] = self.state.q[i, base + a]
                acc[a] = self.state.acc[i, base + a]
            _, fel, kel = ancf_element_tabulated(ev, gw, d1, d2, p.ea, p.ei, eps_t, kap_t, with_matrix)
            # runtime loops over the 8×8 block (unrolling them keeps it in registers but
            # more than doubles the compile time of every kernel that assembles)
            rl = p.rho_a * l
            for a in range(8):
                k = a // 2
                d = a % 2
                r_a = s * fel[a]
                for b in range(8):
                    mkm = 0.0
                    if b % 2 == d:
                        mkm = self.element_mass(rl, l, k, b // 2)
                        r_a += s * mkm * acc[b]
                    if with_matrix == 1:
                        m_ab = self.state.mat[i, base + a, base + b]
                        self.state.mat[i, base + a, base + b] = m_ab + (ck * kel[a, b] + cm * mkm)
                self.ws.rhs[i, base + a] = self.ws.rhs[i, base + a] + r_a

    @ti.func
    def tip_load(self, i, s, load_factor):
        p = self.model.par[i]
        tip = node_base(self.n_elem)
        self.ws.rhs[i, tip] = self.ws.rhs[i, tip] - (s * load_factor * p.tip_load_force_x)
        self.ws.rhs[i, tip + 1] = self.ws.rhs[i, tip + 1] - (s * load_factor * p.tip_load_force_y)

    @ti.func
    def clamp_body(self, i, with_matrix):
        """A clamped body: its rows and columns become identity with zero right-hand side."""
        if self.model.par[i].body_fixed == 1:
            for j in ti.static(range(3)):
                if with_matrix == 1:
                    for r in range(self.ns):
                        self.state.mat[i, j, r] = 0.0
                        self.state.mat[i, r, j] = 0.0
                    self.state.mat[i, j, j] = 1.0
                self.ws.rhs[i, j] = 0.0

    @ti.func
    def assemble(self, i, t, cm, cc, ck, s, load_factor, mode, with_matrix=1):
        """Iteration matrix and right-hand side of instance i.

        Args:
            t: time of the equilibrium [s].
            fac: the :class:`~tisolar.sim.system.values.StepFactors` (cm, cc, ck on M, C and K; s,
                the scale of the dynamic residual rows; load, the factor on the tip and thermal loads).
            mode: MODE_STEP (rhs = −residual, constraint rhs = −Φ) or MODE_INIT.
            with_matrix: 0 assembles the right-hand side only and leaves mat[i] (a stored
                factorisation, see GeneralizedAlpha.newton_step) untouched.
        """
        p = self.model.par[i]
        for r in range(self.ns):
            self.ws.rhs[i, r] = 0.0
        if with_matrix == 1:
            self.zero_matrix(i, p.integrator_linear_solver == LinearSolver.DENSE)
            self.state.jac_h[i] = 0.0     # mat[i] no longer holds a factorisation
        self.body_inertia(i, cm, s, with_matrix)
        if with_matrix == 1:
            self.panel(i, cm, ck, s, load_factor, with_matrix)
        else:
            self.panel_residual(i, s, load_factor)
        self.hinge.assemble(i, cc, ck, s, with_matrix)
        self.controller.assemble(i, t, cc, ck, s, with_matrix)
        self.tip_load(i, s, load_factor)
        self.joint.assemble_rows(i, cc, ck, s, with_matrix)
        for r in range(self.nq):
            self.ws.rhs[i, r] = -self.ws.rhs[i, r]
        self.joint.constraint_rhs(i, mode)
        self.clamp_body(i, with_matrix)
