"""The hinge mechanisms on the deployment angle φ(θ, s_x, s_y): the torsional spring (eq 1)
and the BISTOP latch (eqs 2–4), one function for the assembly and the outputs."""
import taichi as ti

from ..kernels.mechanisms import bistop_torque, deploy_angle, spring_torque
from .part import Part

__all__ = ["Hinge"]


@ti.data_oriented
class Hinge(Part):
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ("q", "v")
    STATE_WRITES = ("mat",)

    @ti.func
    def angle(self, i):
        """φ [rad], its gradient g over (θ, s_x, s_y), Hessian and rate φ̇ = g·(θ̇, ṡ_x, ṡ_y)."""
        q = ti.static(self.state.q)
        phi, g, hphi = deploy_angle(q[i, 2], q[i, 5], q[i, 6])
        v3 = ti.Vector([self.state.v[i, 2], self.state.v[i, 5], self.state.v[i, 6]])
        return phi, g, hphi, v3

    @ti.func
    def spring(self, i, phi):
        """Spring torque [N·m] and ∂/∂φ (0 when the spring does not act)."""
        p = self.model.par[i]
        ts = 0.0
        dts = 0.0
        if p.spring_on == 1:
            ts, dts = spring_torque(phi, p.spring_stiffness, p.spring_preload_angle)
        return ts, dts

    @ti.func
    def latch(self, i, phi, phid):
        """Latch torque [N·m], ∂/∂φ and ∂/∂φ̇ (0 when the latch does not act)."""
        p = self.model.par[i]
        tl = 0.0
        dl = 0.0
        dld = 0.0
        if p.latch_on == 1:
            tl, dl, dld = bistop_torque(phi, phid, p.latch_angle_lower, p.latch_angle_upper, p.latch_stiffness,
                                        p.latch_exponent, p.latch_damping, p.latch_damping_depth)
        return tl, dl, dld

    @ti.func
    def assemble(self, i, cc, ck, s, with_matrix):
        """Spring + latch torque T(φ, φ̇) as generalized forces T g on (θ, s_x, s_y), and
        their tangent."""
        p = self.model.par[i]
        if p.spring_on == 1 or p.latch_on == 1:
            idx = ti.Vector([2, 5, 6])
            phi, g, hphi, v3 = self.angle(i)
            phid = g.dot(v3)
            hv = hphi @ v3
            torque = 0.0
            t_phi = 0.0
            t_phid = 0.0
            if p.spring_on == 1:
                ts, dts = self.spring(i, phi)
                torque += ts
                t_phi += dts
            if p.latch_on == 1:
                tl, dl, dld = self.latch(i, phi, phid)
                torque += tl
                t_phi += dl
                t_phid += dld
            for a in ti.static(range(3)):
                self.ws.rhs[i, idx[a]] = self.ws.rhs[i, idx[a]] - (s * torque * g[a])
                if with_matrix == 1:
                    for b in ti.static(range(3)):
                        m_ab = self.state.mat[i, idx[a], idx[b]]
                        self.state.mat[i, idx[a], idx[b]] = m_ab + (
                            -ck * (t_phi * g[a] * g[b] + torque * hphi[a, b] + t_phid * g[a] * hv[b])
                            - cc * t_phid * g[a] * g[b])
