"""Per-instance linear algebra on slices of (N, n, n) fields: dense LU (the reference) and
the structured factorisation of the spacecraft's iteration matrix with its re-solve.

Updates of field entries are written x = x − v, never ``x -= v``: on a field that is an
atomic operation, and the re-solve ran 1.5× faster without them (benchmarks/lanes.py)."""

import taichi as ti

from .layout import node_base

__all__ = ["lu_solve_inplace", "bordered_tridiagonal_factor", "bordered_tridiagonal_resolve",
           "bordered_tridiagonal_resolve_by_inverses", "store_block_inverses", "inverse_size", "pivot_count",
           "swap_structured_entries", "root_index", "ROOT_SIZE"]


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


def pivot_count(n_elem: int) -> int:
    """Row exchanges per instance that :func:`bordered_tridiagonal_factor` stores: 4 per panel
    node k ≥ 1, then the root block's."""
    return 4 * n_elem + ROOT_SIZE


@ti.func
def swap_structured_entries(a: ti.template(), b: ti.template(), i: ti.i32, n_elem: ti.i32, nq: ti.i32):
    """Exchanges a[i]'s and b[i]'s entries in the structure of :func:`bordered_tridiagonal_factor`
    — per panel node k ≥ 1 its diagonal block and its couplings to node k − 1, and the root
    block: the only entries its factors occupy and its re-solves read (484 of 42 × 42 for 8
    elements)."""
    for k in range(1, n_elem + 1):
        r0 = node_base(k)
        p0 = r0 - 4
        for r in range(4):
            for c in range(4):
                _swap_entry(a, b, i, r0 + r, r0 + c)
                _swap_entry(a, b, i, r0 + r, p0 + c)
                _swap_entry(a, b, i, p0 + r, r0 + c)
    for r in range(ROOT_SIZE):
        for c in range(ROOT_SIZE):
            _swap_entry(a, b, i, root_index(r, nq), root_index(c, nq))


@ti.func
def _swap_entry(a: ti.template(), b: ti.template(), i: ti.i32, r: ti.i32, c: ti.i32):
    x = a[i, r, c]
    a[i, r, c] = b[i, r, c]
    b[i, r, c] = x


@ti.func
def _nodes_root_to_tip(a: ti.template(), b: ti.template(), i: ti.i32, n_elem: ti.i32):
    """The re-solves' last sweep: x_k = g_k − G_k x_{k−1}, root to tip, the g_k in b[i]."""
    for k in range(1, n_elem + 1):
        r0 = node_base(k)
        p0 = r0 - 4
        for r in range(4):
            s = b[i, r0 + r]
            for m in range(4):
                s -= a[i, r0 + r, p0 + m] * b[i, p0 + m]
            b[i, r0 + r] = s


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
    _nodes_root_to_tip(a, b, i, n_elem)


INVERSE_SIZE_PER_NODE = 16
"""Entries of inv[i] per panel node k ≥ 1 (D̃_k⁻¹, 4 × 4 row-major, at 16 (k − 1)); the root
block's inverse (10 × 10 row-major, in root order) follows at 16 n_elem."""


def inverse_size(n_elem: int) -> int:
    """Entries per instance of the inverses field of :func:`store_block_inverses`."""
    return INVERSE_SIZE_PER_NODE * n_elem + ROOT_SIZE * ROOT_SIZE


