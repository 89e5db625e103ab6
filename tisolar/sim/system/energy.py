"""The energy ledger (``metrics.energy_balance``): the mechanical energy of an instance and the
work done on it by every non-conservative load, so that

    E(t) − E(0) − Σ W(t) → 0   as the step shrinks (the integrator's order),

E = kinetic + strain (with the thermal loads) + spring + latch stop + contact potentials, and
the W of :data:`tisolar.sim.dims.WORK_NAMES` but ``normal_work``: the clearance contact's
Lankarani–Nikravesh damping and friction (accumulated by :class:`tisolar.sim.system.joint.Joint`),
the latch's damping, the PD controller, the driving force, the tip load, and the thermal load,
whose free strains change in time at fixed configuration (its work is ∂U/∂t).

Each power is integrated by the trapezoidal rule over every accepted step; the thermal work
over a step is ½ Σ_e [U_e(q₀, L₁) − U_e(q₀, L₀) + U_e(q₁, L₁) − U_e(q₁, L₀)], exact in the loads
L (U is quadratic in them) and trapezoidal in the configuration. Both are second order, as the
integrator is, so the residual falls as h² where the loads are smooth (docs/validation.md).
"""
import taichi as ti

from ..dims import WORK_NAMES
from ..enums import JointKind
from ..kernels.ancf import GAUSS_W, GAUSS_XI, ancf_element_energy_tabulated, gauss_tables, hermite_values
from ..kernels.layout import node_base
from ..kernels.mechanisms import bistop_elastic
from ..kernels.worn import NO_START
from .part import Part

__all__ = ["EnergyLedger"]

_W = {name: k for k, name in enumerate(WORK_NAMES)}
_LEDGER_POWERS = ("latch_damping_work", "controller_work", "drive_work", "tip_load_work")


