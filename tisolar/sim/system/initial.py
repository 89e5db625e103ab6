"""The initial state of an instance: the panel straight along the body's x axis from the
hinge, rigid-body velocities, thermal columns at the initial temperature, counters, metrics,
contact memory and wear cleared."""
import taichi as ti

from ..dims import WORK_NAMES
from ..enums import FailReason, Status
from ..kernels.layout import node_base
from .part import Part

__all__ = ["InitialState"]


@ti.data_oriented
class InitialState(Part):
    # the State fields this part reads and writes (tests/unit/test_state_owners.py checks the code)
    STATE_READS = ()
    STATE_WRITES = ("acc", "contact_on", "contact_vel0", "dt", "energy_start", "factor_inverse_ready",
                    "factor_inverse_ready_spare", "fail_time", "impact_count", "jac_count", "jac_h", "jac_h_spare",
                    "lam", "metric_max", "newton_count", "power_prev", "q", "reason", "reject_count", "slip_total",
                    "status", "step_count", "streak", "t", "temp", "temp_prev", "thermal_loads", "thermal_window",
                    "v", "wear", "work")

    def __init__(self, model, state, ws):
        super().__init__(model, state, ws)
        d = self.dims
        self.n_elem, self.nq, self.n_tn, self.n_bins = d.elem_count, d.q_count, d.thermal_node_count, d.wear_bin_count

    @ti.func
    def configuration(self, i):
        """Reference configuration and initial velocities (accelerations zero)."""
        p = self.model.par[i]
        for j in range(self.nq):
            self.state.q[i, j] = 0.0
            self.state.v[i, j] = 0.0
            self.state.acc[i, j] = 0.0
        for k in ti.static(range(3)):
            self.state.lam[i, k] = 0.0
        w = p.body_angular_velocity
        self.state.v[i, 0] = p.body_velocity_x
        self.state.v[i, 1] = p.body_velocity_y
        self.state.v[i, 2] = w
        for k in range(self.n_elem + 1):
            b = node_base(k)
            x = p.body_hinge_x + k * p.elem_length
            y = p.body_hinge_y
            self.state.q[i, b] = x
            self.state.q[i, b + 1] = y
            self.state.q[i, b + 2] = 1.0
            self.state.q[i, b + 3] = 0.0
            self.state.v[i, b] = p.body_velocity_x - w * y     # rigid motion: v_b + ω × r
            self.state.v[i, b + 1] = p.body_velocity_y + w * x
            self.state.v[i, b + 2] = 0.0                        # ω × (1, 0)
            self.state.v[i, b + 3] = w
        if p.body_fixed == 1:
            for j in ti.static(range(3)):
                self.state.v[i, j] = 0.0

    @ti.func
    def reset(self, i):
        """Time, step size, status, counters, metrics, temperatures, contact memory, wear, work."""
        p = self.model.par[i]
        self.state.t[i] = 0.0
        self.state.dt[i] = p.integrator_dt
        self.state.status[i] = Status.RUNNING
        self.state.reason[i] = FailReason.NONE
        self.state.fail_time[i] = 0.0
        self.state.step_count[i] = 0
        self.state.reject_count[i] = 0
        self.state.newton_count[i] = 0
        self.state.jac_count[i] = 0
        self.state.jac_h[i] = 0.0
        self.state.factor_inverse_ready[i] = 0
        self.state.jac_h_spare[i] = 0.0
        self.state.factor_inverse_ready_spare[i] = 0
        self.state.streak[i] = 0
        for m in range(self.model.dims.metric_count):
            self.state.metric_max[i, m] = 0.0
        for e in range(self.n_elem):
            for k in range(self.n_tn):
                self.state.temp[i, e, k] = p.thermal_initial_temperature
                self.state.temp_prev[i, e, k] = p.thermal_initial_temperature
            for k in ti.static(range(4)):
                self.state.thermal_loads[i, e, k] = 0.0     # T = T_0: no thermal load
        self.state.thermal_window[i, 0] = 0.0
        self.state.thermal_window[i, 1] = 0.0
        for k in range(self.n_bins):
            self.state.wear[i, k] = 0.0
        self.state.contact_on[i] = 0
        self.state.contact_vel0[i] = 0.0
        self.state.impact_count[i] = 0
        self.state.slip_total[i] = 0.0
        for k in ti.static(range(len(WORK_NAMES))):
            self.state.work[i, k] = 0.0
            self.state.power_prev[i, k] = 0.0
        self.state.energy_start[i] = 0.0
