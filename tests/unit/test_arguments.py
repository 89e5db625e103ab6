"""The Python API and the statistics functions check their arguments: a wrong one is an error
that names it (as the command line does), never a ZeroDivisionError from inside or a silent
NaN; the awkward but legitimate inputs (n = 1, a constant sample) give their defined answers."""
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from tisolar import ParamError, instances_from_table, simulate
from tisolar.arguments import ArgumentError
from tisolar.study.ensemble import EnsembleStudy, StudyError, run_ensemble
from tisolar.study.statistics import convergence_table, mean_interval, quantile_interval, statistic, wilson_interval
from tisolar.study.tables import group_stats, mc_statistics, stability_map


@pytest.mark.parametrize("level", [0, 1, 1.5, -0.1, math.nan, True, "0.95"])
def test_a_level_outside_0_1_is_named(level):
    for call in (lambda: mean_interval([1.0, 2.0, 3.0], level), lambda: quantile_interval([1.0, 2.0], 0.5, level),
                 lambda: wilson_interval(1, 2, level), lambda: statistic([1.0, 2.0], "mean", level=level)):
        with pytest.raises(ArgumentError, match="level"):
            call()


@pytest.mark.parametrize("n_boot", [0, -1, 2.5, True])
def test_bootstrap_counts_are_named(n_boot):
    with pytest.raises(ArgumentError, match="n_boot"):
        mean_interval([1.0, 2.0, 3.0], method="bootstrap", n_boot=n_boot)


def test_quantiles_and_statistic_names_are_checked():
    with pytest.raises(ArgumentError, match="q = 1.5"):
        quantile_interval([1.0, 2.0], 1.5)
    with pytest.raises(ArgumentError, match="statistic 'median'"):
        statistic([1.0], "median")
    with pytest.raises(ArgumentError, match="q = 1.5"):
        statistic([1.0, 2.0], "q150")
    with pytest.raises(ArgumentError, match="threshold"):
        statistic([1.0], "p_exceed")
    with pytest.raises(ArgumentError, match="one-dimensional"):
        mean_interval(np.ones((2, 2)))
    with pytest.raises(ArgumentError, match="successes"):
        wilson_interval(3, 2)


def test_awkward_but_legitimate_samples_give_their_defined_answers():
    m, lo, hi = mean_interval([4.2])                 # n = 1: a mean, no interval
    assert m == 4.2 and math.isnan(lo) and math.isnan(hi)
    assert mean_interval([]) == (pytest.approx(math.nan, nan_ok=True),) * 3
    m, lo, hi = mean_interval([3.0] * 10)            # a constant sample: an interval of zero width
    assert m == lo == hi == 3.0
    lo, hi = wilson_interval(0, 0)
    assert math.isnan(float(lo)) and math.isnan(float(hi))
    assert mean_interval(np.array([1.0, np.nan, 3.0]))[0] == 2.0     # NaN: a missing value


def _summary():
    return pd.DataFrame({"instance": range(6), "status": ["finished"] * 5 + ["failed"],
                         "x": [1, 1, 2, 2, 3, 3], "y": [0, 0, 0, 0, 0, 0], "v": [1.0, 2.0, 3.0, 4.0, 5.0, np.nan],
                         "settled": [True] * 6, "word": list("abcdef")})


def test_table_functions_name_missing_and_non_numeric_columns():
    s = _summary()
    with pytest.raises(ArgumentError, match=r"columns: \['nope'\] not among"):
        mc_statistics(s, ["nope"])
    with pytest.raises(ArgumentError, match=r"\['word'\] do not hold numbers"):
        mc_statistics(s, ["word"])
    with pytest.raises(ArgumentError, match="level"):
        mc_statistics(s, ["v"], level=2)
    with pytest.raises(ArgumentError, match="value"):
        group_stats(s, ["x"], "nope")
    with pytest.raises(ArgumentError, match="x, y"):
        stability_map(s, "x", "nope")
    with pytest.raises(ArgumentError, match="columns"):
        convergence_table(s, ["word"])
    # no finished member in any group: an empty table, not an unstack error
    none = s.assign(status="failed")
    assert len(group_stats(none, ["x"], "v")) == 0


