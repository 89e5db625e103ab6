"""Generalized-α (index 3) for a batch: one thread per instance, each with its own t and dt.

Scheme (Arnold & Brüls 2007, Chung & Hulbert 1993 parameters from ρ∞):

    q₊ = q + h v + h²(½ − β) a + h² β a₊,   v₊ = v + h(1 − γ) a + h γ a₊,
    (1 − α_m) a₊ + α_m a = (1 − α_f) q̈₊ + α_f q̈,
    M q̈₊ + Φ_qᵀ λ₊ + f_int(q₊) − Q(q₊, v₊, t₊) = 0,   Φ(q₊) = 0.

Newton unknowns are Δq and the scaled multipliers λ̃ = h²β λ; the dynamic rows are scaled
by h²β so the iteration matrix

    [ M (1−α_m)/(1−α_f) + hγ C + h²β (K + (Φ_qᵀλ)_q)   Φ_qᵀ ]
    [ Φ_q                                             0    ]

is O(1) in both blocks (Bottasso, Bauchau & Cardona 2007). It is solved inside the
instance's thread by its structure (the panel's block-tridiagonal part condensed onto the
root block, kernels/linalg.py), or by dense LU with partial pivoting as the reference, and
its factors are reused across iterations and steps while Newton contracts (newton_step). A step whose Newton loop fails is retried
with h/2; below ``dt_min`` the instance is marked FAILED with a reason and the batch goes on.
"""

import numpy as np
import taichi as ti

from .dims import Dims
from .kernels.ancf import (GAUSS_W, GAUSS_XI, ancf_element, ancf_element_energy, hermite_d1,
                           hermite_values)
from .kernels.linalg import (ROOT_SIZE, bordered_tridiagonal_factor, bordered_tridiagonal_resolve,
                             lu_solve_inplace, root_index)
from .kernels.contact import contact_force_local, contact_kinematics
from .kernels.thermal import STEFAN_BOLTZMANN, solar_flux, thomas_solve_inplace
from .kernels.wear import archard_increment
from .kernels.mechanisms import (bistop_torque, deploy_angle, drive_force, rigid_maneuver,
                                 spring_torque)
from .enums import FailReason, JointKind, LinearSolver, PenumbraShape, ReferenceKind, Status, ThermalMode
from .model import Model
from .state import State
from .workspace import Workspace

__all__ = ["GeneralizedAlpha", "MODE_STEP", "MODE_INIT"]

MODE_STEP = 0   # dynamic / static Newton rows: rhs = −residual
MODE_INIT = 1   # consistent initial accelerations: unknowns (q̈, λ)

_SPREAD = 512    # virtual loop indices per instance (see _advance)
_GROW_AFTER = 8  # consecutive accepted steps before a reduced dt is doubled again
_REUSE_CONTRACTION = 0.1   # slowest accepted contraction of a reused iteration matrix