@ti.data_oriented
class EnergyLedger(Part):
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ("q", "v")
    STATE_WRITES = ("energy_start", "loads_prev", "power_prev", "work")

    def __init__(self, model, state, ws, *, thermal, joint, hinge, controller):
        super().__init__(model, state, ws)
        self.thermal, self.joint, self.hinge, self.controller = thermal, joint, hinge, controller
        self.n_elem = self.dims.elem_count

    # ------------------------------------------------------------ energies
    @ti.func
    def kinetic_and_momenta(self, i):
        """Kinetic energy [J], linear momentum P_x, P_y [N·s] and angular momentum L_z about the
        origin [N·m·s] of body and panel (5-point Gauss, exact for the cubic elements)."""
        p = self.model.par[i]
        q = ti.static(self.state.q)
        v = ti.static(self.state.v)
        kin = 0.5 * (p.body_mass * (v[i, 0] ** 2 + v[i, 1] ** 2) + p.body_inertia * v[i, 2] ** 2)
        px = p.body_mass * v[i, 0]
        py = p.body_mass * v[i, 1]
        lz = p.body_mass * (q[i, 0] * v[i, 1] - q[i, 1] * v[i, 0]) + p.body_inertia * v[i, 2]
        l = p.elem_length
        gx = ti.Vector(GAUSS_XI)
        gw = ti.Vector(GAUSS_W)
        for e in range(self.n_elem):
            base = node_base(e)
            for g in range(5):
                sh = hermite_values(gx[g], l)
                r = ti.Vector([0.0, 0.0])
                rd = ti.Vector([0.0, 0.0])
                for k in ti.static(range(4)):
                    r += sh[k] * ti.Vector([q[i, base + 2 * k], q[i, base + 2 * k + 1]])
                    rd += sh[k] * ti.Vector([v[i, base + 2 * k], v[i, base + 2 * k + 1]])
                w = gw[g] * l * p.rho_a
                kin += 0.5 * w * rd.dot(rd)
                px += w * rd[0]
                py += w * rd[1]
                lz += w * (r[0] * rd[1] - r[1] * rd[0])
        return kin, px, py, lz

    @ti.func
    def element_strain(self, qf: ti.template(), i, e, gw: ti.template(), d1: ti.template(), d2: ti.template(),
                       eps_t, kap_t):
        """Strain energy of element e of the configuration ``qf[i]`` under the free thermal
        strain ε_T and curvature κ_T [J]; gw, d1, d2: the panel's :func:`gauss_tables`."""
        p = self.model.par[i]
        base = node_base(e)
        ev = ti.Vector.zero(ti.f64, 8)
        for a in ti.static(range(8)):
            ev[a] = qf[i, base + a]
        return ancf_element_energy_tabulated(ev, gw, d1, d2, p.ea, p.ei, eps_t, kap_t)

    @ti.func
    def strain_energy(self, i):
        """Strain energy of the panel under the thermal loads in Workspace.elem_load [J]."""
        u = 0.0
        gw, d1, d2 = gauss_tables(self.model.par[i].elem_length)    # once per panel: equal elements
        for e in range(self.n_elem):
            u += self.element_strain(self.state.q, i, e, gw, d1, d2, self.ws.elem_load[i, e, 0],
                                     self.ws.elem_load[i, e, 1])
        return u

    @ti.func
    def mechanical_energy(self, i):
        """Kinetic + strain + spring + latch stop + contact potential [J]."""
        p = self.model.par[i]
        kin, _px, _py, _lz = self.kinetic_and_momenta(i)
        e = kin + self.strain_energy(i)
        phi, _g, _h, _v3 = self.hinge.angle(i)
        if p.spring_on == 1:
            e += 0.5 * p.spring_stiffness * (p.spring_preload_angle - phi) ** 2
        if p.latch_on == 1:
            _t, u = bistop_elastic(phi, p.latch_angle_lower, p.latch_angle_upper, p.latch_stiffness,
                                   p.latch_exponent)
            e += u
        if p.joint_kind == JointKind.CLEARANCE:
            x, xd = self.joint.local(i)
            _q, _fn, _ft, delta, _vt, _dd, _phi, _arm = self.joint.contact_force(i, x, xd, NO_START)
            if delta > 0.0:
                n = p.joint_contact_exponent
                e += p.contact_k * delta ** (n + 1.0) / (n + 1.0)
        return e

    # ------------------------------------------------------------ powers
    @ti.func
    def powers(self, i, t):
        """Power into the system [W] of the latch's damping, the controller, the drive and the
        tip load, in the order of ``_LEDGER_POWERS``."""
        p = self.model.par[i]
        v = ti.static(self.state.v)
        out = ti.Vector.zero(ti.f64, 4)
        if p.latch_on == 1:
            phi, g, _h, v3 = self.hinge.angle(i)
            phid = g.dot(v3)
            tl, _dl, _dld = self.hinge.latch(i, phi, phid)
            t_el, _u = bistop_elastic(phi, p.latch_angle_lower, p.latch_angle_upper, p.latch_stiffness,
                                      p.latch_exponent)
            out[0] = (tl - t_el) * phid
        fc = self.controller.force(i, t)
        out[1] = fc[0] * v[i, 0] + fc[1] * v[i, 1] + fc[2] * v[i, 2]
        out[2] = self.controller.drive(i, t) * v[i, 1]
        tip = node_base(self.n_elem)
        out[3] = p.tip_load_force_x * v[i, tip] + p.tip_load_force_y * v[i, tip + 1]
        return out

    # ------------------------------------------------------------ ledger
    @ti.func
    def start(self, i, t):
        """The ledger's start at the current state (after the consistent accelerations): E(0),
        the powers the first step's trapezoid starts from and the thermal loads at t."""
        if self.model.par[i].metrics_energy_balance == 1:
            self.thermal.element_loads(i, t)
            self.state.energy_start[i] = self.mechanical_energy(i)
            pw = self.powers(i, t)
            for k in ti.static(range(len(_LEDGER_POWERS))):
                self.state.power_prev[i, _W[_LEDGER_POWERS[k]]] = pw[k]
            for e in range(self.n_elem):
                for c in ti.static(range(2)):
                    self.state.loads_prev[i, e, c] = self.ws.elem_load[i, e, c]

    @ti.func
    def after_step(self, i, t, h):
        """An accepted step of size h ended at t (state q₁, Workspace.q0 = q₀, Workspace.elem_load
        = the loads at t): add each term's work over it."""
        if self.model.par[i].metrics_energy_balance == 1:
            pw = self.powers(i, t)
            for k in ti.static(range(len(_LEDGER_POWERS))):
                j = ti.static(_W[_LEDGER_POWERS[k]])
                self.state.work[i, j] = self.state.work[i, j] + (0.5 * (self.state.power_prev[i, j] + pw[k]) * h)
                self.state.power_prev[i, j] = pw[k]
            w_th = 0.0
            gw, d1, d2 = gauss_tables(self.model.par[i].elem_length)
            for e in range(self.n_elem):
                e0 = self.state.loads_prev[i, e, 0]
                k0 = self.state.loads_prev[i, e, 1]
                e1 = self.ws.elem_load[i, e, 0]
                k1 = self.ws.elem_load[i, e, 1]
                if e0 != e1 or k0 != k1:
                    w_th += 0.5 * (self.element_strain(self.ws.q0, i, e, gw, d1, d2, e1, k1)
                                   - self.element_strain(self.ws.q0, i, e, gw, d1, d2, e0, k0)
                                   + self.element_strain(self.state.q, i, e, gw, d1, d2, e1, k1)
                                   - self.element_strain(self.state.q, i, e, gw, d1, d2, e0, k0))
                self.state.loads_prev[i, e, 0] = e1
                self.state.loads_prev[i, e, 1] = k1
            jt = ti.static(_W["thermal_work"])
            self.state.work[i, jt] = self.state.work[i, jt] + w_th

    @ti.func
    def residual(self, i, energy):
        """E − E(0) − Σ W [J] for the mechanical energy ``energy`` of the current state."""
        r = energy - self.state.energy_start[i]
        for k in ti.static(range(1, len(WORK_NAMES))):    # every work but normal_work (∫F_N ds)
            r -= self.state.work[i, k]
        return r
