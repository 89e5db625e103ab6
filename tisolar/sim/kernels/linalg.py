"""Per-instance linear algebra on slices of (N, n, n) fields: dense LU (the reference) and
the structured factorisation of the spacecraft's iteration matrix with its re-solve.

Updates of field entries are written x = x − v, never ``x -= v``: on a field that is an
atomic operation, and the re-solve ran 1.5× faster without them (benchmarks/lanes.py)."""

import taichi as ti

from .layout import node_base

__all__ = ["lu_solve_inplace", "bordered_tridiagonal_factor", "bordered_tridiagonal_resolve", "root_index",
           "ROOT_SIZE"]


ROOT_SIZE = 10
"""Unknowns of the root block: body (3), panel node 0 (4), multipliers (3)."""


@ti.func
def root_index(j, nq):
    """Position in the full system of the j-th unknown of the root block: body (0–2),
    panel node 0 (3–6), multipliers (nq … nq+2)."""
    return j if j < 7 else nq + j - 7


@ti.func
def _bad_pivot(amax: ti.f64) -> ti.i32:
    """A pivot that is zero, NaN or overflowing: the system is singular or not finite."""
    return 1 if (not (amax > 0.0) or amax != amax or amax > 1e300) else 0


@ti.func
def lu_solve_inplace(a: ti.template(), b: ti.template(), i: ti.i32, n: ti.i32) -> ti.i32:
    """Solve a[i] x = b[i] by Gaussian elimination with partial pivoting, x → b[i].

    ``a[i]`` is destroyed. Runs serially inside instance i's thread (no cross-instance
    work, so instance i's result is bitwise independent of the batch). Returns 0 on
    success, 1 if a pivot is zero or not finite (singular / NaN system).
    """
    bad = 0
    for k in range(n):
        p = k
        amax = ti.abs(a[i, k, k])
        for r in range(k + 1, n):
            v = ti.abs(a[i, r, k])
            if v > amax:
                amax = v
                p = r
        if _bad_pivot(amax) == 1:
            bad = 1
        if bad == 0:
            if p != k:
                for c in range(k, n):
                    tmp = a[i, k, c]
                    a[i, k, c] = a[i, p, c]
                    a[i, p, c] = tmp
                tmp = b[i, k]
                b[i, k] = b[i, p]
                b[i, p] = tmp
            inv = 1.0 / a[i, k, k]
            for r in range(k + 1, n):
                f = a[i, r, k] * inv
                if f != 0.0:
                    for c in range(k + 1, n):
                        a[i, r, c] = a[i, r, c] - f * a[i, k, c]
                    b[i, r] = b[i, r] - f * b[i, k]
    if bad == 0:
        for kk in range(n):
            k = n - 1 - kk
            s = b[i, k]
            for c in range(k + 1, n):
                s -= a[i, k, c] * b[i, c]
            b[i, k] = s / a[i, k, k]
    return bad