@ti.func
def store_block_inverses(a: ti.template(), piv: ti.template(), inv: ti.template(), i: ti.i32,
                    n_elem: ti.i32, nq: ti.i32):
    """D̃_k⁻¹ of every node and the root block's inverse → inv[i], from the LUs that
    :func:`bordered_tridiagonal_factor` left in a[i] and piv[i]: the identity through the
    row exchanges, L and U in the order they were made (each column as the substitution
    would treat that unit vector), on local copies of the factors.

    With them :func:`bordered_tridiagonal_resolve_by_inverses` multiplies instead of
    substituting: the 4 × 4 and 10 × 10 triangular solves are chains of dependent
    operations with a division at every row, a matrix–vector product is independent rows —
    the re-solve ran 1.3–1.6× faster alone (docs/performance.md). They cost two to three
    re-solves, so the engine makes them only for factors that outlive their step
    (GeneralizedAlpha.newton_step). The work is done on local matrices: on the fields,
    every store could alias the factors' entries for LLVM, and the same arithmetic took
    9 µs instead of ≈ 3."""
    for k in range(1, n_elem + 1):
        r0 = node_base(k)
        lu = ti.Matrix.zero(ti.f64, 4, 4)
        e = ti.Matrix.identity(ti.f64, 4)
        for r in range(4):
            for c in range(4):
                lu[r, c] = a[i, r0 + r, r0 + c]
        for c in range(4):
            pc = piv[i, 4 * (k - 1) + c]
            if pc != c:
                for m in range(4):
                    tmp = e[c, m]
                    e[c, m] = e[pc, m]
                    e[pc, m] = tmp
            for r in range(c + 1, 4):
                for m in range(4):
                    e[r, m] = e[r, m] - lu[r, c] * e[c, m]
        for cc in range(4):
            c = 3 - cc
            for m in range(4):
                s = e[c, m]
                for u in range(c + 1, 4):
                    s -= lu[c, u] * e[u, m]
                e[c, m] = s / lu[c, c]
        e0 = INVERSE_SIZE_PER_NODE * (k - 1)
        for r in range(4):
            for m in range(4):
                inv[i, e0 + 4 * r + m] = e[r, m]
    lu = ti.Matrix.zero(ti.f64, ROOT_SIZE, ROOT_SIZE)
    e = ti.Matrix.identity(ti.f64, ROOT_SIZE)
    for r in range(ROOT_SIZE):
        for c in range(ROOT_SIZE):
            lu[r, c] = a[i, root_index(r, nq), root_index(c, nq)]
    for k in range(ROOT_SIZE):
        pk = piv[i, 4 * n_elem + k]
        if pk != k:
            for m in range(ROOT_SIZE):
                tmp = e[k, m]
                e[k, m] = e[pk, m]
                e[pk, m] = tmp
        for r in range(k + 1, ROOT_SIZE):
            for m in range(ROOT_SIZE):
                e[r, m] = e[r, m] - lu[r, k] * e[k, m]
    for kk in range(ROOT_SIZE):
        k = ROOT_SIZE - 1 - kk
        for m in range(ROOT_SIZE):
            s = e[k, m]
            for c in range(k + 1, ROOT_SIZE):
                s -= lu[k, c] * e[c, m]
            e[k, m] = s / lu[k, k]
    e0 = INVERSE_SIZE_PER_NODE * n_elem
    for r in range(ROOT_SIZE):
        for m in range(ROOT_SIZE):
            inv[i, e0 + ROOT_SIZE * r + m] = e[r, m]


@ti.func
def bordered_tridiagonal_resolve_by_inverses(a: ti.template(), inv: ti.template(), b: ti.template(),
                                             i: ti.i32, n_elem: ti.i32, nq: ti.i32):
    """:func:`bordered_tridiagonal_resolve` by products with the inverses that
    :func:`store_block_inverses` left in inv[i] (the factors in a[i] as the factorisation
    left them): tip to root g_k = D̃_k⁻¹ b_k and b_{k−1} −= O_{k−1,k} g_k, the root block's
    x by its inverse, then root to tip x_k = g_k − G_k x_{k−1}. The same solution to
    round-off (tests/kernels/test_linear_solver.py)."""
    for kk in range(n_elem):
        k = n_elem - kk
        r0 = node_base(k)
        p0 = r0 - 4
        e0 = INVERSE_SIZE_PER_NODE * (k - 1)
        g = ti.Vector.zero(ti.f64, 4)
        for r in ti.static(range(4)):
            s = 0.0
            for u in ti.static(range(4)):
                s += inv[i, e0 + 4 * r + u] * b[i, r0 + u]
            g[r] = s
        for r in ti.static(range(4)):
            b[i, r0 + r] = g[r]
            s = 0.0
            for u in ti.static(range(4)):
                s += a[i, p0 + r, r0 + u] * g[u]
            b[i, p0 + r] = b[i, p0 + r] - s
    e0 = INVERSE_SIZE_PER_NODE * n_elem
    y = ti.Vector.zero(ti.f64, ROOT_SIZE)
    for m in ti.static(range(ROOT_SIZE)):
        y[m] = b[i, root_index(m, nq)]
    for r in range(ROOT_SIZE):
        s = 0.0
        for c in ti.static(range(ROOT_SIZE)):
            s += inv[i, e0 + ROOT_SIZE * r + c] * y[c]
        b[i, root_index(r, nq)] = s
    _nodes_root_to_tip(a, b, i, n_elem)
