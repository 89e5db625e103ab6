"""The unit and meaning of every column tisolar writes, from the declarations that define
them (parameter fields, output channels, metrics), for Parquet field metadata and plot axes."""
from __future__ import annotations

import functools

__all__ = ["describe", "unit", "axis_label", "CHANNEL_UNITS"]

CHANNEL_UNITS = {
    "t": ("s", "time"), "body_x": ("m", "body x"), "body_y": ("m", "body y"), "body_theta": ("rad", "body rotation"),
    "body_y_rel": ("m", "body y minus the controller's reference"), "deploy_angle": ("rad", "deployment angle"),
    "spring_torque": ("N·m", "torsional spring torque"), "latch_torque": ("N·m", "latch (BISTOP) torque"),
    "control_force_x": ("N", "PD force, x"), "control_force_y": ("N", "PD force, y"),
    "control_torque": ("N·m", "PD torque"), "drive_force": ("N", "driving force F_M"),
    "tip_x": ("m", "panel tip x"), "tip_y": ("m", "panel tip y"),
    "tip_y_rel": ("m", "tip deflection relative to the hinge, body frame"),
    "thermal_curvature": ("1/m", "root element's thermal curvature κ_T"),
    "thermal_axial_strain": ("-", "root element's thermal strain ε_T"),
    "T_up_root": ("K", "upper face temperature, root element"), "T_low_root": ("K", "lower face temperature, root element"),
    "dT_root": ("K", "upper − lower face temperature, root element"),
    "T_up_mean": ("K", "upper face temperature, mean over elements"),
    "T_low_mean": ("K", "lower face temperature, mean over elements"),
    "dT_mean": ("K", "upper − lower face temperature, mean over elements"),
    "contact_force": ("N", "pin–sleeve normal force F_N"), "friction_force": ("N", "pin–sleeve friction force F_T"),
    "pin_dx": ("m", "pin centre − sleeve centre, body x"), "pin_dy": ("m", "pin centre − sleeve centre, body y"),
    "wear_depth_max": ("m", "deepest wear of the sleeve profile"),
    "impact_count": ("-", "contact onsets so far"),
    "normal_work": ("N·m", "∫F_N ds over the slip so far: the Archard integral (wear volume = K_W/H × it)"),
    "deploy_angle_dev": ("rad", "deployment angle − π/2"),
    "mechanical_energy": ("J", "kinetic + strain + spring + latch + contact potential energy"),
    "energy_residual": ("J", "E(t) − E(0) − work of the non-conservative loads (energy ledger)"),
}
"""Output channels and metric quantities: (unit, meaning)."""

