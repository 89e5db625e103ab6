"""The attitude controller (eq 5): its reference trajectory and the PD force on the body, one
function for the assembly and the outputs; and the driving force of the manoeuvre (eq 62)."""
import taichi as ti

from ..enums import ReferenceKind
from ..kernels.mechanisms import drive_force, rigid_maneuver
from .part import Part

__all__ = ["Controller"]


@ti.data_oriented
class Controller(Part):
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ("q", "v")
    STATE_WRITES = ("mat",)

    @ti.func
    def reference(self, i, t):
        """Reference (x, y, θ) and rates: the rigid manoeuvre under F_M, or hold at 0."""
        p = self.model.par[i]
        yr = 0.0
        vr = 0.0
        if p.controller_reference == ReferenceKind.MANEUVER and p.drive_enabled == 1:
            yr, vr = rigid_maneuver(t, p.drive_force_amplitude, p.drive_ramp_time, p.drive_hold_end, p.total_mass)
        return ti.Vector([0.0, yr, 0.0]), ti.Vector([0.0, vr, 0.0])

    @ti.func
    def axis_on(self, i, j):
        """Whether the controller acts on body coordinate j (x, y, θ)."""
        p = self.model.par[i]
        return p.controller_control_x if j == 0 else (p.controller_control_y if j == 1 else p.controller_control_theta)

    @ti.func
    def force(self, i, t):
        """PD force on (x, y, θ) [N, N, N·m]: K_p (e_ref − e) + K_d (ė_ref − ė) on the axes it acts on."""
        p = self.model.par[i]
        fc = ti.Vector([0.0, 0.0, 0.0])
        if p.controller_enabled == 1:
            ref, ref_v = self.reference(i, t)
            for j in ti.static(range(3)):
                if self.axis_on(i, j) == 1:
                    fc[j] = p.controller_kp * (ref[j] - self.state.q[i, j]) \
                        + p.controller_kd * (ref_v[j] - self.state.v[i, j])
        return fc

    @ti.func
    def drive(self, i, t):
        """Driving force F_M on the body, y direction [N] (0 when off)."""
        p = self.model.par[i]
        fd = 0.0
        if p.drive_enabled == 1:
            fd = drive_force(t, p.drive_force_amplitude, p.drive_ramp_time, p.drive_hold_end)
        return fd

    @ti.func
    def assemble(self, i, t, cc, ck, s, with_matrix):
        """PD force and its tangent (K_p, K_d on the diagonal), and the drive, on the body rows."""
        p = self.model.par[i]
        if p.controller_enabled == 1:
            fc = self.force(i, t)
            for j in ti.static(range(3)):
                if self.axis_on(i, j) == 1:
                    self.ws.rhs[i, j] = self.ws.rhs[i, j] - (s * fc[j])
                    if with_matrix == 1:
                        self.state.mat[i, j, j] = self.state.mat[i, j, j] + (ck * p.controller_kp + cc * p.controller_kd)
        if p.drive_enabled == 1:
            self.ws.rhs[i, 1] = self.ws.rhs[i, 1] - (s * self.drive(i, t))
