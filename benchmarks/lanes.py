"""Instances in vector lanes, measured on the real step before it is built (issue 27, item 1).

The design notes' prototype (../shared/proto/simd_lanes.py) ran an ANCF-*like* axial force
3.0–3.4× faster with 4–8 instances as the lanes of ``ti.Vector``s. This benchmark asks the
same of the parts a stepping instance really spends its time in, on a state taken from a
running IJ-T-M batch:

* **the panel's residual** — the part of ``Assembly.panel`` a reused-matrix Newton iteration
  runs (``with_matrix = 0``): the 8 elements' exact-curvature forces at 5 Gauss points and the
  consistent mass times q̈, every formula in the order ``kernels/ancf.py`` writes it; in two
  lane forms: with matrix locals (the element's 8 coordinates and forces as 8 × L matrices,
  the shape coefficients as 4 × L) and *flat*, as the prototype is written (every value a lane
  vector, the element's forces summed in a small lane field);
* **the structured re-solve** — ``bordered_tridiagonal_resolve`` with the stored factors and
  pivots; the lane code reads the factors packed per instance, contiguous and lane-major
  (``packed_factors``: 3.9 KB instead of entries spread over the 14 KB matrix), its 4 × 4 and
  10 × 10 loops unrolled on constant offsets and every row exchange a ``ti.select``. Both it
  and "today" substitute through the LUs, as the engine does in the step that factorises (the
  engine's re-solve of factors that outlive their step multiplies by the blocks' inverses
  instead; ``profile_step.py`` times both);
* **the tangent and the factorisation** are not rewritten: with Jacobian reuse they run once
  per ~300 attempted steps here (the run's factorisations per step are printed), so their
  lanes would buy at most that share.

Each part runs as (a) today's code — the engine's own function, one instance per loop
iteration (since 2026-12-18 the engine's panel residual holds the panel's 8 elements as the
lanes of vectors, ``Assembly.panel_residual``; its element-by-element loop, the residual path
before, is timed beside it and the two compared bit for bit); (b) the lane code at L = 1 (the same source with one-lane vectors: what the
restructuring alone buys — the lane code unrolls the Gauss points and the element blocks,
which the engine does not, for its compile time); (c) the lane code at L = 4 and 8. The
variants alternate over --rounds rounds and each figure is the median; every lane result is
compared with (a) (0 = bit for bit). docs/performance.md puts the parts into a whole step with
``benchmarks/profile_step.py``'s shares.

Command:
    python benchmarks/lanes.py [--n 1024] [--repeat 30] [--rounds 5] [--lanes 4,8] [--a32 sqrt|pow]
"""

import argparse
import math
import os

import numpy as np


NODE_FACTOR_SIZE = 48
"""Packed entries per panel node k ≥ 1 (D̃_k's LU, G_k, O_{k−1,k}, 16 each, row-major)."""


