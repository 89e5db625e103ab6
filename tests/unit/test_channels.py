"""Outputs declared once: every list of channels derives from tisolar.channels."""
import sys
from pathlib import Path

import pytest

from tisolar.channels import CHANNELS, RESULTS, TABLE, Channel, ChannelTable

sys.path.insert(0, str(Path(__file__).parents[1] / "regression"))


def test_a_made_up_channel_is_one_declaration_and_appears_everywhere():
    from cases import golden_columns
    extra = Channel("hinge_gap", "m", "a made-up channel", needs="clearance", envelope=True, running_max="late",
                    series_max=True, life=True)
    table = ChannelTable(CHANNELS + (extra,), RESULTS)
    assert table.output_names[-1] == "hinge_gap" and "peak_hinge_gap" in table.series_names
    cols = table.summary_columns
    for col in ("final_hinge_gap", "max_abs_hinge_gap", "max_abs_late_hinge_gap", "max_hinge_gap"):
        assert col in cols and col not in TABLE.summary_columns
        assert table.needs(col) == "clearance"
    assert table.units["hinge_gap"] == ("m", "a made-up channel")
    assert ("late_hinge_gap", "hinge_gap", 0.0, True) in table.metric_plan
    assert "max_abs_hinge_gap" in table.life_columns
    results, series = golden_columns(table)
    assert "max_abs_late_hinge_gap" in results and "peak_hinge_gap" in series


def test_the_declarations_are_what_the_code_uses():
    from tisolar.io.units import describe
    from tisolar.life.mission import CYCLE_COLUMNS
    from tisolar.sim.dims import METRIC_NAMES, OUTPUT_NAMES, SERIES_NAMES, WORK_NAMES
    from tisolar.sim.runner import summary_metric_columns
    assert OUTPUT_NAMES == TABLE.output_names and SERIES_NAMES == TABLE.series_names
    assert METRIC_NAMES == TABLE.metric_names and WORK_NAMES == TABLE.work_names
    assert set(TABLE.life_columns) <= set(CYCLE_COLUMNS)
    for col in summary_metric_columns() + list(SERIES_NAMES):
        assert describe(col), f"{col} has no unit"
    assert describe("max_abs_deploy_angle_dev")[0] == "rad"
    assert TABLE.needs("max_abs_late_contact_force") == "clearance" and TABLE.needs("max_dT_mean") == "fem"
    assert TABLE.needs("thermal_work") == "ledger" and TABLE.needs("max_abs_body_theta") is None


def test_the_summary_has_exactly_the_declared_columns():
    from tisolar import preset, simulate
    from tisolar.params.table import table_from_instances
    params = [preset("IJ-M"), preset("CJ-T-M")]
    res = simulate(params, t_end=0.05, output_dt=0.05)
    declared = ["instance", "model"] + list(table_from_instances(params).columns) + list(TABLE.summary_columns)
    assert list(res.summary.columns) == declared
    assert list(res.timeseries.columns) == ["instance"] + list(TABLE.series_names)
    # a channel the model lacks is NaN, in the summary and in the series
    ideal = res.summary.iloc[0]
    lacking = [c for c in TABLE.summary_columns if TABLE.needs(c) == "clearance"]
    assert not [c for c in lacking if ideal[c] == ideal[c]], "an ideal joint's clearance results are NaN"
    assert res.timeseries.loc[res.timeseries["instance"] == 0, "peak_contact_force"].isna().all()


def test_a_bad_declaration_is_refused():
    with pytest.raises(ValueError, match="needs"):
        Channel("x", "m", "x", needs="gpu")
    with pytest.raises(ValueError, match="unique"):
        ChannelTable(CHANNELS + (CHANNELS[1],), RESULTS)