def test_the_python_api_names_what_is_wrong():
    with pytest.raises(ValueError, match="no instances"):
        simulate([], t_end=1.0)
    with pytest.raises(ValueError, match="no rows"):
        simulate(pd.DataFrame({"preload_angle": []}), t_end=1.0)
    for bad in (0, -1.0, math.inf, True, "1"):
        with pytest.raises(ValueError, match="t_end"):
            simulate(pd.DataFrame({"preload_angle": [2.0]}), t_end=bad)
    with pytest.raises(ParamError, match=r"columns \['preload_angle'\] appear more than once"):
        instances_from_table(pd.DataFrame([[2.0, 2.1]], columns=["preload_angle", "preload_angle"]))
    with pytest.raises(ParamError, match="column 'preload_angle': .* one value per cell"):
        instances_from_table(pd.DataFrame({"preload_angle": [[2.0, 2.1]]}))
    with pytest.raises(ParamError, match="a pandas DataFrame is required"):
        instances_from_table({"preload_angle": [2.0]})
    with pytest.raises(StudyError, match="no instances"):
        run_ensemble(EnsembleStudy(params=pd.DataFrame({"preload_angle": []}), base="IJ-M"), progress=False)
    with pytest.raises(StudyError, match="study.params: a pandas DataFrame"):
        run_ensemble(EnsembleStudy(params={"preload_angle": [2.0]}, base="IJ-M"), progress=False)
    with pytest.raises(TypeError, match="an EnsembleStudy is required"):
        run_ensemble(pd.DataFrame({"preload_angle": [2.0]}), progress=False)


def test_numpy_scalars_are_numbers_and_a_yes_no_is_not():
    from tisolar.arguments import count, real
    assert real(np.float32(0.5), "t_end") == 0.5 and count(np.int64(3), "n") == 3
    with pytest.raises(ArgumentError, match="t_end"):
        real(np.bool_(True), "t_end")
    from tisolar.study.checks import check_study_settings
    check_study_settings(EnsembleStudy(params=pd.DataFrame({"preload_angle": [2.0]}), t_end=np.float32(1.0),
                                       output_dt=np.float64(0.1), chunk_size=np.int64(4)))


def test_overrides_and_a_column_on_one_parameter_are_refused():
    table = pd.DataFrame({"spring.preload_angle": [2.0]})
    with pytest.raises(StudyError, match=r"overrides\['preload_angle'\] and the table's column 'spring.preload_angle'"):
        EnsembleStudy(params=table, base="IJ-M", overrides={"preload_angle": 1.0}).validate()
    with pytest.raises(StudyError, match="both set joint.sleeve_radius"):
        EnsembleStudy(params=pd.DataFrame({"clearance": [1e-4]}), base="CJ-M",
                      overrides={"joint.sleeve_radius": 0.0102}).validate()


def test_a_parameter_the_model_does_not_read_is_warned_with_its_reason():
    from tisolar.params.relevance import InertParameterWarning
    study = EnsembleStudy(params=pd.DataFrame({"joint.friction_coefficient": [0.1, 0.2]}), base="IJ-M",
                          overrides={"thermal.solar_flux": 1000.0})
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        study.validate()
    text = [str(w.message) for w in got if issubclass(w.category, InertParameterWarning)]
    assert any("joint.friction_coefficient" in t and "the joint is 'ideal'" in t for t in text), text
    assert any("thermal.solar_flux" in t and "thermal.load is 'none'" in t for t in text), text
    # a mixed table: the column has an effect on the rows whose joint has clearance
    mixed = EnsembleStudy(params=pd.DataFrame({"model": ["IJ-M", "CJ-M"], "joint.friction_coefficient": [0.1, 0.2]}))
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        mixed.validate()
    assert not [w for w in got if issubclass(w.category, InertParameterWarning)]