@ti.func
def bordered_tridiagonal_factor(a: ti.template(), piv: ti.template(), i: ti.i32,
                                n_elem: ti.i32, nq: ti.i32) -> ti.i32:
    """Factorise the spacecraft's iteration matrix a[i] by its structure, in place; the
    factors and piv[i] then solve any right-hand side with
    :func:`bordered_tridiagonal_resolve`.

    The unknowns are ordered body (3), panel nodes 0 … n_elem (4 each), multipliers (3).
    Panel node k ≥ 1 couples only to nodes k ± 1 (the ANCF mass and tangent are
    block-tridiagonal with 4×4 blocks); everything else — body, spring, latch, controller,
    joint rows and the clearance contact block — couples only body, node 0 and the
    multipliers: a 10×10 root block. So the tip-to-root block elimination

        D̃_k = D_k − O_{k,k+1} D̃_{k+1}⁻¹ O_{k+1,k},   k = n_elem … 1,

    condenses the panel onto node 0 (the pivots D̃_k are the tangents of the panel beyond
    node k with node k − 1 held: positive definite in dynamics and for a cantilever in
    statics, so pivoting inside each 4×4 block suffices); the 10×10 root block is then
    solved with partial pivoting (its saddle-point rows have zero diagonal), and the
    nodes are recovered root to tip. About 3.5·10³ flops to factorise and 1·10³ to solve for
    8 elements, against 5·10⁴ for the dense LU. Entries outside the structure are never read (the dense
    :func:`lu_solve_inplace` is the reference; tests compare both).

    Storage after the call: D̃_k's LU (multipliers below the diagonal) in its block,
    G_k = D̃_k⁻¹ O_{k,k−1} in the O_{k,k−1} block, the root block's LU in place; row
    pivots in piv[i, 4(k−1) + c] (node k) and piv[i, 4 n_elem + j] (root).
    Returns 0 on success, 1 on a zero or non-finite pivot.
    """
    bad = 0
    for kk in range(n_elem):
        k = n_elem - kk
        r0 = node_base(k)      # rows/columns of node k
        p0 = r0 - 4         # of node k − 1
        # D̃_k G_k = O_{k,k−1}
        for c in range(4):
            pc = c
            amax = ti.abs(a[i, r0 + c, r0 + c])
            for r in range(c + 1, 4):
                v = ti.abs(a[i, r0 + r, r0 + c])
                if v > amax:
                    amax = v
                    pc = r
            if _bad_pivot(amax) == 1:
                bad = 1
            piv[i, 4 * (k - 1) + c] = pc
            if bad == 0:
                if pc != c:
                    for m in range(c, 4):
                        tmp = a[i, r0 + c, r0 + m]
                        a[i, r0 + c, r0 + m] = a[i, r0 + pc, r0 + m]
                        a[i, r0 + pc, r0 + m] = tmp
                    for m in range(4):
                        tmp = a[i, r0 + c, p0 + m]
                        a[i, r0 + c, p0 + m] = a[i, r0 + pc, p0 + m]
                        a[i, r0 + pc, p0 + m] = tmp
                inv = 1.0 / a[i, r0 + c, r0 + c]
                for r in range(c + 1, 4):
                    f = a[i, r0 + r, r0 + c] * inv
                    a[i, r0 + r, r0 + c] = f
                    for m in range(c + 1, 4):
                        a[i, r0 + r, r0 + m] = a[i, r0 + r, r0 + m] - (f * a[i, r0 + c, r0 + m])
                    for m in range(4):
                        a[i, r0 + r, p0 + m] = a[i, r0 + r, p0 + m] - (f * a[i, r0 + c, p0 + m])
        if bad == 0:
            for cc in range(4):
                c = 3 - cc
                inv = 1.0 / a[i, r0 + c, r0 + c]
                for m in range(4):
                    s = a[i, r0 + c, p0 + m]
                    for u in range(c + 1, 4):
                        s -= a[i, r0 + c, r0 + u] * a[i, r0 + u, p0 + m]
                    a[i, r0 + c, p0 + m] = s * inv
            # fold node k into node k − 1: D_{k−1} −= O_{k−1,k} G_k
            for r in range(4):
                for m in range(4):
                    s = 0.0
                    for u in range(4):
                        s += a[i, p0 + r, r0 + u] * a[i, r0 + u, p0 + m]
                    a[i, p0 + r, p0 + m] = a[i, p0 + r, p0 + m] - s
    # the root block: dense LU, partial pivoting
    if bad == 0:
        for k in range(ROOT_SIZE):
            kr = root_index(k, nq)
            pk = k
            amax = ti.abs(a[i, kr, kr])
            for r in range(k + 1, ROOT_SIZE):
                v = ti.abs(a[i, root_index(r, nq), kr])
                if v > amax:
                    amax = v
                    pk = r
            if _bad_pivot(amax) == 1:
                bad = 1
            piv[i, 4 * n_elem + k] = pk
            if bad == 0:
                pr = root_index(pk, nq)
                if pk != k:
                    for c in range(k, ROOT_SIZE):
                        cr = root_index(c, nq)
                        tmp = a[i, kr, cr]
                        a[i, kr, cr] = a[i, pr, cr]
                        a[i, pr, cr] = tmp
                inv = 1.0 / a[i, kr, kr]
                for r in range(k + 1, ROOT_SIZE):
                    rr = root_index(r, nq)
                    f = a[i, rr, kr] * inv
                    a[i, rr, kr] = f
                    if f != 0.0:
                        for c in range(k + 1, ROOT_SIZE):
                            cr = root_index(c, nq)
                            a[i, rr, cr] = a[i, rr, cr] - f * a[i, kr, cr]
    return bad


@ti.func
def bordered_tridiagonal_resolve(a: ti.template(), b: ti.template(), piv: ti.template(), i: ti.i32,
                                 n_elem: ti.i32, nq: ti.i32):
    """a[i] x = b[i], x → b[i], with the factors left by :func:`bordered_tridiagonal_factor`
    (≈ 10³ flops for 8 elements)."""
    for kk in range(n_elem):
        k = n_elem - kk
        r0 = node_base(k)
        p0 = r0 - 4
        for c in range(4):       # the block's row exchanges and L, in the order made
            pc = piv[i, 4 * (k - 1) + c]
            if pc != c:
                tmp = b[i, r0 + c]
                b[i, r0 + c] = b[i, r0 + pc]
                b[i, r0 + pc] = tmp
            for r in range(c + 1, 4):
                b[i, r0 + r] = b[i, r0 + r] - (a[i, r0 + r, r0 + c] * b[i, r0 + c])
        for cc in range(4):      # U: g_k = D̃_k⁻¹ b_k
            c = 3 - cc
            s = b[i, r0 + c]
            for u in range(c + 1, 4):
                s -= a[i, r0 + c, r0 + u] * b[i, r0 + u]
            b[i, r0 + c] = s / a[i, r0 + c, r0 + c]
        for r in range(4):       # b_{k−1} −= O_{k−1,k} g_k
            s = 0.0
            for u in range(4):
                s += a[i, p0 + r, r0 + u] * b[i, r0 + u]
            b[i, p0 + r] = b[i, p0 + r] - s
    for k in range(ROOT_SIZE):
        kr = root_index(k, nq)
        pk = piv[i, 4 * n_elem + k]
        if pk != k:
            pr = root_index(pk, nq)
            tmp = b[i, kr]
            b[i, kr] = b[i, pr]
            b[i, pr] = tmp
        for r in range(k + 1, ROOT_SIZE):
            rr = root_index(r, nq)
            b[i, rr] = b[i, rr] - a[i, rr, kr] * b[i, kr]
    for kk in range(ROOT_SIZE):
        k = ROOT_SIZE - 1 - kk
        kr = root_index(k, nq)
        s = b[i, kr]
        for c in range(k + 1, ROOT_SIZE):
            cr = root_index(c, nq)
            s -= a[i, kr, cr] * b[i, cr]
        b[i, kr] = s / a[i, kr, kr]
    # nodes root to tip: x_k = g_k − G_k x_{k−1}
    for k in range(1, n_elem + 1):
        r0 = node_base(k)
        p0 = r0 - 4
        for r in range(4):
            s = b[i, r0 + r]
            for m in range(4):
                s -= a[i, r0 + r, p0 + m] * b[i, p0 + m]
            b[i, r0 + r] = s
