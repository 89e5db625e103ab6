"""Peer case C: the clearance joint in Exudyn (an independent C++ multibody code), built from
Exudyn's own items, against tisolar on the same instance (docs/validation.md).

Exudyn model (optional extra ``pip install -e ".[peer]"``; exudyn is imported lazily):

- body: ``ObjectRigidBody2D``; panel: 8 ``ObjectANCFCable2D`` elements with the section's EA,
  EI, ρA (the element tisolar uses);
- clearance joint: an ``ObjectConnectorRigidBodySpringDamper`` between a rigid marker on the
  body at the hinge point (the sleeve centre; joint frame = body frame) and a rigid marker on
  the panel's root node (the pin), whose ``springForceTorqueUserFunction`` returns the
  Lankarani–Nikravesh normal force and the modified-Coulomb friction from the relative pin
  pose and velocity it is given, with the pin's friction moment R_p F_T; the connector applies
  that moment to both markers with opposite signs, so the sleeve's remaining −(R_s − R_p) F_T
  is a ``LoadTorqueVector`` on the body. The contact memory (in contact, δ̇⁻) is a
  ``NodeGenericData`` updated by the connector's ``postNewtonStepUserFunction`` after every
  step, as Exudyn's contact elements keep their active set; it also counts impacts and
  accumulates slip and ∫F_N ds (the Archard integral);
- spring + latch: one ``ObjectConnectorTorsionalSpringDamper`` with a torque user function;
  PD controller on x, y, θ: ``ObjectConnectorCoordinateSpringDamper``s, y's with a user
  function that tracks the rigid manoeuvre (controller.reference = "maneuver"); drive:
  ``LoadForceVector`` with a user function, eq (62);
- index-3 generalized-α with the same ρ∞ and a fixed step h in both codes.

The formulas of the user functions are written here from the paper's equations (55)–(58)
and docs/clearance.md, not taken from tisolar's kernels.
"""
from __future__ import annotations

import math
import time

import numpy as np

__all__ = ["clearance_params", "run_exudyn_clearance", "run_tisolar_clearance", "drive_force",
           "rigid_maneuver", "compare_deterministic", "first_impacts", "compare_statistics", "ensemble_members",
           "STAT_METRICS"]


def clearance_params(**overrides):
    """The peer instance: CJ-M (ideal body, clearance joint, spring, latch, PD controller,
    the manoeuvre's drive), fixed steps, Newton to 1e-13: at steps of 1e-5 s the default 1e-10
    (of max|q| ≈ 8 m) leaves velocity errors of ~(γ/βh)·8e-10 ≈ 6e-5 m/s, the size of the slip
    speeds, and inflated the slip by 6 % (docs/validation.md)."""
    from ..params import preset
    return preset("CJ-M", {"integrator.adaptive": False, "integrator.newton_tol": 1e-13, **overrides})


def drive_force(t: float, fm: float, ramp: float, hold_end: float) -> float:
    """Eq (62) [N]."""
    def u(s):
        return s * s / (ramp * ramp) * (3.0 - 2.0 * s / ramp)
    if t <= 0.0:
        return 0.0
    if t <= ramp:
        return fm * u(t)
    if t <= hold_end:
        return fm
    if t <= hold_end + ramp:
        return fm * (1.0 - u(t - hold_end))
    return 0.0


def rigid_maneuver(t: float, fm: float, ramp: float, hold_end: float, mass: float) -> tuple[float, float]:
    """Displacement [m] and velocity [m/s] of a rigid mass under eq (62), by quadrature of the
    force (an independent route to tisolar's closed form)."""
    from scipy.integrate import quad
    if t <= 0.0:
        return 0.0, 0.0
    knots = [k for k in (ramp, hold_end, hold_end + ramp) if k < t]
    v = quad(lambda s: drive_force(s, fm, ramp, hold_end), 0.0, t, points=knots or None, epsabs=1e-13)[0]
    # y(t) = ∫₀ᵗ (t − s) F(s) ds
    y = quad(lambda s: (t - s) * drive_force(s, fm, ramp, hold_end), 0.0, t, points=knots or None, epsabs=1e-13)[0]
    return y / mass, v / mass


