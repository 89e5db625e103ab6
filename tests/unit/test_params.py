"""Parameters: defaults from the paper, derived section properties, presets, errors that name things."""
import math

import pandas as pd
import pytest

from tisolar.params import (InstanceParams, ParamError, instances_from_table, preset,
                            preset_names, section_properties)
from tisolar.sim.thermal import section_thermal_loads, steady_state


def test_paper_defaults():
    p = InstanceParams()
    assert p.body.mass == 2000.0 and p.body.inertia == pytest.approx(2000 * 2 / 12)
    assert p.panel.elem_count == 8 and p.panel.length == 8.0
    assert (p.joint.pin_radius, p.joint.sleeve_radius) == (0.01, 0.0102)
    assert p.spring.stiffness == 0.075 and p.spring.preload_angle == pytest.approx(0.75 * math.pi)
    assert (p.controller.kp, p.controller.kd) == (1000.0, 200.0)
    assert p.drive.force_amplitude == 1017.5
    assert math.degrees(p.latch.angle_lower) == pytest.approx(89.5)
    assert math.degrees(p.latch.damping_depth) == pytest.approx(0.1)


def test_section_properties_from_layers():
    sp = section_properties(InstanceParams().panel)
    b, hf, hc, ef, ec = 2.0, 2.54e-4, 0.0254, 6.89e10, 4.23e5
    assert sp.ea == pytest.approx(b * (2 * ef * hf + ec * hc), rel=1e-14)
    # parallel-axis theorem on the faces plus the core's own inertia
    ei = b * (2 * ef * (hf ** 3 / 12 + hf * ((hc + hf) / 2) ** 2) + ec * hc ** 3 / 12)
    assert sp.ei == pytest.approx(ei, rel=1e-14)
    assert sp.rho_a == pytest.approx(b * (2 * 2800 * hf + 30 * hc), rel=1e-14)


def test_presets_differ_as_the_paper_says():
    assert set(preset_names()) >= {"I", "II", "III", "IJ-T", "IJ-M", "IJ-T-M"}
    assert preset("I").joint.kind == "fixed"
    assert preset("II").spring.preload_angle == pytest.approx(0.5 * math.pi)
    assert preset("III").spring.preload_angle == pytest.approx(0.75 * math.pi)
    assert preset("IJ-M").drive.enabled and preset("IJ-M").thermal.load == "none"
    assert preset("IJ-T-M").drive.enabled and preset("IJ-T-M").thermal.load == "fem"
    assert all(preset(m).thermal.load == "fem" for m in ("I", "II", "III", "IJ-T"))
    with pytest.raises(ParamError, match="unknown model 'IV'"):
        preset("IV")


@pytest.mark.parametrize("key,value,match", [
    ("spring.preload_angle", -1.0, r"spring\.preload_angle = -1\.0 \[rad\] is out of range: allowed \[0\.0"),
    ("body.mass", 0.0, r"body\.mass = 0\.0 \[kg\] is out of range: allowed \(0\.0, inf\)"),
    ("joint.kind", "clearanc", r"joint\.kind = 'clearanc' is invalid: allowed one of 'fixed', 'ideal'"),
    ("panel.elem_count", 2.5, r"panel\.elem_count = 2\.5 is invalid: an integer"),
    ("integrator.rho_inf", float("nan"), r"integrator\.rho_inf = nan is invalid: a finite number"),
    ("preload_angel", 1.0, r"unknown parameter 'preload_angel'; did you mean preload_angle"),
])
def test_bad_values_name_field_value_and_range(key, value, match):
    with pytest.raises(ParamError, match=match):
        preset("III", {key: value})


def test_cross_field_checks():
    with pytest.raises(ParamError, match="latch.angle_upper"):
        preset("III", {"latch.angle_upper": 1.0})
    with pytest.raises(ParamError, match="sleeve_radius"):
        preset("III", {"joint.sleeve_radius": 0.005})


def test_table_rows_and_errors():
    table = pd.DataFrame({"model": ["III", "II", "IJ-M"], "preload_angle": [2.0, 1.8, 2.2],
                          "spring.stiffness": [0.1, 0.2, 0.3], "sunrise_time": [5.0, 10.0, 15.0]})
    ps = instances_from_table(table)
    assert [p.spring.preload_angle for p in ps] == [2.0, 1.8, 2.2]
    assert ps[2].drive.enabled and ps[1].thermal.sunrise_time == 10.0
    bad = table.assign(preload_angle=[2.0, -3.0, 2.0])
    with pytest.raises(ParamError, match=r"row 1 \(index 1\): spring\.preload_angle = -3\.0"):
        instances_from_table(bad)
    with pytest.raises(ParamError, match="column 'preload'"):
        instances_from_table(pd.DataFrame({"preload": [1.0]}))


def test_steady_thermal_balance_closes():
    p = InstanceParams()
    ss = steady_state(p.panel, p.thermal)
    sigma = 5.67e-8
    absorbed = 0.79 * 1350
    emitted = 0.81 * sigma * ss.t_up ** 4 + 0.86 * sigma * ss.t_low ** 4
    assert emitted == pytest.approx(absorbed, rel=1e-12)
    assert ss.heat_flux == pytest.approx(0.86 * sigma * ss.t_low ** 4, rel=1e-12)
    assert 8.0 < ss.delta_t < 14.0          # ≈ q h_c / k_c for the 1.2 W/(m·K) core
    loads = section_thermal_loads(p.panel, ss.y, ss.temperature, p.thermal.initial_temperature)
    # a hotter upper face bends the panel away from the sun: negative (clockwise) curvature
    assert loads.curvature < 0
    # for thin faces the curvature is ≈ α_f ΔT_faces / (h_c + h_f)
    dt_faces = ss.temperature[-1] + ss.temperature[-2] - ss.temperature[0] - ss.temperature[1]
    approx = 2.32e-5 * 0.5 * dt_faces / (0.0254 + 2.54e-4)
    assert -loads.curvature == pytest.approx(approx, rel=5e-3)


def test_kernel_parameters_are_declared_once():
    """Every kernel member is a section field's path or a named derivation, with its type
    from the field; each choice maps onto its enum by name, in the declared order."""
    import dataclasses

    from tisolar.sim.kernel_params import DERIVED, ENUMS, PLAIN_PATHS, kernel_name, kernel_row, member_types
    from tisolar.params.sections import SECTION_TYPES
    types = member_types()
    assert list(types) == [kernel_name(p) for p in PLAIN_PATHS] + list(DERIVED)
    for path, enum in ENUMS.items():
        sec, name = path.split(".")
        f = {f.name: f for f in dataclasses.fields(SECTION_TYPES[sec])}[name]
        assert tuple(m.name.lower() for m in enum) == f.metadata["choices"], path
    p = preset("CJ-T-M", {"joint.friction_coefficient": 0.123, "controller.reference": "hold"})
    row = kernel_row(p)
    assert row["joint_friction_coefficient"] == 0.123 and row["joint_kind"] == 2 and row["controller_reference"] == 1
    assert row["joint_clearance"] == p.joint.clearance and row["ea"] == p.section.ea
    assert all(isinstance(row[k], int) for k, integer in types.items() if integer)