_FIXED = {
    "instance": ("-", "instance number in the batch or study"), "model": ("-", "preset name"),
    "replicate_of": ("-", "the instance a noise-floor replicate repeats (−1: a member of the design)"),
    "status": ("-", "finished | failed"), "fail_reason": ("-", "why a failed instance stopped"),
    "fail_time": ("s", "time of failure"), "steps": ("-", "accepted steps"), "rejected_steps": ("-", "rejected steps"),
    "newton_iterations": ("-", "Newton iterations"), "newton_per_step": ("-", "Newton iterations per step"),
    "jacobian_factorizations": ("-", "iteration matrices factorised"), "impacts": ("-", "contact onsets"),
    "slip_distance": ("m", "accumulated pin–sleeve slip"), "max_wear_depth": ("m", "deepest wear of the sleeve"),
    "wear_peak_angle_deg": ("deg", "angle of the deepest wear, body frame"),
    "wear_volume": ("m³", "volume of the run's sleeve wear (profile over the arc and the hinge length)"),
    "normal_work": ("N·m", "∫F_N ds over the slip: the Archard integral (wear volume = K_W/H × it)"),
    "contact_damping_work": ("J", "work of the contact's Lankarani–Nikravesh damping on the system (≤ 0)"),
    "friction_work": ("J", "work of the pin–sleeve friction on the system (≤ 0)"),
    "latch_damping_work": ("J", "work of the latch's damping on the system (energy ledger)"),
    "controller_work": ("J", "work of the PD controller on the system (energy ledger)"),
    "drive_work": ("J", "work of the driving force on the system (energy ledger)"),
    "tip_load_work": ("J", "work of the tip load on the system (energy ledger)"),
    "thermal_work": ("J", "work of the time-varying thermal load, ∫∂U/∂t dt (energy ledger)"),
    "attitude_max_after_settle": ("rad", "max |body θ| after settle_time"),
    "attitude_rms_after_settle": ("rad", "RMS body θ after settle_time"),
    "settling_time": ("s", "time after which |θ| stays below the threshold"),
    "settled": ("-", "settled by settle_by"), "tip_rms_after_settle": ("m", "RMS tip deflection after settle_time"),
    "angle_deg": ("deg", "angle around the sleeve, body frame"), "wear_depth": ("m", "wear depth"),
    "variable": ("-", "output channel (see its unit in the metadata's units)"),
    "value": ("per variable", "value of the channel named in `variable`"),
    # life studies (tisolar.life)
    "update": ("-", "extrapolation update number"), "cycles_start": ("-", "duty cycles before the update"),
    "cycles_in_update": ("-", "duty cycles the update's cycle stands for"),
    "cycles_end": ("-", "duty cycles after the update"),
    "wear_depth_start": ("m", "deepest sleeve wear the update's cycle ran on"),
    "wear_depth_end": ("m", "deepest sleeve wear after the update (Archard's record)"),
    "contact_depth_start": ("m", "deepest wear of the profile the cycle's contact met (within the pin's curvature)"),
    "contact_depth": ("m", "wear depth within the pin's curvature (what the contact meets)"),
    "effective_clearance_start": ("m", "clearance + deepest wear the cycle's contact met"),
    "life_contact_depth": ("m", "deepest wear within the pin's curvature at the mission's end"),
    "cycle_wear_depth": ("m", "deepest wear of one duty cycle, smoothed (the extrapolated increment)"),
    "cycle_wear_depth_raw": ("m", "deepest wear of one duty cycle as simulated"),
    "contact_smoothing_deg": ("deg", "σ that kept the profile the cycle's contact met within the pin's curvature"),
    "mission_cycles": ("-", "duty cycles reached"), "updates": ("-", "extrapolation updates taken"),
    "life_status": ("-", "finished | failed | max_updates"),
    "life_wear_depth": ("m", "deepest sleeve wear over the mission"),
    "life_effective_clearance": ("m", "clearance + deepest contact depth at the mission's end"),
    "wear_rate_growth": ("-", "wear of the last duty cycle / the first"),
    "attitude_jitter_after_settle": ("rad", "standard deviation of body θ after settle_time"),
    "attitude_jitter_after_settle_first": ("rad", "σ of body θ after settle_time, first duty cycle"),
    "attitude_jitter_after_settle_last": ("rad", "σ of body θ after settle_time, last duty cycle"),
    "attitude_jitter_after_settle_growth": ("-", "attitude jitter σ(θ), last duty cycle / first"),
    "attitude_rms_after_settle_first": ("rad", "RMS body θ after settle_time, first duty cycle"),
    "attitude_rms_after_settle_last": ("rad", "RMS body θ after settle_time, last duty cycle"),
    "attitude_rms_after_settle_growth": ("-", "RMS body θ after settle_time, last duty cycle / first"),
    "max_abs_contact_force_first": ("N", "peak contact force, first duty cycle"),
    "max_abs_contact_force_last": ("N", "peak contact force, last duty cycle"),
    "max_abs_contact_force_growth": ("-", "peak contact force, last duty cycle / first"),
}


@functools.lru_cache(maxsize=4096)
def describe(column: str) -> tuple[str, str] | None:
    """(unit, meaning) of a column, or None for one tisolar did not define."""
    if column in _FIXED:
        return _FIXED[column]
    if column in CHANNEL_UNITS:
        return CHANNEL_UNITS[column]
    for prefix, what in (("final_", "final"), ("max_abs_late_", "late-window max |·| of"),
                         ("max_abs_", "max |·| over every step of"), ("max_", "max of")):
        if column.startswith(prefix) and column[len(prefix):] in CHANNEL_UNITS:
            u, doc = CHANNEL_UNITS[column[len(prefix):]]
            return u, f"{what} {doc}"
    return _parameter(column)


def _parameter(column: str):
    import dataclasses

    from .params.fields import ParamError
    from .params.instance import DERIVED_ALIASES, resolve_path
    from .params.sections import SECTION_TYPES
    if column in DERIVED_ALIASES:
        return "m", "radial clearance c = R_s − R_p (sets the sleeve radius)"
    try:
        sec, name = resolve_path(column)
    except ParamError:
        return None
    f = {f.name: f for f in dataclasses.fields(SECTION_TYPES[sec])}.get(name)
    if f is None:
        return None
    return f.metadata.get("unit", "-"), f.metadata.get("doc", "")


def unit(column: str) -> str:
    d = describe(column)
    return d[0] if d else ""


def axis_label(column: str) -> str:
    """``column [unit]`` for a plot axis (the unit where tisolar knows it)."""
    u = unit(column)
    return f"{column} [{u}]" if u else column