def _maneuver_table(p, t_end: float, h: float):
    """The rigid manoeuvre at every step end (tabulated once: quadrature per call is slow)."""
    d = p.drive
    mass = p.body.mass + p.panel_mass
    times = np.arange(0.0, t_end + 2 * h, h)
    yv = np.array([rigid_maneuver(t, d.force_amplitude, d.ramp_time, d.hold_end, mass) for t in times])
    return times, yv


def contact_law(d_body, v_body, omega_rel, omega_b, on, v_imp, j):
    """Eqs (55)–(58) on the body-frame eccentricity d, its rate v (both body frame), the pin's
    rotation rate relative to the body and the body's own: (F_N, F_T, δ, δ̇, v_t, n, t, v⁻)."""
    c = j.sleeve_radius - j.pin_radius
    dist = math.hypot(d_body[0], d_body[1])
    n = (d_body[0] / dist, d_body[1] / dist) if dist > 0 else (1.0, 0.0)
    t = (-n[1], n[0])
    delta = dist - c
    ddot = n[0] * v_body[0] + n[1] * v_body[1]
    # contact-point slip: (ṙ_j − ṙ_i)·t + ω_p R_p − ω_b R_s with ω_p = ω_rel + ω_b
    vt = t[0] * v_body[0] + t[1] * v_body[1] + omega_rel * j.pin_radius - omega_b * c
    v0 = v_imp if on else max(ddot, j.min_impact_velocity)
    fn = 0.0
    if delta > 0.0:
        fn = max(j.effective_stiffness * delta ** j.contact_exponent
                 * (1.0 + 0.75 * (1.0 - j.restitution ** 2) * ddot / v0), 0.0)
    va = abs(vt)
    cd = 0.0 if va <= j.friction_v0 else (1.0 if va >= j.friction_v1 else (va - j.friction_v0) / (j.friction_v1 - j.friction_v0))
    ft = -j.friction_coefficient * cd * fn * math.copysign(1.0, vt) if vt != 0 else 0.0
    return fn, ft, delta, ddot, vt, n, t, v0


