"""Peer comparison: the same single instance in tisolar and in Exudyn (independent C++ code).

Shows: trajectories of two cases overlaid and their maximum differences.
  A. fixed joint on a clamped body: cantilevered panel under a prescribed thermal curvature
     history κ_T(t) = κ_ss (1 − exp(−(t − t_sun)/τ)) (t_sun = 1 s, τ = 2 s, a sharp sunrise);
  B. free spacecraft, ideal revolute joint + torsional spring (preload 0.75π) + BISTOP latch +
     PD controller on x, y, θ + the same thermal curvature (Model III / IJ-T with a sharper
     sunrise so that the latch is hit within the run).
  C. the clearance joint: CJ-M (manoeuvre, spring, latch, PD controller, Lankarani–Nikravesh
     contact with modified Coulomb friction), Exudyn's clearance joint built from its own items
     (tisolar.validation.peer_clearance): the deterministic phase (0–3 s, h = 2.5e-5 s: first
     contacts, impact peaks, pin path, slip, ∫F_N ds) and, with ``--stats``, the statistics of
     the chaotic phase over members (0–6 s, h = 5e-5 s: impacts, slip and ∫F_N ds per second,
     peak force, the per-millisecond force envelope), tisolar as one batch, Exudyn member by
     member.
Exudyn models the body with ObjectRigidBody2D, the panel with 8 ObjectANCFCable2D elements,
the hinge with ObjectJointRevolute2D, the controller with coordinate spring-dampers and the
spring + latch torque in one ObjectConnectorTorsionalSpringDamper with a torque user function
(``build="loads"``: as three state-dependent coordinate loads, the first build; both give the
same trajectories, tested); its generalized-α solver runs with the same h and ρ∞.

Command:
    pip install -e ".[peer]" && python studies/validation/exudyn_peer.py --out out/peer [--stats]
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

VERBOSE = 0
LOAD_SHIFT = 0.0   # Exudyn passes the step-end time to the pre-step function (measured: docs/validation.md)

from tisolar import InstanceParams, simulate
from tisolar.sim.thermal import steady_curvature
from tisolar.validation.peer_common import bistop, bistop_symbolic, solver_settings


def case_params(case: str, t_end: float) -> InstanceParams:
    thermal = {"thermal.load": "prescribed", "thermal.sunrise_time": 1.0, "thermal.time_constant": 2.0}
    if case == "A":
        return InstanceParams().replace({"body.fixed": True, "joint.kind": "fixed", "spring.enabled": False,
                                         "latch.enabled": False, "controller.enabled": False, **thermal})
    return InstanceParams().replace({"joint.kind": "ideal", **thermal})


def sunrise_times(count: int) -> list[float]:
    """The benchmarks' ``count`` sunrise times [s], 0.2 … 1.0 s evenly (case B's batch)."""
    return [0.2 + 0.8 * k / max(count - 1, 1) for k in range(count)]


def case_b_batch(n: int, t_end: float, spread: int = 8) -> list[InstanceParams]:
    """``n`` instances of case B, the sunrise cycling through :func:`sunrise_times` (spread) —
    the ideal-joint batch of benchmarks/vs_exudyn.py and benchmarks/step_cost.py."""
    sunrise = sunrise_times(spread)
    return [case_params("B", t_end).replace({"thermal.sunrise_time": sunrise[k % spread]}) for k in range(n)]


BUILDS = ("symbolic", "fast", "loads")
"""How the hinge's spring and latch and the thermal curvature enter Exudyn:

* ``symbolic`` — no Python in the time loop, as Exudyn's users build a model to be fast: the
  spring + latch torque as a *symbolic* user function (``exudyn.symbolic``, an expression tree
  Exudyn evaluates in C++) of one ObjectConnectorTorsionalSpringDamper between the body
  (MarkerBodyRigid at the hinge) and the panel's root node (MarkerNodeRigid); the uniform
  thermal curvature κ_T(t) as the couple EI·κ_T(t) between the root and tip nodes (a second
  such connector with a symbolic, time-only torque), which is the same load as a reference
  curvature κ_T in every element (the bending energy's cross term −EI κ_T ∫κ dx is EI κ_T
  times the tip's rotation relative to the root, as Exudyn's cable measures curvature: the
  two builds agree to 1e-10 m, tested); case A's clamped panel keeps the pre-step curvature;
* ``fast`` — the same connector with a Python springTorqueUserFunction, and κ_T by a Python
  pre-step function that sets each cable's referenceCurvature (issue 12's build; its Python
  calls made it 2.3× slower than ``symbolic`` alone (benchmarks/exudyn_builds.py) and 1.7× in
  benchmarks/vs_exudyn.py's scan at h = 8e-3 s, 2026-12-18);
