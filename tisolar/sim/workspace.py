"""Workspace: scratch only, garbage between steps (nothing in it outlives a kernel's use of it)."""
from __future__ import annotations

import taichi as ti

from .dims import Dims

__all__ = ["Workspace"]


@ti.data_oriented
class Workspace:
    """Newton right-hand side per instance, the step's saved start state and the thermal
    scratch (the iteration matrix and its reusable factors are State: they outlive a step).

    Attributes:
        rhs: (N, n) right-hand side, n = ``dims.system_size``, overwritten by the solution.
        q0, v0, acc0, agen0: (N, q_count) state at the start of the step (for retries).
        lam0: (N, 3) multipliers at the start of the step.
        temp0: (N, elem_count, thermal_node_count) temperatures at the start of the step.
        elem_load: (N, elem_count, 2) free thermal axial strain and curvature of each
            element at the current equilibrium time.
        tri_a, tri_b, tri_c, tri_d, tri_x: (N, thermal_node_count) tridiagonal scratch of
            the column Newton iterations.
        next_instance: the stepping kernel's queue, the next instance a worker takes.
    """

    def __init__(self, dims: Dims):
        n, nq, ns = dims.instance_count, dims.q_count, dims.system_size
        self.rhs = ti.field(ti.f64, shape=(n, ns))
        self.q0 = ti.field(ti.f64, shape=(n, nq))
        self.v0 = ti.field(ti.f64, shape=(n, nq))
        self.acc0 = ti.field(ti.f64, shape=(n, nq))
        self.agen0 = ti.field(ti.f64, shape=(n, nq))
        self.lam0 = ti.field(ti.f64, shape=(n, 3))
        nt = dims.thermal_node_count
        self.temp0 = ti.field(ti.f64, shape=(n, dims.elem_count, nt))
        self.elem_load = ti.field(ti.f64, shape=(n, dims.elem_count, 2))
        self.tri_a = ti.field(ti.f64, shape=(n, nt))
        self.tri_b = ti.field(ti.f64, shape=(n, nt))
        self.tri_c = ti.field(ti.f64, shape=(n, nt))
        self.tri_d = ti.field(ti.f64, shape=(n, nt))
        self.tri_x = ti.field(ti.f64, shape=(n, nt))
        self.next_instance = ti.field(ti.i32, shape=())