def run_exudyn_clearance(p, t_end: float, h: float, *, record_every: int = 1, verbose: int = 0) -> dict:
    """Simulate the peer instance ``p`` (CJ-M-like InstanceParams) in Exudyn with fixed steps h:
    per recorded step t, pin_dx/pin_dy (body frame), contact force, body θ, tip y; and the
    totals (impacts, slip, normal work) and per-step contact force."""
    import exudyn as exu
    from exudyn.itemInterface import (LoadForceVector, LoadTorqueVector, MarkerBodyRigid, MarkerNodeCoordinate,
                                      MarkerNodeRigid, NodeGenericData, NodePoint2DSlope1, NodePointGround,
                                      NodeRigidBody2D, ObjectANCFCable2D, ObjectConnectorCoordinateSpringDamper,
                                      ObjectConnectorRigidBodySpringDamper, ObjectConnectorTorsionalSpringDamper,
                                      ObjectGround, ObjectRigidBody2D, SensorNode)
    from .peer_common import bistop, solver_settings
    j, sp, ctl, lat, spr, drv = p.joint, p.section, p.controller, p.latch, p.spring, p.drive
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    mbs.AddObject(ObjectGround())
    n_ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    ne, length = p.panel.elem_count, p.panel.length
    l = length / ne
    hx, hy = p.body.hinge_x, p.body.hinge_y
    n_body = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0, 0, 0]))
    o_body = mbs.AddObject(ObjectRigidBody2D(physicsMass=p.body.mass, physicsInertia=p.body.inertia, nodeNumber=n_body))
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[hx + k * l, hy, 1.0, 0.0])) for k in range(ne + 1)]
    for k in range(ne):
        mbs.AddObject(ObjectANCFCable2D(length=l, massPerLength=sp.rho_a, bendingStiffness=sp.ei,
                                        axialStiffness=sp.ea, nodeNumbers=[nodes[k], nodes[k + 1]]))
    m_ground = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=k)) for k in range(3)]
    m_body = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_body, coordinate=k)) for k in range(3)]
    m_hinge = mbs.AddMarker(MarkerBodyRigid(bodyNumber=o_body, localPosition=[hx, hy, 0]))
    m_root = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0]))
    m_body_rigid = mbs.AddMarker(MarkerBodyRigid(bodyNumber=o_body, localPosition=[0, 0, 0]))

    # ---- PD controller: x, θ hold; y tracks the rigid manoeuvre
    times, yv = _maneuver_table(p, t_end, h)

    def y_reference(t):
        k = int(round(t / h))
        if abs(k * h - t) < 1e-9 * h and 0 <= k < len(times):
            return yv[k]
        return np.array(rigid_maneuver(t, drv.force_amplitude, drv.ramp_time, drv.hold_end, p.body.mass + p.panel_mass))

    def ctrl_y(mbs_, t, item, displacement, velocity, stiffness, damping, offset):
        yr, vr = y_reference(t) if (drv.enabled and ctl.reference == "maneuver") else (0.0, 0.0)
        return stiffness * (displacement - yr) + damping * (velocity - vr)
    if ctl.enabled:
        for k, on in enumerate((ctl.control_x, ctl.control_y, ctl.control_theta)):
            if on:
                mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
                    markerNumbers=[m_ground[k], m_body[k]], stiffness=ctl.kp, damping=ctl.kd,
                    springForceUserFunction=ctrl_y if k == 1 else 0))

    # ---- drive, eq (62)
    if drv.enabled:
        mbs.AddLoad(LoadForceVector(markerNumber=m_body_rigid, loadVector=[0, 0, 0],
                                    loadVectorUserFunction=lambda mbs_, t, lv: [0.0, drive_force(
                                        t, drv.force_amplitude, drv.ramp_time, drv.hold_end), 0.0]))

    # ---- spring + latch on the relative rotation (φ = π/2 + Δθ)
    def hinge_torque(mbs_, t, item, rotation, angular_velocity, stiffness, damping, offset):
        phi = 0.5 * math.pi + rotation
        torque = spr.stiffness * (spr.preload_angle - phi) if spr.enabled else 0.0
        if lat.enabled:
            torque += bistop(phi, angular_velocity, lat)
        return -torque
    mbs.AddObject(ObjectConnectorTorsionalSpringDamper(markerNumbers=[m_hinge, m_root],
                                                       springTorqueUserFunction=hinge_torque))

    # ---- the clearance joint
    n_data = mbs.AddNode(NodeGenericData(initialCoordinates=[0.0, 0.0], numberOfDataCoordinates=2))
    totals = dict(impacts=0, slip=0.0, normal_work=0.0, first_contact=math.nan)
    history = dict(t=[], fn=[], slip=[])

    def body_omega(mbs_):
        return mbs_.GetNodeOutput(n_body, exu.OutputVariableType.Coordinates_t)[2]

    def contact_uf(mbs_, t, item, displacement, rotation, velocity, angular_velocity, stiffness, damping,
                   rot0, rot1, offset):
        data = mbs_.GetNodeOutput(n_data, exu.OutputVariableType.Coordinates)
        fn, ft, _delta, _dd, _vt, n, tt, _v0 = contact_law(displacement, velocity, angular_velocity[2],
                                                            body_omega(mbs_), data[0] > 0.5, data[1], j)
        f_pin = (-fn * n[0] + ft * tt[0], -fn * n[1] + ft * tt[1])
        # the connector applies −f and −m to the pin (marker 1), +f and +m to the sleeve
        return [-f_pin[0], -f_pin[1], 0.0, 0.0, 0.0, -j.pin_radius * ft]

    def sleeve_extra_torque(mbs_, t, lv):
        # the sleeve's friction moment is −R_s F_T; the connector gave it −R_p F_T
        out = mbs_.GetObjectOutput(o_clear, exu.OutputVariableType.TorqueLocal)
        ft = -out[2] / j.pin_radius
        return [0.0, 0.0, -(j.sleeve_radius - j.pin_radius) * ft]

    def post_newton(mbs_, t, item, data, displacement, rotation, velocity, angular_velocity, stiffness, damping,
                    rot0, rot1, offset):
        on, v_imp = data[0] > 0.5, data[1]
        fn, ft, delta, ddot, vt, _n, _t, _v0 = contact_law(displacement, velocity, angular_velocity[2],
                                                            body_omega(mbs_), on, v_imp, j)
        if delta > 0.0:
            if not on:
                on, v_imp = True, max(ddot, j.min_impact_velocity)
                totals["impacts"] += 1
                if not totals["first_contact"] == totals["first_contact"]:
                    totals["first_contact"] = t
            slip = abs(vt) * h
            totals["slip"] += slip
            if fn > 0.0:
                totals["normal_work"] += fn * slip
        else:
            on = False
        history["t"].append(t)
        history["fn"].append(fn)
        history["slip"].append(abs(vt) * h if delta > 0.0 else 0.0)
        return [0.0, -1.0, 1.0 if on else 0.0, v_imp]

    o_clear = mbs.AddObject(ObjectConnectorRigidBodySpringDamper(
        markerNumbers=[m_hinge, m_root], nodeNumber=n_data, springForceTorqueUserFunction=contact_uf,
        postNewtonStepUserFunction=post_newton))
    mbs.AddLoad(LoadTorqueVector(markerNumber=m_body_rigid, loadVector=[0, 0, 0],
                                 loadVectorUserFunction=sleeve_extra_torque))

    s_body = mbs.AddSensor(SensorNode(nodeNumber=n_body, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
    s_root = mbs.AddSensor(SensorNode(nodeNumber=nodes[0], storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Coordinates))
    s_tip = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    ss = solver_settings(exu, p, t_end, h)
    ss.timeIntegration.discontinuous.maxIterations = 1     # the memory is updated after the step, as tisolar does
    ss.timeIntegration.verboseMode = verbose
    ss.solution.sensors.writePeriod = h * record_every
    t0 = time.perf_counter()
    mbs.SolveDynamic(ss, showHints=True)
    wall = time.perf_counter() - t0
    body = mbs.GetSensorStoredData(s_body)
    root = mbs.GetSensorStoredData(s_root)
    tip = mbs.GetSensorStoredData(s_tip)
    th = body[:, 3]
    dx = root[:, 1] + hx - body[:, 1]
    dy = root[:, 2] + hy - body[:, 2]
    c, s = np.cos(th), np.sin(th)
    pin_dx = c * dx + s * dy - hx
    pin_dy = -s * dx + c * dy - hy
    return dict(t=body[:, 0], body_theta=th, pin_dx=pin_dx, pin_dy=pin_dy, tip_y=tip[:, 2],
                step_t=np.array(history["t"]), step_fn=np.array(history["fn"]), step_slip=np.array(history["slip"]),
                wall=wall, **totals)


def run_tisolar_clearance(params, t_end: float, h: float, *, output_dt: float | None = None):
    """tisolar on the same instances with fixed steps h: the result, outputs every step."""
    from ..sim.runner import simulate
    params = params if isinstance(params, list) else [params]
    return simulate([q.replace({"integrator.dt": h}) for q in params], t_end=t_end, output_dt=output_dt or h)


def first_impacts(t: np.ndarray, fn: np.ndarray, count: int = 5) -> list[tuple[float, float, float]]:
    """(onset time, peak force, duration) of the first ``count`` contacts of a per-step force."""
    on = fn > 0
    starts = np.flatnonzero(on & ~np.concatenate([[False], on[:-1]]))
    out = []
    for s in starts[:count]:
        e = s
        while e < len(fn) and on[e]:
            e += 1
        out.append((float(t[s]), float(fn[s:e].max()), float(t[min(e, len(t) - 1)] - t[s])))
    return out


def compare_deterministic(t_end: float = 1.0, h: float = 2.5e-5, **overrides) -> dict:
    """Both codes on one instance over the deterministic phase: the first contacts' onset times
    and peaks, and the pin path's difference over time (until the trajectories separate)."""
    p = clearance_params(**overrides)
    ours = run_tisolar_clearance(p, t_end, h)
    d = ours.instance(0)
    ex = run_exudyn_clearance(p, t_end, h)
    t = d["t"].to_numpy()
    pin = np.hypot(d["pin_dx"].to_numpy() - np.interp(t, ex["t"], ex["pin_dx"]),
                   d["pin_dy"].to_numpy() - np.interp(t, ex["t"], ex["pin_dy"]))
    fn_ours = d["peak_contact_force"].to_numpy()
    return dict(params=p, tisolar=d, exudyn=ex, t=t, pin_diff=pin,
                impacts_tisolar=first_impacts(t, fn_ours), impacts_exudyn=first_impacts(ex["step_t"], ex["step_fn"]),
                summary=ours.summary.iloc[0], tisolar_wall=ours.wall_time)


STAT_METRICS = ("impacts_per_s", "slip_per_s", "normal_work_per_s", "peak_force", "mean_envelope_peak")
"""Per-member statistics of the chaotic phase compared between the codes: contact onsets per
second, slip per second [m/s], ∫F_N ds per second [N·m/s] (the wear volume rate over K_W/H), the
run's peak force [N] and the mean of the per-millisecond force envelope over the milliseconds
with contact [N]."""


def ensemble_members(members: int, **overrides):
    """Members that differ by 1e-6 in the friction coefficient: identical in the deterministic
    phase, independent samples of the chaotic one."""
    base = clearance_params(**overrides)
    return [base.replace({"joint.friction_coefficient": base.joint.friction_coefficient * (1 + 1e-6 * k)})
            for k in range(members)]


def _envelope(t, fn, t_end, window):
    """max F_N over each window (t − window, t] of a per-step history."""
    edges = np.arange(0.0, t_end + 0.5 * window, window)
    idx = np.clip(np.searchsorted(edges, t, side="left") - 1, 0, len(edges) - 2)
    env = np.zeros(len(edges) - 1)
    np.maximum.at(env, idx, fn)
    return env


def _member_stats(impacts, slip, normal_work, envelope, t_span):
    hit = envelope[envelope > 0]
    return dict(impacts_per_s=impacts / t_span, slip_per_s=slip / t_span, normal_work_per_s=normal_work / t_span,
                peak_force=float(envelope.max()), mean_envelope_peak=float(hit.mean()) if len(hit) else math.nan)


TISOLAR_VARIANTS = {"full Newton": {"integrator.jacobian_reuse": False},
                    "Newton 1e-10": {"integrator.newton_tol": 1e-10}}
"""tisolar's own ensembles under other solver settings beside the compared one (Newton to 1e-13
with Jacobian reuse): how much the chaotic phase's statistics move with the solve itself."""


def compare_statistics(members: int = 8, t_end: float = 4.0, h: float = 5e-5, window: float = 1e-3,
                       exudyn_runs=None, **overrides) -> dict:
    """The chaotic phase's statistics in both codes over ``members`` members (tisolar as one batch,
    Exudyn member by member), per member :data:`STAT_METRICS` over [0, t_end]: {"tisolar": rows,
    "exudyn": rows, "variants": {name: rows} (:data:`TISOLAR_VARIANTS`), "envelopes": per-code
    per-window peaks (members × windows), walls}. ``exudyn_runs``: the "exudyn" rows, envelopes and
    wall of an earlier call with the same arguments (the Exudyn runs take ~10 min a member)."""
    params = ensemble_members(members, **overrides)

    def tisolar_rows(ps):
        res = run_tisolar_clearance(ps, t_end, h, output_dt=window)
        s, ts = res.summary, res.timeseries
        rows, env = [], []
        for k in range(members):
            e = ts.loc[ts["instance"] == k, "peak_contact_force"].to_numpy()[1:]
            env.append(e)
            rows.append(_member_stats(s.loc[k, "impacts"], s.loc[k, "slip_distance"], s.loc[k, "normal_work"], e, t_end))
        return rows, np.array(env), res.wall_time
    ours, env_o, wall_o = tisolar_rows(params)
    variants = {name: tisolar_rows([p.replace(v) for p in params])[0] for name, v in TISOLAR_VARIANTS.items()}
    if exudyn_runs is None:
        theirs, env_e, walls = [], [], []
        for p in params:
            ex = run_exudyn_clearance(p, t_end, h, record_every=max(1, int(round(window / h))))
            e = _envelope(ex["step_t"], ex["step_fn"], t_end, window)
            env_e.append(e)
            theirs.append(_member_stats(ex["impacts"], ex["slip"], ex["normal_work"], e, t_end))
            walls.append(ex["wall"])
        exudyn_runs = dict(exudyn=theirs, envelopes_exudyn=np.array(env_e), exudyn_wall=float(np.sum(walls)))
    return dict(tisolar=ours, variants=variants, exudyn=exudyn_runs["exudyn"],
                envelopes=(env_o, np.asarray(exudyn_runs["envelopes_exudyn"])), tisolar_wall=wall_o,
                exudyn_wall=exudyn_runs["exudyn_wall"], members=members, t_end=t_end, h=h, window=window)


def case_peer_clearance(ctx):
    """Records of peer case C over the deterministic phase (CJ-M, 0–1 s, h = 2.5e-5 s in both
    codes): the first contact's time and peak, the contact onsets, the pin path, the slip and
    ∫F_N ds. Needs the optional Exudyn (``pip install -e ".[peer]"``); without it, no records."""
    import importlib.util

    from .records import Record
    if importlib.util.find_spec("exudyn") is None:
        print("validate: peer_clearance skipped (Exudyn not installed: pip install -e '.[peer]')", flush=True)
        return []
    t_end, h = 1.0, 2.5e-5
    r = compare_deterministic(t_end, h)
    ctx["peer_clearance"] = r
    s, ex = r["summary"], r["exudyn"]
    c = r["params"].joint.clearance
    (t_o, f_o, _), (t_e, f_e, _) = r["impacts_tisolar"][0], r["impacts_exudyn"][0]
    same = "both codes at the same fixed step, the same generalized-α (ρ∞ = 0.9) and Newton far below the motion"
    return [
        Record("peer_clearance_first_contact_time", t_o, t_e, h / t_e, "s",
               f"Exudyn's first contact onset (RigidBodySpringDamper user function, h = {h:g} s)",
               f"one step: onsets are detected at step ends; {same}"),
        Record("peer_clearance_first_impact_peak", f_o, f_e, 1e-6, "N",
               "Exudyn's peak normal force of the first impact",
               "measured 5e-9 (the first five impacts over 0–3 s: ≤ 1.4e-6); F ∝ δ^1.5 amplifies the codes' "
               "Newton tolerances on a 1e-7 m penetration"),
        Record("peer_clearance_impacts", float(s["impacts"]), float(ex["impacts"]), 0.0, "-",
               f"Exudyn's contact onsets over 0–{t_end:g} s", "the deterministic phase: the same impacts, counted exactly"),
        Record("peer_clearance_pin_path", float(np.max(r["pin_diff"])) / c, 0.0, 1e-5, "-",
               f"max |pin path tisolar − Exudyn| over 0–{t_end:g} s / the clearance c = {c:g} m",
               "measured 9.2e-7 (1.8e-10 m; unchanged to 3 s): the two Newton solves differ at the 1e-13 "
               "level and the impacts amplify it; 1e-5 is 2 nm"),
        Record("peer_clearance_slip", float(s["slip_distance"]), float(ex["slip"]), 2e-5, "m",
               f"Exudyn's accumulated pin–sleeve slip over 0–{t_end:g} s",
               "measured 1.6e-6 (0–3 s: 1.7e-5). Slip integrates |v_t| over contact; at 2.5e-5 s steps "
               "tisolar's default Newton tolerance 1e-10 inflated it by 6 % (docs/validation.md)"),
        Record("peer_clearance_normal_work", float(s["normal_work"]), float(ex["normal_work"]), 3e-5, "N·m",
               f"Exudyn's ∫F_N ds (the Archard integral) over 0–{t_end:g} s",
               "measured 2.4e-6 (0–3 s: 2.2e-5); as the slip"),
    ]


PEER_CASES = {"peer_clearance": case_peer_clearance}
"""Validation cases that need the optional peer code (skipped, no records, without it)."""