* ``loads`` — three LoadCoordinate user functions on θ and the root slope with Exudyn's
  numerical load Jacobian (the first build, ~9× slower)."""


def run_exudyn(p: InstanceParams, t_end: float, h: float, build: str = "fast", solver: str = "dense"):
    import exudyn as exu
    from exudyn.itemInterface import (LoadCoordinate, MarkerBodyPosition, MarkerBodyRigid, MarkerNodeCoordinate,
                                      MarkerNodePosition, MarkerNodeRigid, NodePoint2DSlope1, NodePointGround,
                                      NodeRigidBody2D, ObjectANCFCable2D, ObjectConnectorCoordinate,
                                      ObjectConnectorCoordinateSpringDamper,
                                      ObjectConnectorTorsionalSpringDamper, ObjectGround,
                                      ObjectJointRevolute2D, ObjectRigidBody2D, SensorNode)
    if build not in BUILDS:
        raise ValueError(f"build = {build!r}: one of {BUILDS}")

    from exudyn.advancedUtilities import CreateSymbolicUserFunction
    keep = []      # the symbolic user functions: their expression trees must outlive the solve
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    mbs.AddObject(ObjectGround())
    n_ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    sp = p.section
    ne, length = p.panel.elem_count, p.panel.length
    l = length / ne
    hx, hy = p.body.hinge_x, p.body.hinge_y
    fixed = p.joint.kind == "fixed"

    n_body = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0, 0, 0]))
    o_body = mbs.AddObject(ObjectRigidBody2D(physicsMass=p.body.mass, physicsInertia=p.body.inertia,
                                             nodeNumber=n_body))
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[hx + k * l, hy, 1.0, 0.0]))
             for k in range(ne + 1)]
    cables = [mbs.AddObject(ObjectANCFCable2D(length=l, massPerLength=sp.rho_a,
                                              bendingStiffness=sp.ei, axialStiffness=sp.ea,
                                              nodeNumbers=[nodes[k], nodes[k + 1]]))
              for k in range(ne)]
    m_ground = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=j)) for j in range(3)]
    m_body = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_body, coordinate=j)) for j in range(3)]
    m_root = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=j)) for j in range(4)]
    if fixed:
        # clamped: body on the ground, root position and transverse slope held
        for j in range(3):
            mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[m_ground[j], m_body[j]]))
        for j in (0, 1, 3):
            mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[m_ground[0], m_root[j]]))
    else:
        mb = mbs.AddMarker(MarkerBodyPosition(bodyNumber=o_body, localPosition=[hx, hy, 0]))
        mn = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[0]))
        mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[mb, mn]))
        c = p.controller
        for j, on in enumerate((c.control_x, c.control_y, c.control_theta)):
            if c.enabled and on:
                mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_ground[j], m_body[j]],
                                                                    stiffness=c.kp, damping=c.kd))
        lat, spr = p.latch, p.spring
        if build == "symbolic":
            esym = exu.symbolic

            def connector_torque_symbolic(mbs_, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset):
                phi = 0.5 * math.pi + rotation
                torque = spr.stiffness * (spr.preload_angle - phi) if spr.enabled else esym.Real(0.0)
                if lat.enabled:
                    torque = torque + bistop_symbolic(phi, angularVelocity, lat, esym)
                return -torque

            keep.append(CreateSymbolicUserFunction(mbs, connector_torque_symbolic, "springTorqueUserFunction",
                                                   itemTypeName="ObjectConnectorTorsionalSpringDamper"))
            m_hinge = mbs.AddMarker(MarkerBodyRigid(bodyNumber=o_body, localPosition=[hx, hy, 0]))
            m_root_rigid = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0]))
            mbs.AddObject(ObjectConnectorTorsionalSpringDamper(markerNumbers=[m_hinge, m_root_rigid],
                                                               springTorqueUserFunction=keep[-1]))
        if build == "fast":
            # Δθ is the root slope's rotation relative to the body, so φ = π/2 + Δθ; the
            # connector applies −UF to the panel, so UF is minus the torque on the panel
            def connector_torque(mbs_, t, item, rotation, angular_velocity, stiffness, damping, offset):
                phi = 0.5 * math.pi + rotation
                torque = spr.stiffness * (spr.preload_angle - phi) if spr.enabled else 0.0
                if lat.enabled:
                    torque += bistop(phi, angular_velocity, lat)
                return -torque

            m_hinge = mbs.AddMarker(MarkerBodyRigid(bodyNumber=o_body, localPosition=[hx, hy, 0]))
            m_root_rigid = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0]))
            mbs.AddObject(ObjectConnectorTorsionalSpringDamper(markerNumbers=[m_hinge, m_root_rigid],
                                                               springTorqueUserFunction=connector_torque))

        def hinge_torque(mbs_, t):
            qb = mbs_.GetNodeOutput(n_body, exu.OutputVariableType.Coordinates)
            vb = mbs_.GetNodeOutput(n_body, exu.OutputVariableType.Coordinates_t)
            qn = mbs_.GetNodeOutput(nodes[0], exu.OutputVariableType.Coordinates)
            vn = mbs_.GetNodeOutput(nodes[0], exu.OutputVariableType.Coordinates_t)
            th, sx, sy = qb[2], 1.0 + qn[2], qn[3]
            r2 = sx * sx + sy * sy
            phi = 0.5 * math.pi + math.atan2(-math.sin(th) * sx + math.cos(th) * sy,
                                             math.cos(th) * sx + math.sin(th) * sy)
            phid = -vb[2] + (-sy * vn[2] + sx * vn[3]) / r2
            torque = spr.stiffness * (spr.preload_angle - phi) if spr.enabled else 0.0
            if lat.enabled:
                torque += bistop(phi, phid, lat)
            return torque, sx, sy, r2

        def load_theta(mbs_, t, load):
            return -hinge_torque(mbs_, t)[0]

        def load_sx(mbs_, t, load):
            tq, sx, sy, r2 = hinge_torque(mbs_, t)
            return -tq * sy / r2

        def load_sy(mbs_, t, load):
            tq, sx, sy, r2 = hinge_torque(mbs_, t)
            return tq * sx / r2

        if build == "loads":
            mbs.AddLoad(LoadCoordinate(markerNumber=m_body[2], loadUserFunction=load_theta))
            mbs.AddLoad(LoadCoordinate(markerNumber=m_root[2], loadUserFunction=load_sx))
            mbs.AddLoad(LoadCoordinate(markerNumber=m_root[3], loadUserFunction=load_sy))

    th_p = p.thermal
    kss = steady_curvature(p)

    def pre_step(mbs_, t):
        te = t + LOAD_SHIFT * h   # the load at the step-end time, as tisolar evaluates it
        kap = kss * (1 - math.exp(-(te - th_p.sunrise_time) / th_p.time_constant)) if te > th_p.sunrise_time else 0.0
        for o in cables:
            mbs_.SetObjectParameter(o, "referenceCurvature", kap)
        return True

    if build == "symbolic" and not fixed:
        def thermal_couple(mbs_, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset):
            te = t + LOAD_SHIFT * h
            ts = th_p.sunrise_time
            kap = esym.IfThenElse(te > ts, kss * (1 - esym.exp(-(te - ts) / th_p.time_constant)), esym.Real(0.0))
            return -sp.ei * kap     # the connector applies −UF to its second marker, the tip

        keep.append(CreateSymbolicUserFunction(mbs, thermal_couple, "springTorqueUserFunction",
                                               itemTypeName="ObjectConnectorTorsionalSpringDamper"))
        m_tip_rigid = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[-1]))
        mbs.AddObject(ObjectConnectorTorsionalSpringDamper(markerNumbers=[m_root_rigid, m_tip_rigid],
                                                           springTorqueUserFunction=keep[-1]))
    else:
        mbs.SetPreStepUserFunction(pre_step)
    s_tip = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Position))
    s_body = mbs.AddSensor(SensorNode(nodeNumber=n_body, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
    s_root = mbs.AddSensor(SensorNode(nodeNumber=nodes[0], storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    ss = solver_settings(exu, p, t_end, h, solver)
    # the spring/latch torques are state-dependent user loads: let Exudyn differentiate them
    # (2: positions and velocities; the latch damping is stiff on the slope coordinates)
    ss.timeIntegration.computeLoadsJacobian = 2 if build == "loads" and not fixed else 0
    ss.timeIntegration.verboseMode = VERBOSE
    ss.solution.sensors.writePeriod = 0.01
    t0 = time.perf_counter()
    mbs.SolveDynamic(ss, showHints=True)
    wall = time.perf_counter() - t0
    tip = mbs.GetSensorStoredData(s_tip)
    body = mbs.GetSensorStoredData(s_body)
    root = mbs.GetSensorStoredData(s_root)
    t = tip[:, 0]
    th = body[:, 3]
    sx, sy = 1.0 + root[:, 3], root[:, 4]
    phi = 0.5 * np.pi + np.arctan2(-np.sin(th) * sx + np.cos(th) * sy, np.cos(th) * sx + np.sin(th) * sy)
    return dict(t=t, tip_x=tip[:, 1], tip_y=tip[:, 2], body_theta=th, deploy_angle=phi, wall=wall)


def compare(case: str, t_end: float, h: float, out: Path) -> dict:
    p = case_params(case, t_end).replace({"integrator.dt": h})
    ours = simulate(p, t_end=t_end, output_dt=0.01)
    d = ours.instance(0)
    ex = run_exudyn(p, t_end, h)
    t = d["t"].to_numpy()
    res = {"case": case, "t_end": t_end, "h": h, "tisolar_wall_s": ours.wall_time, "exudyn_wall_s": ex["wall"]}
    for col in ("tip_y", "tip_x", "body_theta", "deploy_angle"):
        theirs = np.interp(t, ex["t"], ex[col])
        mine = d[col].to_numpy()
        res[f"max_abs_diff_{col}"] = float(np.max(np.abs(mine - theirs)))
        res[f"max_abs_{col}_tisolar"] = float(np.max(np.abs(mine - mine[0])))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    for ax, col, lab in zip(axes, ("tip_y", "body_theta", "deploy_angle"),
                            ("tip y [m]", "body rotation [rad]", "deployment angle [rad]")):
        ax.plot(t, d[col], lw=1.6, label="tisolar")
        ax.plot(ex["t"], ex[col], "--", lw=1.0, label="Exudyn 1.13")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle(f"case {case}: " + ("clamped panel, prescribed thermal curvature" if case == "A"
                                     else "free spacecraft, revolute + spring + latch + PD, thermal curvature"))
    fig.tight_layout()
    fig.savefig(out / f"peer_case_{case}.png", dpi=110)
    plt.close(fig)
    return res


def compare_clearance(out: Path, t_end: float = 3.0, h: float = 2.5e-5) -> dict:
    """Case C, deterministic phase: both codes on one CJ-M instance; figure peer_case_C.png."""
    from tisolar.validation.peer_clearance import compare_deterministic
    r = compare_deterministic(t_end, h)
    d, ex, s = r["tisolar"], r["exudyn"], r["summary"]
    t = r["t"]
    res = {"case": "C", "t_end": t_end, "h": h, "tisolar_wall_s": r["tisolar_wall"], "exudyn_wall_s": ex["wall"],
           "first_contact_tisolar": r["impacts_tisolar"][0][0], "first_contact_exudyn": r["impacts_exudyn"][0][0],
           "first_impacts_tisolar": r["impacts_tisolar"], "first_impacts_exudyn": r["impacts_exudyn"],
           "impacts_tisolar": int(s["impacts"]), "impacts_exudyn": int(ex["impacts"]),
           "slip_tisolar": float(s["slip_distance"]), "slip_exudyn": float(ex["slip"]),
           "normal_work_tisolar": float(s["normal_work"]), "normal_work_exudyn": float(ex["normal_work"]),
           "max_pin_diff_by_t": {f"{x:g}": float(r["pin_diff"][t <= x + 1e-12].max())
                                 for x in (0.1, 0.2, 0.5, 1.0, 2.0, 3.0) if x <= t_end + 1e-12},
           "body_theta_end": [float(d["body_theta"].iloc[-1]), float(ex["body_theta"][-1])]}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    c = r["params"].joint.clearance
    th = np.linspace(0, 2 * np.pi, 200)
    axes[0].plot(c * 1e3 * np.cos(th), c * 1e3 * np.sin(th), "k:", lw=0.6)
    axes[0].plot(d["pin_dx"] * 1e3, d["pin_dy"] * 1e3, lw=1.6, label="tisolar")
    axes[0].plot(ex["pin_dx"] * 1e3, ex["pin_dy"] * 1e3, "--", lw=0.9, label="Exudyn 1.13")
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("pin − sleeve, body x [mm]")
    axes[0].set_ylabel("body y [mm]")
    axes[0].legend(fontsize=8)
    win = (t >= 0.08) & (t <= 0.2)
    axes[1].plot(t[win], d["peak_contact_force"].to_numpy()[win], lw=1.6, label="tisolar")
    we = (ex["step_t"] >= 0.08) & (ex["step_t"] <= 0.2)
    axes[1].plot(ex["step_t"][we], ex["step_fn"][we], "--", lw=0.9, label="Exudyn 1.13")
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("normal force F_N, every step [N]")
    axes[1].legend(fontsize=8)
    axes[2].semilogy(t, np.maximum(r["pin_diff"], 1e-16))
    axes[2].set_xlabel("t [s]")
    axes[2].set_ylabel("|pin path tisolar − Exudyn| [m]")
    for a in axes:
        a.grid(alpha=0.3)
    fig.suptitle(f"case C: clearance joint (CJ-M), both codes at h = {h:g} s")
    fig.tight_layout()
    fig.savefig(out / "peer_case_C.png", dpi=110)
    plt.close(fig)
    return res


def clearance_statistics(out: Path, members: int = 8, t_end: float = 6.0, h: float = 5e-5, exudyn_runs=None) -> dict:
    """Case C, chaotic phase: per-member statistics in both codes and in tisolar under other
    solver settings, their means with Student-t intervals and a Welch test of each code
    difference, the deterministic phase's end (the first millisecond whose force envelope differs
    by 1 % between the codes); figure peer_case_C_statistics.png. ``exudyn_runs``: see
    tisolar.validation.peer_clearance.compare_statistics."""
    from scipy import stats

    from tisolar.validation.peer_clearance import STAT_METRICS, TISOLAR_VARIANTS, compare_statistics
    r = compare_statistics(members, t_end, h, exudyn_runs=exudyn_runs)
    env_o, env_e = r["envelopes"]
    t = (np.arange(env_o.shape[1]) + 1) * r["window"]
    apart = np.abs(env_o - env_e) > 0.01 * np.maximum(env_o, 1.0)
    diverge = float(min(t[np.argmax(a)] for a in apart if a.any())) if apart.any() else math.inf
    tq = stats.t.ppf(0.975, members - 1)
    sets = {"tisolar": r["tisolar"], **{f"tisolar, {k}": v for k, v in r["variants"].items()}, "Exudyn": r["exudyn"]}
    rows = {}
    for k in STAT_METRICS:
        b = np.array([m[k] for m in r["exudyn"]], float)
        rows[k] = {}
        for name, rs in sets.items():
            a = np.array([m[k] for m in rs], float)
            rows[k][name] = dict(mean=a.mean(), half=tq * a.std(ddof=1) / np.sqrt(members), members=a.tolist(),
                                 welch_p_vs_exudyn=float(stats.ttest_ind(a, b, equal_var=False).pvalue)
                                 if name != "Exudyn" else None)
    ks = stats.ks_2samp(env_o[env_o > 0], env_e[env_e > 0])
    res = {"case": "C statistics", "members": members, "t_end": t_end, "h": h, "deterministic_until_s": diverge,
           "metrics": rows, "envelope_ks_p": float(ks.pvalue), "tisolar_wall_s": r["tisolar_wall"],
           "exudyn_wall_s": r["exudyn_wall"], "variants": TISOLAR_VARIANTS}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(STAT_METRICS), figsize=(3.6 * len(STAT_METRICS), 3.6))
    names = list(sets)
    for ax, k in zip(axes, STAT_METRICS):
        for x, name in enumerate(names):
            v = rows[k][name]["members"]
            ax.scatter(np.full(len(v), x) + np.linspace(-0.12, 0.12, len(v)), v, s=8, alpha=0.6)
            ax.errorbar([x + 0.3], [rows[k][name]["mean"]], yerr=[rows[k][name]["half"]], fmt="ks", ms=3, capsize=3)
        ax.set_xticks(range(len(names)), [n.replace("tisolar, ", "tisolar\n") for n in names], fontsize=6)
        ax.set_title(k, fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"case C: {members} members (friction × (1 + 1e-6 k)) over 0–{t_end:g} s, h = {h:g} s; "
                 f"deterministic until {diverge:.3f} s; mean with its 95 % t-interval", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "peer_case_C_statistics.png", dpi=100)
    plt.close(fig)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/peer")
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--cases", default="A,B,C")
    ap.add_argument("--stats", action="store_true", help="case C's chaotic-phase statistics too (~40 min)")
    ap.add_argument("--members", type=int, default=8)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cases = [c.strip() for c in args.cases.split(",")]
    results = [compare(c, args.t_end, args.dt, out) for c in cases if c in ("A", "B")]
    if "C" in cases:
        results.append(compare_clearance(out))
    if args.stats:
        results.append(clearance_statistics(out, args.members))
    from tisolar.sim.provenance import provenance
    (out / "peer.json").write_text(json.dumps({"provenance": provenance(), "results": results}, indent=2,
                                              default=float))
    for r in results:
        print(json.dumps(r, indent=2, default=float))
    return results


if __name__ == "__main__":
    main()
