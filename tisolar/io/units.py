"""The unit and meaning of every column tisolar writes, from the declarations that define
them (parameter fields, output channels, metrics), for Parquet field metadata and plot axes."""
from __future__ import annotations

import functools

from ..channels import TABLE

__all__ = ["describe", "unit", "axis_label", "CHANNEL_UNITS"]

CHANNEL_UNITS = TABLE.units
"""Output channels and metric quantities: (unit, meaning), from :data:`tisolar.channels.CHANNELS`."""

_FIXED = {**{r.name: (r.unit, r.meaning) for r in TABLE.results},
    "instance": ("-", "instance number in the batch or study"), "model": ("-", "preset name"),
    "replicate_of": ("-", "the instance a noise-floor replicate repeats (−1: a member of the design)"),
    "attitude_max_after_settle": ("rad", "max |body θ| after settle_time"),
    "attitude_rms_after_settle": ("rad", "RMS body θ after settle_time"),
    "settling_time": ("s", "time after which |θ| stays below the threshold"),
    "settled": ("-", "settled by settle_by"), "tip_rms_after_settle": ("m", "RMS tip deflection after settle_time"),
    "angle_deg": ("deg", "angle around the sleeve, body frame"), "wear_depth": ("m", "wear depth"),
    "variable": ("-", "output channel (see its unit in the metadata's units)"),
    "value": ("per variable", "value of the channel named in `variable`"),
    # life studies (tisolar.life.mission)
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
                         ("max_abs_", "max |·| over every step of"), ("max_", "max of"),
                         ("peak_", "max |·| over each output interval of")):
        if column.startswith(prefix) and column[len(prefix):] in CHANNEL_UNITS:
            u, doc = CHANNEL_UNITS[column[len(prefix):]]
            return u, f"{what} {doc}"
    return _parameter(column)


def _parameter(column: str):
    import dataclasses

    from ..params.fields import ParamError
    from ..params.instance import DERIVED_ALIASES, resolve_path
    from ..params.sections import SECTION_TYPES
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