def packed_factors(mat, ne, nq):
    """The structured factors left in each (ns × ns) matrix, packed contiguous per instance:
    node k ≥ 1 at 48 (k − 1), then the 10 × 10 root block (the lane re-solve's storage)."""
    n = mat.shape[0]
    out = np.zeros((n, NODE_FACTOR_SIZE * ne + 100))
    for k in range(1, ne + 1):
        r0, p0, b = 3 + 4 * k, 4 * k - 1, NODE_FACTOR_SIZE * (k - 1)
        for off, (rows, cols) in enumerate(((r0, r0), (r0, p0), (p0, r0))):
            out[:, b + 16 * off: b + 16 * off + 16] = mat[:, rows:rows + 4, cols:cols + 4].reshape(n, 16)
    root = list(range(7)) + [nq, nq + 1, nq + 2]
    out[:, NODE_FACTOR_SIZE * ne:] = mat[:, root][:, :, root].reshape(n, 100)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1024, help="instances (≤ the engine capacity, a multiple of every L)")
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=5, help="alternated rounds; the median is shown")
    ap.add_argument("--lanes", default="4,8")
    ap.add_argument("--a32", choices=("sqrt", "pow"), default="sqrt",
                    help="|r′|⁻³ in the lane code as the engine writes it, 1/(a√a), or as a ** -1.5 (pow, a "
                         "libm call, which LLVM does not vectorise; the engine's form before 2026-12-17; "
                         "then not bit for bit)")
    args = ap.parse_args(argv)
    import tisolar  # noqa: F401  (first: it names the Taichi in use, tisolar/sim/taichi_choice.py)
    import taichi as ti

    from tisolar import preset
    from tisolar.sim.engine import get_engine
    from tisolar.sim.integrator import MODE_STEP
    from tisolar.sim.kernels.ancf import GAUSS_W, GAUSS_XI
    from tisolar.sim.kernels.layout import node_base
    from profile_step import seconds_per_launch     # benchmarks/, this script's folder
    from tisolar.sim.kernels.linalg import ROOT_SIZE

    lanes = [int(x) for x in args.lanes.split(",")]
    cap = int(os.environ.get("TISOLAR_CAPACITY", "1024"))
    n = min(args.n, cap)                  # today's code runs on the engine's own fields
    params = [preset("IJ-T-M", {"thermal.sunrise_time": 0.03 * (k % 10),
                                "spring.preload_angle": (0.7 + 0.1 * (k % 7) / 7) * math.pi}) for k in range(n)]
    eng = get_engine(params)
    ig, st, ws, model = eng.integrator, eng.state, eng.workspace, eng.model
    ne, nq, ns = ig.n_elem, ig.nq, ig.ns
    ig.initialize()
    ig.advance(0.3)                       # a state in the middle of the sunrise and the drive
    h, t = 8e-3, 0.3
    s = h * h * 0.3                       # of the order of h²β: only the cost matters here
    factorisations = float(st.jac_count.to_numpy()[:n].sum())
    attempted = float(st.step_count.to_numpy()[:n].sum() + st.reject_count.to_numpy()[:n].sum())

    @ti.kernel
    def assemble_and_factor():
        for i in range(n):
            ig.assembly.assemble(i, t, 1.0, h * 0.5, s, s, 1.0, MODE_STEP, 1)
            ig.linear.factor(i)

    @ti.kernel
    def panel_today():
        # the residual path of a reused-matrix iteration: Assembly.panel_residual, the
        # panel's elements as the lanes of vectors
        for i in range(n):
            for r in range(ns):
                ws.rhs[i, r] = 0.0
            ig.assembly.panel_residual(i, s, 1.0)

    @ti.kernel
    def panel_element_loop():
        # the same rows element by element (Assembly.panel with with_matrix = 0, the engine's
        # residual path before 2026-12-18)
        for i in range(n):
            for r in range(ns):
                ws.rhs[i, r] = 0.0
            ig.assembly.panel(i, 1.0, s, s, 1.0, 0)

    @ti.kernel
    def resolve_today():
        for i in range(n):
            ig.linear.resolve(i)

    assemble_and_factor()
    q_np, acc_np = st.q.to_numpy()[:n, :nq], st.acc.to_numpy()[:n, :nq]
    load_np = ws.elem_load.to_numpy()[:n, :ne, :2].copy()
    fac_np, piv_np = packed_factors(st.mat.to_numpy()[:n], ne, nq), st.pivots.to_numpy()[:n]
    par = model.par.to_numpy()
    par_np = np.stack([par[k][:n] for k in ("elem_length", "ea", "ei", "rho_a")], axis=1)
    b_np = np.random.default_rng(1).standard_normal((n, ns))
    mass_pattern = model.mass_pattern.to_numpy()

    # ---------------------------------------------------------------- (b, c) lanes
    def lane_kernels(L):
        V = ti.types.vector(L, ti.f64)
        qv = ti.Vector.field(L, ti.f64, shape=(n // L, nq))
        av = ti.Vector.field(L, ti.f64, shape=(n // L, nq))
        lv = ti.Vector.field(L, ti.f64, shape=(n // L, ne, 2))
        rv = ti.Vector.field(L, ti.f64, shape=(n // L, ns))
        fv = ti.Vector.field(L, ti.f64, shape=(n // L, fac_np.shape[1]))
        pv = ti.Vector.field(L, ti.i32, shape=(n // L, piv_np.shape[1]))
        kv = ti.Vector.field(L, ti.f64, shape=(n // L, 4))
        gx, gw = GAUSS_XI, GAUSS_W
        mp = mass_pattern.tolist()

        fs = ti.Vector.field(L, ti.f64, shape=(n // L, 8))

        @ti.func
        def residual_rows(j, base, l, rho_a):
            """s·(the element's forces fs + its consistent mass × q̈) added to its 8 rows, in
            Assembly.panel's order (the mass entry ρA l P[k, m] scaled by l on slope rows)."""
            rl = rho_a * l
            for a in ti.static(range(8)):
                k, d = ti.static(a // 2, a % 2)
                r_a = s * fs[j, a]
                for b in ti.static(range(8)):
                    if ti.static(b % 2 == d):
                        m = ti.static(b // 2)
                        mkm = rl * mp[k][m]
                        if ti.static(k % 2 == 1):
                            mkm = mkm * l
                        else:
                            mkm = mkm * 1.0
                        if ti.static(m % 2 == 1):
                            mkm = mkm * l
                        else:
                            mkm = mkm * 1.0
                        r_a += s * mkm * av[j, base + b]
                rv[j, base + a] = rv[j, base + a] + r_a

        if args.a32 == "pow":
            @ti.func
            def inv_a32(a):
                return a ** -1.5
        else:
            @ti.func
            def inv_a32(a):
                return 1.0 / (a * ti.sqrt(a))    # as kernels/ancf.py writes it

        @ti.func
        def gauss_terms(rp0, rp1, rpp0, rpp1, ea, ei, eps_t, kap_t):
            """kernels/ancf.py's terms at a Gauss point from r′ and r″: (a^-3/2, the c2 of ∂κ,
            the axial and the bending stress resultants), in its order."""
            a = rp0 * rp0 + rp1 * rp1
            eps = 0.5 * (a - 1.0)
            g_cross = rp0 * rpp1 - rp1 * rpp0
            a32 = inv_a32(a)
            kappa = g_cross * a32
            c2 = -1.5 * g_cross * a32 / a
            return a32, c2, ea * (eps - eps_t), ei * (kappa - kap_t)

        @ti.kernel
        def panel_lanes():
            for j in range(n // L):
                for r in range(ns):
                    rv[j, r] = V(0.0)
                l = kv[j, 0]
                ea, ei, rho_a = kv[j, 1], kv[j, 2], kv[j, 3]
                for e in range(ne):
                    base = node_base(e)
                    eps_t = lv[j, e, 0]
                    kap_t = lv[j, e, 1]
                    ev = ti.Matrix.rows([qv[j, base + a] for a in ti.static(range(8))])
                    force = ti.Matrix.zero(ti.f64, 8, L)
                    for g in ti.static(range(5)):
                        xi = ti.static(gx[g])
                        w = gw[g] * l
                        # kernels/ancf.py's hermite_d1 and hermite_d2 at ξ, one row per coefficient
                        n1 = ti.Matrix.rows([(-6.0 * xi + 6.0 * xi ** 2) / l, V(1.0 - 4.0 * xi + 3.0 * xi ** 2),
                                             (6.0 * xi - 6.0 * xi ** 2) / l, V(3.0 * xi ** 2 - 2.0 * xi)])
                        n2 = ti.Matrix.rows([(-6.0 + 12.0 * xi) / l ** 2, (-4.0 + 6.0 * xi) / l,
                                             (6.0 - 12.0 * xi) / l ** 2, (6.0 * xi - 2.0) / l])
                        rp0, rp1, rpp0, rpp1 = V(0.0), V(0.0), V(0.0), V(0.0)
                        for k in ti.static(range(4)):
                            rp0 += n1[k, :] * ev[2 * k, :]
                            rp1 += n1[k, :] * ev[2 * k + 1, :]
                            rpp0 += n2[k, :] * ev[2 * k, :]
                            rpp1 += n2[k, :] * ev[2 * k + 1, :]
                        a32, c2, s_ax, s_b = gauss_terms(rp0, rp1, rpp0, rpp1, ea, ei, eps_t, kap_t)
                        for k in ti.static(range(4)):
                            da0 = 2.0 * n1[k, :] * rp0
                            da1 = 2.0 * n1[k, :] * rp1
                            dg0 = n1[k, :] * rpp1 - n2[k, :] * rp1
                            dg1 = -n1[k, :] * rpp0 + n2[k, :] * rp0
                            force[2 * k, :] += w * (s_ax * 0.5 * da0 + s_b * (a32 * dg0 + c2 * da0))
                            force[2 * k + 1, :] += w * (s_ax * 0.5 * da1 + s_b * (a32 * dg1 + c2 * da1))
                    for a in ti.static(range(8)):
                        fs[j, a] = force[a, :]
                    residual_rows(j, base, l, rho_a)

        @ti.kernel
        def panel_lanes_flat():
            # the prototype's style: every value a lane vector, no matrix locals, the element's
            # force summed in a small lane field (as the prototype's force field)
            for j in range(n // L):
                for r in range(ns):
                    rv[j, r] = V(0.0)
                l = kv[j, 0]
                ea, ei, rho_a = kv[j, 1], kv[j, 2], kv[j, 3]
                for e in range(ne):
                    base = node_base(e)
                    eps_t = lv[j, e, 0]
                    kap_t = lv[j, e, 1]
                    for a in ti.static(range(8)):
                        fs[j, a] = V(0.0)
                    for g in ti.static(range(5)):
                        xi = ti.static(gx[g])
                        w = gw[g] * l
                        n10 = (-6.0 * xi + 6.0 * xi ** 2) / l
                        n11 = V(1.0 - 4.0 * xi + 3.0 * xi ** 2)
                        n12 = (6.0 * xi - 6.0 * xi ** 2) / l
                        n13 = V(3.0 * xi ** 2 - 2.0 * xi)
                        n20 = (-6.0 + 12.0 * xi) / l ** 2
                        n21 = (-4.0 + 6.0 * xi) / l
                        n22 = (6.0 - 12.0 * xi) / l ** 2
                        n23 = (6.0 * xi - 2.0) / l
                        rp0, rp1, rpp0, rpp1 = V(0.0), V(0.0), V(0.0), V(0.0)
                        for k in ti.static(range(4)):
                            c1 = n10 if ti.static(k == 0) else n11 if ti.static(k == 1) else n12 if ti.static(k == 2) else n13
                            c2_ = n20 if ti.static(k == 0) else n21 if ti.static(k == 1) else n22 if ti.static(k == 2) else n23
                            rp0 += c1 * qv[j, base + 2 * k]
                            rp1 += c1 * qv[j, base + 2 * k + 1]
                            rpp0 += c2_ * qv[j, base + 2 * k]
                            rpp1 += c2_ * qv[j, base + 2 * k + 1]
                        a32, c2, s_ax, s_b = gauss_terms(rp0, rp1, rpp0, rpp1, ea, ei, eps_t, kap_t)
                        for k in ti.static(range(4)):
                            c1 = n10 if ti.static(k == 0) else n11 if ti.static(k == 1) else n12 if ti.static(k == 2) else n13
                            c2_ = n20 if ti.static(k == 0) else n21 if ti.static(k == 1) else n22 if ti.static(k == 2) else n23
                            da0 = 2.0 * c1 * rp0
                            da1 = 2.0 * c1 * rp1
                            dg0 = c1 * rpp1 - c2_ * rp1
                            dg1 = -c1 * rpp0 + c2_ * rp0
                            fs[j, 2 * k] = fs[j, 2 * k] + w * (s_ax * 0.5 * da0 + s_b * (a32 * dg0 + c2 * da0))
                            fs[j, 2 * k + 1] = fs[j, 2 * k + 1] + w * (s_ax * 0.5 * da1 + s_b * (a32 * dg1 + c2 * da1))
                    residual_rows(j, base, l, rho_a)

        @ti.func
        def exchange_lanes(x: ti.template(), c: ti.template(), p, n_rows: ti.template()):
            # linalg._exchange on the rows of an n_rows × L matrix, each lane its own p
            xc = x[c, :]
            new_c = xc
            for r in ti.static(range(c + 1, n_rows)):
                xr = x[r, :]
                hit = p == r
                new_c = ti.select(hit, xr, new_c)
                x[r, :] = ti.select(hit, xc, xr)
            x[c, :] = new_c

        @ti.kernel
        def resolve_lanes():
            # bordered_tridiagonal_resolve on the packed factors, each value a lane vector
            for j in range(n // L):
                for kk in range(ne):
                    k = ne - kk
                    r0 = node_base(k)
                    p0 = r0 - 4
                    base = NODE_FACTOR_SIZE * (k - 1)
                    x = ti.Matrix.rows([rv[j, r0 + m] for m in ti.static(range(4))])
                    for c in ti.static(range(4)):
                        exchange_lanes(x, c, pv[j, 4 * (k - 1) + c], 4)
                        for r in ti.static(range(c + 1, 4)):
                            x[r, :] = x[r, :] - (fv[j, base + 4 * r + c] * x[c, :])
                    for cc in ti.static(range(4)):
                        c = ti.static(3 - cc)
                        sv = x[c, :]
                        for u in ti.static(range(c + 1, 4)):
                            sv -= fv[j, base + 4 * c + u] * x[u, :]
                        x[c, :] = sv / fv[j, base + 5 * c]
                    for r in ti.static(range(4)):
                        sv = V(0.0)
                        for u in ti.static(range(4)):
                            sv += fv[j, base + 32 + 4 * r + u] * x[u, :]
                        rv[j, p0 + r] = rv[j, p0 + r] - sv
                    for m in ti.static(range(4)):
                        rv[j, r0 + m] = x[m, :]
                root = NODE_FACTOR_SIZE * ne
                y = ti.Matrix.rows([rv[j, ti.static(m if m < 7 else nq + m - 7)] for m in ti.static(range(ROOT_SIZE))])
                for k in ti.static(range(ROOT_SIZE)):
                    exchange_lanes(y, k, pv[j, 4 * ne + k], ROOT_SIZE)
                    for r in ti.static(range(k + 1, ROOT_SIZE)):
                        y[r, :] = y[r, :] - fv[j, root + ROOT_SIZE * r + k] * y[k, :]
                for kk in ti.static(range(ROOT_SIZE)):
                    k = ti.static(ROOT_SIZE - 1 - kk)
                    sv = y[k, :]
                    for c in ti.static(range(k + 1, ROOT_SIZE)):
                        sv -= fv[j, root + ROOT_SIZE * k + c] * y[c, :]
                    y[k, :] = sv / fv[j, root + (ROOT_SIZE + 1) * k]
                for m in ti.static(range(ROOT_SIZE)):
                    rv[j, ti.static(m if m < 7 else nq + m - 7)] = y[m, :]
                for k in range(1, ne + 1):
                    r0 = node_base(k)
                    p0 = r0 - 4
                    base = NODE_FACTOR_SIZE * (k - 1)
                    for r in ti.static(range(4)):
                        sv = rv[j, r0 + r]
                        for m in ti.static(range(4)):
                            sv -= fv[j, base + 16 + 4 * r + m] * rv[j, p0 + m]
                        rv[j, r0 + r] = sv

        def to_lanes(x):
            """(n, …) → (n/L, …, L): lane l of group j is instance j·L + l."""
            y = x.reshape((n // L, L) + x.shape[1:])
            return np.moveaxis(y, 1, -1).copy()

        def from_lanes(y):
            return np.moveaxis(y, -1, 1).reshape((n,) + y.shape[1:-1])

        qv.from_numpy(to_lanes(q_np[:, :nq]))
        av.from_numpy(to_lanes(acc_np[:, :nq]))
        lv.from_numpy(to_lanes(load_np[:, :ne, :2].copy()))
        fv.from_numpy(to_lanes(fac_np))
        pv.from_numpy(to_lanes(piv_np))
        kv.from_numpy(to_lanes(par_np))
        return dict(panel=panel_lanes, panel_flat=panel_lanes_flat, resolve=resolve_lanes,
                    set_b=lambda x: rv.from_numpy(to_lanes(x)), get_b=lambda: from_lanes(rv.to_numpy()))

    def timed(fn, before=None):
        return seconds_per_launch(fn, repeat=args.repeat, before=before) / n * 1e9     # ns per instance

    same = {}
    set_rhs = lambda: ws.rhs.from_numpy(np.pad(b_np, ((0, ws.rhs.shape[0] - n), (0, ws.rhs.shape[1] - ns))))  # noqa: E731
    panel_element_loop()
    ref_loop = ws.rhs.to_numpy()[:n]
    panel_today()
    ref_panel = ws.rhs.to_numpy()[:n]
    same[("element loop", "today")] = float(np.max(np.abs(ref_loop - ref_panel)))
    set_rhs()
    resolve_today()
    ref_solve = ws.rhs.to_numpy()[:n]
    variants = {("panel residual", "today"): (panel_today, None),
                ("element loop", "today"): (panel_element_loop, None),
                ("panel residual, flat", "today"): (panel_today, None),
                ("structured re-solve", "today"): (resolve_today, set_rhs)}
    for L in [1] + lanes:
        k = lane_kernels(L)
        k["panel"]()
        same[("panel residual", L)] = float(np.max(np.abs(k["get_b"]() - ref_panel)))
        k["set_b"](b_np)
        k["resolve"]()
        same[("structured re-solve", L)] = float(np.max(np.abs(k["get_b"]() - ref_solve)))
        variants[("panel residual", L)] = (k["panel"], None)
        k["panel_flat"]()
        same[("panel residual, flat", L)] = float(np.max(np.abs(k["get_b"]() - ref_panel)))
        variants[("panel residual, flat", L)] = (k["panel_flat"], None)
        variants[("structured re-solve", L)] = (k["resolve"], lambda k=k: k["set_b"](b_np))
    # the variants alternate, round after round, so that the machine's drifts hit them alike;
    # each figure is the median of its rounds
    per_round = {key: [] for key in variants}
    for _ in range(args.rounds):
        for key, (fn, before) in variants.items():
            per_round[key].append(timed(fn, before))
    rows = {key: float(np.median(v)) for key, v in per_round.items()}

    threads = os.cpu_count() or 1
    print(f"lanes on the real step parts: IJ-T-M, N = {n}, {threads} threads, Taichi {ti.__version__}, "
          f"f64; ns per instance (wall / N), max |lanes − today| over the batch")
    print(f"{'part':22s} {'today':>9s} " + " ".join(f"{'L=' + str(L):>18s}" for L in [1] + lanes))
    for part in ("panel residual", "panel residual, flat", "structured re-solve"):
        today = rows[(part, "today")]
        cells = [f"{rows[(part, L)]:8.1f} ({today / rows[(part, L)]:4.2f}×, {same[(part, L)]:.0e})" for L in [1] + lanes]
        print(f"{part:22s} {today:9.1f} " + " ".join(f"{c:>18s}" for c in cells))
    loop = rows[("element loop", "today")]
    print(f"the engine's panel residual, its elements as lanes (today) against its element loop: "
          f"{loop:.1f} → {rows[('panel residual', 'today')]:.1f} ns "
          f"({loop / rows[('panel residual', 'today')]:.2f}×, {same[('element loop', 'today')]:.0e})")
    print(f"factorisations per attempted step in the run that made the state: {factorisations / max(attempted, 1):.4f}")
    return rows, same


if __name__ == "__main__":
    main()