@ti.data_oriented
class GeneralizedAlpha:
    """Integrator over a :class:`Model`, advancing a :class:`State` with a :class:`Workspace`."""

    def __init__(self, model: Model, state: State, workspace: Workspace):
        self.model, self.state, self.ws = model, state, workspace
        d: Dims = model.dims
        self.n_elem, self.nq, self.ns = d.elem_count, d.q_count, d.system_size
        self.n_inst = d.instance_count
        self.streak = ti.field(ti.i32, shape=d.instance_count)
        self._inv = ti.field(ti.f64, shape=(d.instance_count, 5))
        # Taichi kernels cannot alias fields to locals: bind them as attributes.
        for name, f in list(state._fields.items()):
            setattr(self, name, f)
        self.n_tn = d.thermal_node_count
        self.n_bins = d.wear_bin_count
        for name in ("mat", "rhs", "pivots", "jac_h", "q0", "v0", "acc0", "agen0", "lam0", "out", "temp0", "elem_load",
                     "tri_a", "tri_b", "tri_c", "tri_d", "tri_x"):
            setattr(self, name, getattr(workspace, name))

    # ------------------------------------------------------------------ loads
    @ti.func
    def column_element(self, i, j):
        """Thermal element j of a column (bottom → top): thickness [m], ρc [J/(m³·K)],
        conductivity [W/(m·K)] and E·α·b [N/K] of its layer."""
        p = self.model.par[i]
        nf = self.model.dims.thermal_face_elements
        nc = self.model.dims.thermal_core_elements
        h = p.panel_face_thickness / nf
        rhoc = p.face_rhoc
        k = p.panel_face_conductivity
        eab = p.face_eab
        if j >= nf and j < nf + nc:
            h = p.panel_core_thickness / nc
            rhoc = p.core_rhoc
            k = p.panel_core_conductivity
            eab = p.core_eab
        return h, rhoc, k, eab

    @ti.func
    def refresh_element_loads(self, i, t):
        """Free thermal strain ε_T and curvature κ_T of every element at time t.

        prescribed: the κ_ss (1 − e^{−(t−t_sun)/τ}) history; fem: layer-wise resultants of
        the column's piecewise-linear profile, N_T = ∫Eα(T − T_0) dA, M_T = ∫Eα(T − T_0) y dA,
        ε_T = N_T/EA and κ_T = −M_T/EI (a hotter upper face bends the panel clockwise).
        """
        p = self.model.par[i]
        for e in range(self.n_elem):
            eps_t = 0.0
            kap_t = 0.0
            if p.thermal_load == ThermalMode.PRESCRIBED and t > p.thermal_sunrise_time:
                f = 1.0 - ti.exp(-(t - p.thermal_sunrise_time) / p.thermal_time_constant)
                eps_t = p.thermal_axial_strain_steady * f
                kap_t = p.kappa_ss * f
            elif p.thermal_load == ThermalMode.FEM:
                n_t = 0.0
                m_t = 0.0
                y = -0.5 * (2.0 * p.panel_face_thickness + p.panel_core_thickness)
                for j in range(self.n_tn - 1):
                    h, _, _, eab = self.column_element(i, j)
                    ta = self.temp[i, e, j] - p.thermal_initial_temperature
                    tb = self.temp[i, e, j + 1] - p.thermal_initial_temperature
                    n_t += eab * h * 0.5 * (ta + tb)
                    m_t += eab * h * (ta * (2.0 * y + (y + h)) + tb * (y + 2.0 * (y + h))) / 6.0
                    y += h
                eps_t = n_t / p.ea
                kap_t = -m_t / p.ei
            self.elem_load[i, e, 0] = eps_t
            self.elem_load[i, e, 1] = kap_t

    @ti.func
    def column_residual(self, i, e, dt, q_abs0, q_abs1):
        """θ-method residual and Jacobian of column e at iterate tri_x into tri_a/b/c/d (rhs = −R)."""
        p = self.model.par[i]
        nt = self.n_tn
        th = p.thermal_theta
        sig = STEFAN_BOLTZMANN
        for k in range(nt):
            self.tri_a[i, k] = 0.0
            self.tri_b[i, k] = 0.0
            self.tri_c[i, k] = 0.0
            self.tri_d[i, k] = 0.0
        for j in range(nt - 1):
            h, rhoc, kc, _ = self.column_element(i, j)
            cap = 0.5 * rhoc * h / dt          # lumped capacitance, eq (45)
            g = kc / h                         # conductance, eq (45)
            x0 = self.tri_x[i, j]
            x1 = self.tri_x[i, j + 1]
            o0 = self.temp0[i, e, j]
            o1 = self.temp0[i, e, j + 1]
            self.tri_d[i, j] -= cap * (x0 - o0) + g * (th * (x0 - x1) + (1.0 - th) * (o0 - o1))
            self.tri_d[i, j + 1] -= cap * (x1 - o1) + g * (th * (x1 - x0) + (1.0 - th) * (o1 - o0))
            self.tri_b[i, j] += cap + th * g
            self.tri_b[i, j + 1] += cap + th * g
            self.tri_c[i, j] -= th * g
            self.tri_a[i, j + 1] -= th * g
        # radiation to space (0 K) from both faces, absorbed sun on the upper face
        xb = self.tri_x[i, 0]
        ob = self.temp0[i, e, 0]
        xt = self.tri_x[i, nt - 1]
        ot = self.temp0[i, e, nt - 1]
        self.tri_d[i, 0] -= th * p.panel_emissivity_low * sig * xb ** 4 + (1.0 - th) * p.panel_emissivity_low * sig * ob ** 4
        self.tri_b[i, 0] += th * 4.0 * p.panel_emissivity_low * sig * xb ** 3
        self.tri_d[i, nt - 1] -= th * (p.panel_emissivity_up * sig * xt ** 4 - q_abs1) \
            + (1.0 - th) * (p.panel_emissivity_up * sig * ot ** 4 - q_abs0)
        self.tri_b[i, nt - 1] += th * 4.0 * p.panel_emissivity_up * sig * xt ** 3

    @ti.func
    def advance_columns(self, i, t0, dt):
        """Advance every column of instance i from t0 to t0 + dt (temp0 holds the start).

        The incidence cos θ_s = max(0, n·u_sun) uses the element's mid-point normal of the
        deformed panel at the start of the step (staggered coupling, docs/thermal.md).
        Newton on the T⁴ terms with a tridiagonal solve per iteration.
        """
        p = self.model.par[i]
        nt = self.n_tn
        s0 = solar_flux(t0, p.thermal_solar_flux, p.thermal_sunrise_time, p.thermal_penumbra_duration, p.thermal_penumbra_shape == PenumbraShape.SMOOTH)
        s1 = solar_flux(t0 + dt, p.thermal_solar_flux, p.thermal_sunrise_time, p.thermal_penumbra_duration, p.thermal_penumbra_shape == PenumbraShape.SMOOTH)
        n1 = hermite_d1(0.5, p.elem_length)
        for e in range(self.n_elem):
            base = 3 + 4 * e
            rp = ti.Vector([0.0, 0.0])
            for k in ti.static(range(4)):
                rp += n1[k] * ti.Vector([self.q[i, base + 2 * k], self.q[i, base + 2 * k + 1]])
            rn = rp.norm()
            cosv = ti.max(0.0, (-rp[1] * p.sun_ux + rp[0] * p.sun_uy) / rn)
            for k in range(nt):
                self.tri_x[i, k] = self.temp0[i, e, k]
            it = 0
            while it < 20:
                self.column_residual(i, e, dt, p.panel_absorptivity * s0 * cosv, p.panel_absorptivity * s1 * cosv)
                thomas_solve_inplace(self.tri_a, self.tri_b, self.tri_c, self.tri_d, i, nt)
                dmax = 0.0
                for k in range(nt):
                    self.tri_x[i, k] += self.tri_d[i, k]
                    dmax = ti.max(dmax, ti.abs(self.tri_d[i, k]))
                it += 1
                if dmax < 1e-10:
                    it = 20
            for k in range(nt):
                self.temp[i, e, k] = self.tri_x[i, k]

    @ti.func
    def body_reference(self, i, t):
        """Controller reference (x, y, θ) and rates: the rigid manoeuvre under F_M."""
        p = self.model.par[i]
        yr = 0.0
        vr = 0.0
        if p.controller_reference == ReferenceKind.MANEUVER and p.drive_enabled == 1:
            yr, vr = rigid_maneuver(t, p.drive_force_amplitude, p.drive_ramp_time, p.drive_hold_end, p.total_mass)
        return ti.Vector([0.0, yr, 0.0]), ti.Vector([0.0, vr, 0.0])

    # ---------------------------------------------------------- clearance joint
    @ti.func
    def joint_local(self, i):
        """The 7 joint coordinates (x_b, y_b, θ, x_0, y_0, s_x, s_y) and their rates."""
        x = ti.Vector.zero(ti.f64, 7)
        xd = ti.Vector.zero(ti.f64, 7)
        for a in ti.static(range(7)):
            x[a] = self.q[i, a]
            xd[a] = self.v[i, a]
        return x, xd

    @ti.func
    def hinge_offset_body(self, i, k):
        """Position of node coordinate pair (k, k+1) relative to the hinge point, body frame:
        R(θ)ᵀ(r_k − r_b) − h [m]."""
        p = self.model.par[i]
        c = ti.cos(self.q[i, 2])
        sn = ti.sin(self.q[i, 2])
        dx = self.q[i, k] - self.q[i, 0]
        dy = self.q[i, k + 1] - self.q[i, 1]
        return ti.Vector([c * dx + sn * dy - p.body_hinge_x, -sn * dx + c * dy - p.body_hinge_y])

    @ti.func
    def joint_force(self, i, x, xd):
        """Contact generalized force on the joint coordinates and (F_N, F_T, δ, v_t, δ̇).

        δ̇⁻ of eq (55) is the value captured at the onset of the current contact; while no
        contact is recorded at the start of the step it is the current δ̇ itself (so the
        onset step uses the factor 1 + 3(1 − c_e²)/4), floored at ``min_impact_velocity``.
        """
        p = self.model.par[i]
        _, dist, _, dd, _ = contact_kinematics(x, xd, p.body_hinge_x, p.body_hinge_y, p.joint_sleeve_radius, p.joint_pin_radius)
        v0 = self.contact_vel0[i]
        if self.contact_on[i] == 0:
            v0 = ti.max(dd, p.joint_min_impact_velocity)
        qf, fn, ft, delta, vt = contact_force_local(
            x, xd, p.body_hinge_x, p.body_hinge_y, p.joint_sleeve_radius, p.joint_pin_radius, p.joint_clearance, p.contact_k,
            p.joint_contact_exponent, p.joint_restitution, v0, p.joint_friction_coefficient, p.joint_friction_v0, p.joint_friction_v1)
        return qf, fn, ft, delta, vt, dd

    @ti.func
    def assemble_joint_contact(self, i, cc, ck, s, with_matrix):
        """Contact forces into the residual; their tangents by central differences.

        The force touches 7 coordinates and 7 rates, so its Jacobians are 7×7 blocks,
        differentiated numerically (28 evaluations of a ~100-flop function): a validated
        approximation (tests/kernels: ≤ 1e-5 of the block's norm) instead of hand-derived
        tangents of the LN law, the friction regularisation and the contact kinematics.
        """
        x, xd = self.joint_local(i)
        qf, _, _, _, _, _ = self.joint_force(i, x, xd)
        for a in ti.static(range(7)):
            self.rhs[i, a] -= s * qf[a]
        if with_matrix == 1:
            for b in range(7):
                dq = self.joint_force_derivative(i, x, xd, b, 0)
                dv = self.joint_force_derivative(i, x, xd, b, 1)
                for a in ti.static(range(7)):
                    self.mat[i, a, b] += -ck * dq[a] - cc * dv[a]

    @ti.func
    def joint_force_derivative(self, i, x, xd, b, wrt_rate):
        """Central difference of the joint force along coordinate b (or its rate), step 1e-9·max(1, |·|)."""
        xp = x
        xm = x
        vp = xd
        vm = xd
        h = 0.0
        if wrt_rate == 0:
            h = 1e-9 * ti.max(1.0, ti.abs(x[b]))
            xp[b] += h
            xm[b] -= h
        else:
            h = 1e-9 * ti.max(1.0, ti.abs(xd[b]))
            vp[b] += h
            vm[b] -= h
        qp, _, _, _, _, _ = self.joint_force(i, xp, vp)
        qm, _, _, _, _, _ = self.joint_force(i, xm, vm)
        return (qp - qm) / (2.0 * h)

    @ti.func
    def pin_relative_accel(self, qf: ti.template(), vf: ti.template(), af: ti.template(), i, p):
        """d̈ of the eccentricity d = r_j − r_i from coordinates, rates and accelerations."""
        th = qf[i, 2]
        w = vf[i, 2]
        c = ti.cos(th)
        sn = ti.sin(th)
        rhx = c * p.body_hinge_x - sn * p.body_hinge_y
        rhy = sn * p.body_hinge_x + c * p.body_hinge_y
        ax = af[i, 3] - af[i, 0] + rhy * af[i, 2] + rhx * w * w
        ay = af[i, 4] - af[i, 1] - rhx * af[i, 2] + rhy * w * w
        return ti.Vector([ax, ay])

    @ti.func
    def joint_after_step(self, i, h):
        """Contact memory, impacts, slip and Archard wear after an accepted step."""
        p = self.model.par[i]
        x, xd = self.joint_local(i)
        _, fn, _, delta, vt, dd = self.joint_force(i, x, xd)
        if delta > 0.0:
            if self.contact_on[i] == 0:
                self.contact_on[i] = 1
                self.contact_vel0[i] = ti.max(dd, p.joint_min_impact_velocity)
                self.impact_count[i] += 1
            slip = ti.abs(vt) * h
            self.slip_total[i] += slip
            if fn > 0.0 and slip > 0.0:
                off = self.hinge_offset_body(i, 3)          # pin centre, sleeve frame
                ang = ti.atan2(off[1], off[0])
                archard_increment(self.wear, i, self.n_bins, ang, fn, slip, p.wear_k, p.joint_sleeve_radius,
                                  p.joint_pin_radius, p.wear_hinge_length, p.e_star)
        else:
            self.contact_on[i] = 0

    # --------------------------------------------------------------- assembly
    @ti.func
    def zero_matrix(self, i, dense):
        """Clear mat[i]: all of it for the dense LU, only the bordered block-tridiagonal
        structure for the structured solve (which reads nothing else): the structure is a
        quarter of the 42×42 entries, and clearing the rest every iteration was a third of
        the assembly time."""
        if dense == 1:
            for r in range(self.ns):
                for c in range(self.ns):
                    self.mat[i, r, c] = 0.0
        else:
            for r in range(ROOT_SIZE):
                for c in range(ROOT_SIZE):
                    self.mat[i, root_index(r, self.nq), root_index(c, self.nq)] = 0.0
            for k in range(1, self.n_elem + 1):
                r0 = 3 + 4 * k
                for r in ti.static(range(4)):
                    for c in ti.static(range(4)):
                        self.mat[i, r0 + r, r0 + c] = 0.0
                        self.mat[i, r0 + r, r0 - 4 + c] = 0.0
                        self.mat[i, r0 - 4 + c, r0 + r] = 0.0

    @ti.func
    def assemble(self, i, t, cm, cc, ck, s, load_factor, mode, with_matrix=1):
        """Iteration matrix and right-hand side of instance i into the workspace.

        Args:
            t: time of the equilibrium [s].
            cm, cc, ck: factors on M, C = −∂Q/∂v and K = ∂(f_int − Q + Φ_qᵀλ)/∂q.
            s: scale of the dynamic residual rows (h²β; 1 for statics and MODE_INIT).
            load_factor: factor on the tip load and thermal loads (static load stepping).
            mode: MODE_STEP (rhs = −residual, constraint rhs = −Φ) or MODE_INIT.
            with_matrix: 0 assembles the right-hand side only and leaves mat[i] (a stored
                factorisation, see newton_step) untouched.
        """
        p = self.model.par[i]
        nq = self.nq
        for r in range(self.ns):
            self.rhs[i, r] = 0.0
        if with_matrix == 1:
            self.zero_matrix(i, p.integrator_linear_solver == LinearSolver.DENSE)
            self.jac_h[i] = 0.0     # mat[i] no longer holds a factorisation
        # body inertia, diag(m, m, J)
        for j in ti.static(range(3)):
            mj = p.body_mass if j < 2 else p.body_inertia
            if with_matrix == 1:
                self.mat[i, j, j] += cm * mj
            self.rhs[i, j] += s * mj * self.acc[i, j]
        # panel: consistent mass and elastic forces, element by element in fixed order
        l = p.elem_length
        for e in range(self.n_elem):
            eps_t = load_factor * self.elem_load[i, e, 0]
            kap_t = load_factor * self.elem_load[i, e, 1]
            base = 3 + 4 * e
            ev = ti.Vector.zero(ti.f64, 8)
            acc = ti.Vector.zero(ti.f64, 8)
            for a in ti.static(range(8)):
                ev[a] = self.q[i, base + a]
                acc[a] = self.acc[i, base + a]
            _, fel, kel = ancf_element(ev, l, p.ea, p.ei, eps_t, kap_t, with_matrix)
            # runtime loops over the 8×8 block (unrolling them keeps it in registers but
            # more than doubles the compile time of every kernel that assembles)
            rl = p.rho_a * l
            for a in range(8):
                k = a // 2
                d = a % 2
                sk = 1.0 if k % 2 == 0 else l
                r_a = s * fel[a]
                for b in range(8):
                    mkm = 0.0
                    if b % 2 == d:
                        m = b // 2
                        mkm = rl * self.model.mass_pattern[k, m] * sk * (1.0 if m % 2 == 0 else l)
                        r_a += s * mkm * acc[b]
                    if with_matrix == 1:
                        self.mat[i, base + a, base + b] += ck * kel[a, b] + cm * mkm
                self.rhs[i, base + a] += r_a
        # hinge mechanisms act on the deployment angle φ(θ, s_x, s_y)
        if p.spring_on == 1 or p.latch_on == 1:
            idx = ti.Vector([2, 5, 6])
            phi, g, hphi = deploy_angle(self.q[i, 2], self.q[i, 5], self.q[i, 6])
            v3 = ti.Vector([self.v[i, 2], self.v[i, 5], self.v[i, 6]])
            phid = g.dot(v3)
            hv = hphi @ v3
            torque = 0.0
            t_phi = 0.0
            t_phid = 0.0
            if p.spring_on == 1:
                ts, dts = spring_torque(phi, p.spring_stiffness, p.spring_preload_angle)
                torque += ts
                t_phi += dts
            if p.latch_on == 1:
                tl, dl, dld = bistop_torque(phi, phid, p.latch_angle_lower, p.latch_angle_upper, p.latch_stiffness,
                                            p.latch_exponent, p.latch_damping, p.latch_damping_depth)
                torque += tl
                t_phi += dl
                t_phid += dld
            for a in ti.static(range(3)):
                self.rhs[i, idx[a]] -= s * torque * g[a]
                if with_matrix == 1:
                    for b in ti.static(range(3)):
                        self.mat[i, idx[a], idx[b]] += -ck * (t_phi * g[a] * g[b] + torque * hphi[a, b]
                                                         + t_phid * g[a] * hv[b]) \
                                                  - cc * t_phid * g[a] * g[b]
        # PD controller, eq (5), and driving force, eq (62), on the body
        if p.controller_enabled == 1:
            ref, ref_v = self.body_reference(i, t)
            for j in ti.static(range(3)):
                on = p.controller_control_x if j == 0 else (p.controller_control_y if j == 1 else p.controller_control_theta)
                if on == 1:
                    fj = p.controller_kp * (ref[j] - self.q[i, j]) + p.controller_kd * (ref_v[j] - self.v[i, j])
                    self.rhs[i, j] -= s * fj
                    if with_matrix == 1:
                        self.mat[i, j, j] += ck * p.controller_kp + cc * p.controller_kd
        if p.drive_enabled == 1:
            self.rhs[i, 1] -= s * drive_force(t, p.drive_force_amplitude, p.drive_ramp_time, p.drive_hold_end)
        tip = 3 + 4 * self.n_elem
        self.rhs[i, tip] -= s * load_factor * p.tip_load_force_x
        self.rhs[i, tip + 1] -= s * load_factor * p.tip_load_force_y
        # joint constraints (rows nq, nq+1: revolute; nq+2: root slope for a fixed joint)
        th = self.q[i, 2]
        c = ti.cos(th)
        sn = ti.sin(th)
        hx = p.body_hinge_x
        hy = p.body_hinge_y
        rhx = c * hx - sn * hy   # R(θ) h
        rhy = sn * hx + c * hy
        phi0 = self.q[i, 3] - self.q[i, 0] - rhx
        phi1 = self.q[i, 4] - self.q[i, 1] - rhy
        jac_th = ti.Vector([rhy, -rhx])  # ∂Φ/∂θ = −R′h
        pin_rows = 1
        if p.joint_kind == JointKind.CLEARANCE:
            pin_rows = 0
            self.assemble_joint_contact(i, cc, ck, s, with_matrix)
        if pin_rows == 1:
            for k in ti.static(range(2)):
                row = nq + k
                if with_matrix == 1:
                    self.mat[i, row, 3 + k] = 1.0
                    self.mat[i, 3 + k, row] = 1.0
                    self.mat[i, row, k] = -1.0
                    self.mat[i, k, row] = -1.0
                    self.mat[i, row, 2] = jac_th[k]
                    self.mat[i, 2, row] = jac_th[k]
                self.rhs[i, 3 + k] += s * self.lam[i, k]
                self.rhs[i, k] -= s * self.lam[i, k]
                self.rhs[i, 2] += s * self.lam[i, k] * jac_th[k]
            if with_matrix == 1:
                self.mat[i, 2, 2] += ck * (self.lam[i, 0] * rhx + self.lam[i, 1] * rhy)   # (Φ_qᵀλ)_θθ, Φ_θθ = R h
        else:
            for k in ti.static(range(2)):   # clearance: the pin rows are unused identity rows
                if with_matrix == 1:
                    self.mat[i, nq + k, nq + k] = 1.0
                self.rhs[i, nq + k] = s * self.lam[i, k]
        cons = ti.Vector([phi0, phi1, 0.0])
        if p.joint_kind == JointKind.FIXED:
            sx = self.q[i, 5]
            sy = self.q[i, 6]
            row = nq + 2
            cons[2] = -sn * sx + c * sy
            jx = -sn
            jy = c
            jt = -c * sx - sn * sy
            self.rhs[i, 5] += s * self.lam[i, 2] * jx
            self.rhs[i, 6] += s * self.lam[i, 2] * jy
            self.rhs[i, 2] += s * self.lam[i, 2] * jt
            if with_matrix == 1:
                self.mat[i, row, 5] = jx
                self.mat[i, 5, row] = jx
                self.mat[i, row, 6] = jy
                self.mat[i, 6, row] = jy
                self.mat[i, row, 2] = jt
                self.mat[i, 2, row] = jt
                l2 = ck * self.lam[i, 2]
                self.mat[i, 2, 2] += l2 * (sn * sx - c * sy)
                self.mat[i, 2, 5] += -l2 * c
                self.mat[i, 5, 2] += -l2 * c
                self.mat[i, 2, 6] += -l2 * sn
                self.mat[i, 6, 2] += -l2 * sn
        else:
            if with_matrix == 1:
                self.mat[i, nq + 2, nq + 2] = 1.0
            self.rhs[i, nq + 2] = s * self.lam[i, 2]   # drives the unused multiplier to zero
        # right-hand sides
        for r in range(nq):
            self.rhs[i, r] = -self.rhs[i, r]
        if mode == MODE_INIT:
            w = self.v[i, 2]
            self.rhs[i, nq] = -rhx * w * w * pin_rows          # Φ_q q̈ = −(Φ_q q̇)_q q̇
            self.rhs[i, nq + 1] = -rhy * w * w * pin_rows
            if p.joint_kind == JointKind.FIXED:
                sdx = self.v[i, 5]
                sdy = self.v[i, 6]
                self.rhs[i, nq + 2] = -(2.0 * w * (-c * sdx - sn * sdy)
                                   - w * w * (-sn * self.q[i, 5] + c * self.q[i, 6]))
            else:
                self.rhs[i, nq + 2] = 0.0
        else:
            for k in ti.static(range(3)):
                if (k < 2 and pin_rows == 1) or (k == 2 and p.joint_kind == JointKind.FIXED):
                    self.rhs[i, nq + k] = -cons[k]
                else:
                    self.rhs[i, nq + k] = -self.rhs[i, nq + k]
        # a clamped body: its rows and columns become identity with zero right-hand side
        if p.body_fixed == 1:
            for j in ti.static(range(3)):
                if with_matrix == 1:
                    for r in range(self.ns):
                        self.mat[i, j, r] = 0.0
                        self.mat[i, r, j] = 0.0
                    self.mat[i, j, j] = 1.0
                self.rhs[i, j] = 0.0

    # ------------------------------------------------------------- kernels
    @ti.kernel
    def _initialize(self, n_active: ti.i32):
        """Reference configuration, initial velocities, counters and metrics reset."""
        for i in range(n_active):
            p = self.model.par[i]
            for j in range(self.nq):
                self.q[i, j] = 0.0
                self.v[i, j] = 0.0
                self.acc[i, j] = 0.0
            for k in ti.static(range(3)):
                self.lam[i, k] = 0.0
            w = p.body_angular_velocity
            self.v[i, 0] = p.body_velocity_x
            self.v[i, 1] = p.body_velocity_y
            self.v[i, 2] = w
            for k in range(self.n_elem + 1):
                b = 3 + 4 * k
                x = p.body_hinge_x + k * p.elem_length
                y = p.body_hinge_y
                self.q[i, b] = x
                self.q[i, b + 1] = y
                self.q[i, b + 2] = 1.0
                self.q[i, b + 3] = 0.0
                self.v[i, b] = p.body_velocity_x - w * y     # rigid motion: v_b + ω × r
                self.v[i, b + 1] = p.body_velocity_y + w * x
                self.v[i, b + 2] = 0.0                 # ω × (1, 0)
                self.v[i, b + 3] = w
            if p.body_fixed == 1:
                for j in ti.static(range(3)):
                    self.v[i, j] = 0.0
            self.t[i] = 0.0
            self.dt[i] = p.integrator_dt
            self.status[i] = Status.RUNNING
            self.reason[i] = FailReason.NONE
            self.fail_time[i] = 0.0
            self.step_count[i] = 0
            self.reject_count[i] = 0
            self.newton_count[i] = 0
            self.jac_count[i] = 0
            self.jac_h[i] = 0.0
            self.streak[i] = 0
            for m in range(self.model.dims.metric_count):
                self.metric_max[i, m] = 0.0
            for e in range(self.n_elem):
                for k in range(self.n_tn):
                    self.temp[i, e, k] = p.thermal_initial_temperature
            for k in range(self.n_bins):
                self.wear[i, k] = 0.0
            self.contact_on[i] = 0
            self.contact_vel0[i] = 0.0
            self.impact_count[i] = 0
            self.slip_total[i] = 0.0

    @ti.kernel
    def _consistent_accelerations(self, n_active: ti.i32):
        """q̈ and λ that satisfy the equations of motion and Φ̈ = 0 at the current state."""
        for i in range(n_active):
            self.refresh_element_loads(i, self.t[i])
            self.assemble(i, self.t[i], 1.0, 0.0, 0.0, 1.0, 1.0, MODE_INIT)
            bad = self.solve_iteration_matrix(i)
            if bad != 0:
                self.status[i] = Status.FAILED
                self.reason[i] = FailReason.SINGULAR_MATRIX
            else:
                for j in range(self.nq):
                    self.acc[i, j] = self.rhs[i, j]
                    self.agen[i, j] = self.rhs[i, j]
                for k in ti.static(range(3)):
                    self.lam[i, k] = self.rhs[i, self.nq + k]

    @ti.func
    def factor_iteration_matrix(self, i):
        """Dense LU: solves mat[i] x = rhs[i] (x → rhs[i]) as it factorises; structured:
        factorises mat[i] in place for :meth:`resolve`. Returns 1 if singular."""
        bad = 0
        if self.model.par[i].integrator_linear_solver == LinearSolver.DENSE:
            bad = lu_solve_inplace(self.mat, self.rhs, i, self.ns)
        else:
            bad = bordered_tridiagonal_factor(self.mat, self.pivots, i, self.n_elem, self.nq)
        return bad

    @ti.func
    def solve_iteration_matrix(self, i):
        """mat[i] x = rhs[i], x → rhs[i], by the instance's linear solver; 1 if singular.
        The structured solver leaves its factors in mat[i] (see newton_step)."""
        bad = self.factor_iteration_matrix(i)
        if bad == 0 and self.model.par[i].integrator_linear_solver == LinearSolver.STRUCTURED:
            bordered_tridiagonal_resolve(self.mat, self.rhs, self.pivots, i, self.n_elem, self.nq)
        return bad

    @ti.func
    def newton_step(self, i, t0, h):
        """One generalized-α step from t0 to t0 + h; returns (ok, reason, Newton iterations)."""
        p = self.model.par[i]
        am = p.alpha_m
        af = p.alpha_f
        ga = p.gamma
        be = p.beta
        t1 = t0 + h
        if p.thermal_load == ThermalMode.FEM:
            self.advance_columns(i, t0, h)
        self.refresh_element_loads(i, t1)
        for j in range(self.nq):
            a_new = (self.acc[i, j] - am * self.agen[i, j]) / (1.0 - am)  # predictor q̈₊ = q̈
            self.q[i, j] += h * self.v[i, j] + h * h * ((0.5 - be) * self.agen[i, j] + be * a_new)
            self.v[i, j] += h * ((1.0 - ga) * self.agen[i, j] + ga * a_new)
            self.agen[i, j] = a_new
        s = h * h * be
        cm = (1.0 - am) / (1.0 - af)
        gq = ga / (be * h)
        bq = (1.0 - am) / (be * h * h * (1.0 - af))
        aq = 1.0 / (be * h * h)
        ok = 0
        reason = FailReason.NEWTON_DIVERGED
        it = 0
        # modified Newton: the factorised iteration matrix of an earlier iteration — or an
        # earlier step of the same size — is reused while the corrections contract by at
        # least a factor _REUSE_CONTRACTION per iteration; a fresh one is built when the
        # step size changed, at the first sign of slow contraction, or always with
        # jacobian_reuse off or the dense solver. The converged state meets the same Newton
        # tolerance; only the iterates and their count change.
        can_reuse = p.integrator_jacobian_reuse == 1 and p.integrator_linear_solver == LinearSolver.STRUCTURED
        reuse = 0
        if can_reuse and self.jac_h[i] == h:
            reuse = 1
        d_prev = 0.0
        while it < p.integrator_newton_max_iter and ok == 0:
            bad = 0
            # one call site with a runtime flag: Taichi inlines every call of assemble
            self.assemble(i, t1, cm, h * ga, s, s, 1.0, MODE_STEP, 1 - reuse)
            if reuse == 0:
                bad = self.factor_iteration_matrix(i)
                if bad == 0 and p.integrator_linear_solver == LinearSolver.STRUCTURED:
                    self.jac_h[i] = h
                self.jac_count[i] += 1
            if bad == 0 and p.integrator_linear_solver == LinearSolver.STRUCTURED:
                bordered_tridiagonal_resolve(self.mat, self.rhs, self.pivots, i, self.n_elem, self.nq)
            it += 1
            if bad != 0:
                reason = FailReason.SINGULAR_MATRIX
                it = p.integrator_newton_max_iter
            else:
                dmax = 0.0
                qmax = 1.0
                for j in range(self.nq):
                    dq = self.rhs[i, j]
                    self.q[i, j] += dq
                    self.v[i, j] += gq * dq
                    self.acc[i, j] += bq * dq
                    self.agen[i, j] += aq * dq
                    dmax = ti.max(dmax, ti.abs(dq))
                    qmax = ti.max(qmax, ti.abs(self.q[i, j]))
                for k in ti.static(range(3)):
                    self.lam[i, k] += self.rhs[i, self.nq + k] / s
                if dmax != dmax:
                    reason = FailReason.NON_FINITE_STATE
                    it = p.integrator_newton_max_iter
                elif dmax <= p.integrator_newton_tol * qmax:
                    ok = 1
                elif reuse == 1 and d_prev > 0.0 and dmax > _REUSE_CONTRACTION * d_prev:
                    reuse = 0       # stale matrix converging too slowly: rebuild it
                elif can_reuse:
                    reuse = 1
                d_prev = dmax
        return ok, reason, it

    @ti.func
    def save_step_start(self, i):
        for j in range(self.nq):
            self.q0[i, j] = self.q[i, j]
            self.v0[i, j] = self.v[i, j]
            self.acc0[i, j] = self.acc[i, j]
            self.agen0[i, j] = self.agen[i, j]
        for k in ti.static(range(3)):
            self.lam0[i, k] = self.lam[i, k]
        if self.model.par[i].thermal_load == ThermalMode.FEM:
            self.save_temperatures(i)

    @ti.func
    def save_temperatures(self, i):
        """temp → temp0: the start of a thermal step (advance_columns reads temp0)."""
        for e in range(self.n_elem):
            for k in range(self.n_tn):
                self.temp0[i, e, k] = self.temp[i, e, k]

    @ti.func
    def restore_step_start(self, i):
        for j in range(self.nq):
            self.q[i, j] = self.q0[i, j]
            self.v[i, j] = self.v0[i, j]
            self.acc[i, j] = self.acc0[i, j]
            self.agen[i, j] = self.agen0[i, j]
        for k in ti.static(range(3)):
            self.lam[i, k] = self.lam0[i, k]
        if self.model.par[i].thermal_load == ThermalMode.FEM:
            for e in range(self.n_elem):
                for k in range(self.n_tn):
                    self.temp[i, e, k] = self.temp0[i, e, k]

    @ti.kernel
    def _advance(self, n_active: ti.i32, t_target: ti.f64):
        """Every running instance steps on its own until t_target (or failure)."""
        # Taichi 1.7 gives each CPU thread max(ceil(n/threads), 512) iterations of a
        # range-for (MakeCPUMultithreadedRangeFor), so a batch of ≤ 512 instances would run on
        # one thread: iterate over _SPREAD virtual indices per instance instead
        for j in range(n_active * _SPREAD):
            if j % _SPREAD == 0:
                self.advance_instance(j // _SPREAD, t_target)

    @ti.func
    def advance_instance(self, i, t_target):
        """Instance i's own step loop to t_target: Newton, error control, retries, metrics."""
        p = self.model.par[i]
        # per-instance scalars live in registers during the segment: written every step
        # into fields, neighbouring instances on different cores would share cache lines
        t = self.t[i]
        dt = self.dt[i]
        status = self.status[i]
        streak = self.streak[i]
        steps = 0
        rejects = 0
        iters = 0
        mets = ti.Vector.zero(ti.f64, self.model.dims.metric_count)
        for m in ti.static(range(self.model.dims.metric_count)):
            mets[m] = self.metric_max[i, m]
        while status == Status.RUNNING and t < t_target:
            # the step is never shortened to hit t_target (that would let the output
            # schedule change the trajectory); it only snaps onto t_target when the
            # remaining time is one step to within round-off
            h = dt
            landing = 0
            if ti.abs(t_target - t - h) <= 1e-6 * h:
                h = t_target - t
                landing = 1
            self.save_step_start(i)
            ok, reason, it = self.newton_step(i, t, h)
            iters += it
            grow = 2.0
            if ok == 1 and p.integrator_adaptive == 1:
                # Zienkiewicz–Xie local error of the pin–sleeve motion: h²|β − 1/6| |Δd̈|
                a1 = self.pin_relative_accel(self.q, self.v, self.acc, i, p)
                a0 = self.pin_relative_accel(self.q0, self.v0, self.acc0, i, p)
                err = h * h * ti.abs(p.beta - 1.0 / 6.0) * (a1 - a0).norm() / p.integrator_error_tol
                grow = ti.min(2.0, 0.9 * ti.max(err, 1e-12) ** (-1.0 / 3.0))
                if err > 1.0:
                    ok = 0
                    reason = FailReason.STEP_TOO_SMALL
            if ok == 1:
                t = t_target if landing == 1 else t + h
                steps += 1
                streak += 1
                if p.integrator_adaptive == 1:
                    if landing == 0 or grow < 1.0:
                        dt = ti.min(p.integrator_dt, ti.max(h * grow, p.integrator_dt_min))
                elif streak >= _GROW_AFTER and dt < p.integrator_dt:
                    dt = ti.min(2.0 * dt, p.integrator_dt)
                    streak = 0
                if p.joint_kind == JointKind.CLEARANCE:
                    self.joint_after_step(i, h)
                vals = self.metric_values(i, t)
                for m in ti.static(range(self.model.dims.metric_count)):
                    mets[m] = ti.max(mets[m], ti.abs(vals[m]))
            else:
                self.restore_step_start(i)
                rejects += 1
                streak = 0
                if reason == FailReason.STEP_TOO_SMALL:
                    dt = h * ti.max(0.2, grow)
                else:
                    dt = 0.5 * ti.min(dt, h)
                if dt < p.integrator_dt_min:
                    status = Status.FAILED
                    self.reason[i] = reason
                    self.fail_time[i] = t
        self.t[i] = t
        self.dt[i] = dt
        self.status[i] = status
        self.streak[i] = streak
        self.step_count[i] += steps
        self.reject_count[i] += rejects
        self.newton_count[i] += iters
        for m in ti.static(range(self.model.dims.metric_count)):
            self.metric_max[i, m] = mets[m]

    @ti.kernel
    def _static_solve(self, n_active: ti.i32, t_eval: ti.f64, load_steps: ti.i32, max_iter: ti.i32, tol: ti.f64):
        """Static equilibrium by Newton with load stepping (validation cases)."""
        for i in range(n_active):
            for j in range(self.nq):
                self.acc[i, j] = 0.0
            self.refresh_element_loads(i, t_eval)
            for ls in range(load_steps):
                lf = (ls + 1.0) / load_steps
                it = 0
                done = 0
                while it < max_iter and done == 0:
                    self.assemble(i, t_eval, 0.0, 0.0, 1.0, 1.0, lf, MODE_STEP)
                    bad = self.solve_iteration_matrix(i)
                    dmax = 0.0
                    if bad == 0:
                        for j in range(self.nq):
                            self.q[i, j] += self.rhs[i, j]
                            dmax = ti.max(dmax, ti.abs(self.rhs[i, j]))
                        for k in ti.static(range(3)):
                            self.lam[i, k] += self.rhs[i, self.nq + k]
                    it += 1
                    if bad != 0 or dmax != dmax:
                        self.status[i] = Status.FAILED
                        self.reason[i] = FailReason.SINGULAR_MATRIX
                        done = 1
                    elif dmax < tol:
                        done = 1
                self.newton_count[i] += it

    @ti.kernel
    def _thermal_only(self, n_active: ti.i32, t_end: ti.f64, dt: ti.f64):
        """Advance only the thermal columns (structure frozen) to t_end: validation cases."""
        for i in range(n_active):
            t = self.t[i]
            while t < t_end:
                h = ti.min(dt, t_end - t)
                self.save_temperatures(i)
                self.advance_columns(i, t, h)
                t = t_end if t_end - t <= dt * (1.0 + 1e-9) else t + h
            self.t[i] = t
            self.refresh_element_loads(i, t)

    @ti.kernel
    def _assemble_all(self, n_active: ti.i32, t: ti.f64, cm: ti.f64, cc: ti.f64, ck: ti.f64, s: ti.f64):
        """Assemble (without solving) for every instance: tests and modal analysis. The
        whole matrix is cleared first, so entries outside the structure read as zero for
        either solver (the structured assembly clears only the structure)."""
        for i in range(n_active):
            self.zero_matrix(i, 1)
            self.refresh_element_loads(i, t)
            self.assemble(i, t, cm, cc, ck, s, 1.0, MODE_STEP)

    # -------------------------------------------------------------- outputs
    @ti.kernel
    def _solve_all(self, n_active: ti.i32, out_bad: ti.types.ndarray()):
        for i in range(n_active):
            out_bad[i] = self.solve_iteration_matrix(i)

    @ti.func
    def instance_outputs(self, i, t):
        """The :data:`tisolar.dims.OUTPUT_NAMES` channels of instance i at time t."""
        p = self.model.par[i]
        ref, ref_v = self.body_reference(i, t)
        phi, g, _ = deploy_angle(self.q[i, 2], self.q[i, 5], self.q[i, 6])
        phid = g[0] * self.v[i, 2] + g[1] * self.v[i, 5] + g[2] * self.v[i, 6]
        ts = 0.0
        tl = 0.0
        if p.spring_on == 1:
            ts, _ = spring_torque(phi, p.spring_stiffness, p.spring_preload_angle)
        if p.latch_on == 1:
            tl, _, _ = bistop_torque(phi, phid, p.latch_angle_lower, p.latch_angle_upper, p.latch_stiffness, p.latch_exponent,
                                     p.latch_damping, p.latch_damping_depth)
        fc = ti.Vector([0.0, 0.0, 0.0])
        if p.controller_enabled == 1:
            for j in ti.static(range(3)):
                on = p.controller_control_x if j == 0 else (p.controller_control_y if j == 1 else p.controller_control_theta)
                if on == 1:
                    fc[j] = p.controller_kp * (ref[j] - self.q[i, j]) + p.controller_kd * (ref_v[j] - self.v[i, j])
        fd = 0.0
        if p.drive_enabled == 1:
            fd = drive_force(t, p.drive_force_amplitude, p.drive_ramp_time, p.drive_hold_end)
        tip = 3 + 4 * self.n_elem
        th = self.q[i, 2]
        tip_rel = self.hinge_offset_body(i, tip)
        eps_t = self.elem_load[i, 0, 0]
        kap_t = self.elem_load[i, 0, 1]
        nt = self.n_tn
        t_up_m = 0.0
        t_low_m = 0.0
        for e in range(self.n_elem):
            t_up_m += self.temp[i, e, nt - 1] / self.n_elem
            t_low_m += self.temp[i, e, 0] / self.n_elem
        t_up_r = self.temp[i, 0, nt - 1]
        t_low_r = self.temp[i, 0, 0]
        fn = 0.0
        ft = 0.0
        wmax = 0.0
        if p.joint_kind == JointKind.CLEARANCE:
            x, xd = self.joint_local(i)
            _jq, fn, ft, _jd, _jv, _jdd = self.joint_force(i, x, xd)
            for k in range(self.n_bins):
                wmax = ti.max(wmax, self.wear[i, k])
        pin = self.hinge_offset_body(i, 3)   # pin centre relative to the sleeve centre
        return ti.Vector([t, self.q[i, 0], self.q[i, 1], th, self.q[i, 1] - ref[1], phi, ts, tl,
                          fc[0], fc[1], fc[2], fd, self.q[i, tip], self.q[i, tip + 1],
                          tip_rel[1], kap_t, eps_t,
                          t_up_r, t_low_r, t_up_r - t_low_r, t_up_m, t_low_m, t_up_m - t_low_m,
                          fn, ft, pin[0], pin[1], wmax])

    @ti.func
    def metric_values(self, i, t):
        """The :data:`tisolar.dims.METRIC_NAMES` quantities (before |·|) at time t."""
        o = self.instance_outputs(i, t)
        late = 0.0
        if t >= self.model.par[i].metrics_late_window_start:
            late = 1.0
        dphi = o[5] - 0.5 * 3.141592653589793
        return ti.Vector([o[1], o[4], o[3], dphi, o[6], o[7], o[14], o[19], o[23],
                          late * o[3], late * o[4], late * dphi, late * o[7], late * o[14], late * o[23]])

    @ti.kernel
    def _record(self, n_active: ti.i32):
        for i in range(n_active):
            o = self.instance_outputs(i, self.t[i])
            for k in ti.static(range(len(o))):
                self.out[i, k] = o[k]

    @ti.kernel
    def _invariants(self, n_active: ti.i32, out: ti.template()):
        """Kinetic energy, strain energy, linear momentum (x, y) and angular momentum (z, about the origin)."""
        for i in range(n_active):
            p = self.model.par[i]
            kin = 0.5 * (p.body_mass * (self.v[i, 0] ** 2 + self.v[i, 1] ** 2) + p.body_inertia * self.v[i, 2] ** 2)
            px = p.body_mass * self.v[i, 0]
            py = p.body_mass * self.v[i, 1]
            lz = p.body_mass * (self.q[i, 0] * self.v[i, 1] - self.q[i, 1] * self.v[i, 0]) + p.body_inertia * self.v[i, 2]
            strain = 0.0
            l = p.elem_length
            self.refresh_element_loads(i, self.t[i])
            for e in range(self.n_elem):
                eps_t = self.elem_load[i, e, 0]
                kap_t = self.elem_load[i, e, 1]
                base = 3 + 4 * e
                ev = ti.Vector.zero(ti.f64, 8)
                for a in ti.static(range(8)):
                    ev[a] = self.q[i, base + a]
                strain += ancf_element_energy(ev, l, p.ea, p.ei, eps_t, kap_t)
                gx = ti.Vector(GAUSS_XI)
                gw = ti.Vector(GAUSS_W)
                for g in range(5):
                    sh = hermite_values(gx[g], l)
                    r = ti.Vector([0.0, 0.0])
                    rd = ti.Vector([0.0, 0.0])
                    for k in ti.static(range(4)):
                        r += sh[k] * ti.Vector([self.q[i, base + 2 * k], self.q[i, base + 2 * k + 1]])
                        rd += sh[k] * ti.Vector([self.v[i, base + 2 * k], self.v[i, base + 2 * k + 1]])
                    w = gw[g] * l * p.rho_a
                    kin += 0.5 * w * rd.dot(rd)
                    px += w * rd[0]
                    py += w * rd[1]
                    lz += w * (r[0] * rd[1] - r[1] * rd[0])
            out[i, 0] = kin
            out[i, 1] = strain
            out[i, 2] = px
            out[i, 3] = py
            out[i, 4] = lz

    # --------------------------------------------------------- host launchers
    @property
    def n_active(self) -> int:
        return self.model.n_active

    def initialize(self) -> None:
        """Reference configuration and consistent initial accelerations for the loaded batch."""
        self._initialize(self.n_active)
        self._consistent_accelerations(self.n_active)

    def consistent_accelerations(self) -> None:
        """Recompute q̈, λ at the current state (after loading new parameters onto a state)."""
        self._consistent_accelerations(self.n_active)

    def advance(self, t_target: float) -> None:
        """Advance every running instance to ``t_target`` [s]."""
        self._advance(self.n_active, float(t_target))

    def static_solve(self, *, t_eval: float = 0.0, load_steps: int = 1, max_iter: int = 50,
                     tol: float = 1e-12) -> None:
        """Static equilibrium under the loads at ``t_eval``, applied in ``load_steps`` increments."""
        self._static_solve(self.n_active, float(t_eval), int(load_steps), int(max_iter), float(tol))

    def thermal_only(self, t_end: float, dt: float) -> None:
        """Advance only the thermal columns to ``t_end`` with step ``dt`` (structure frozen)."""
        self._thermal_only(self.n_active, float(t_end), float(dt))

    def assemble_all(self, t: float, cm: float, cc: float, ck: float, s: float):
        """Iteration matrices and right-hand sides of the active instances (numpy copies)."""
        self._assemble_all(self.n_active, float(t), float(cm), float(cc), float(ck), float(s))
        n = self.n_active
        return self.mat.to_numpy()[:n], self.rhs.to_numpy()[:n]

    def solve_all(self):
        """Solve the assembled systems in place with each instance's linear solver: the
        solutions (n_active, system_size) and a singular flag per instance (tests)."""
        n = self.n_active
        bad = np.zeros(n, dtype=np.int32)
        self._solve_all(n, bad)
        return self.rhs.to_numpy()[:n], bad

    def record(self):
        """Output channels (n_active, output_count) at each instance's current time."""
        self._record(self.n_active)
        return self.out.to_numpy()[: self.n_active]

    def invariants(self):
        """(n_active, 5): kinetic energy [J], strain energy [J], P_x, P_y [N·s], L_z [N·m·s]."""
        self._invariants(self.n_active, self._inv)
        return self._inv.to_numpy()[: self.n_active]
