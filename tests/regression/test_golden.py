"""The golden regression guard: every case gives its stored results and time-series samples,
bit for bit on the platform that made them and within each quantity's measured tolerance on
another (``cases.py`` says what the cases are, where the tables came from and how the
tolerances were measured)."""
import sys
from pathlib import Path

import pandas as pd
import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from cases import REFERENCE, golden_columns, platform_key, run_cases  # noqa: E402
from golden import differences  # noqa: E402

from tisolar.io.files import read_parquet_metadata  # noqa: E402

TABLES = {"results": "golden_results.parquet", "series": "golden_series.parquet"}


@pytest.fixture(scope="module")
def current():
    results, series = run_cases()
    return {"results": results, "series": series}


def _same_platform() -> bool:
    meta = read_parquet_metadata(HERE / TABLES["results"])
    return meta.get("platform") == platform_key()


def test_golden_tables_have_provenance_and_hold_no_parameter():
    meta = read_parquet_metadata(HERE / TABLES["results"])
    assert meta["commit"] == REFERENCE["commit"] and meta["why"] and meta["platform"]["machine"]
    results = pd.read_parquet(HERE / TABLES["results"])
    assert not [c for c in results.columns if "." in c], "parameters belong to the case, not the golden table"
    assert list(results.columns[1:]) == golden_columns()[0]


@pytest.mark.parametrize("which", list(TABLES))
def test_cases_give_the_golden_tables(current, which):
    golden = pd.read_parquet(HERE / TABLES[which])
    tol = None if _same_platform() else pd.read_parquet(HERE / f"golden_tolerance_{which}.parquet")
    diffs = differences(current[which], golden, tol)
    how = "bit for bit (same platform)" if tol is None else f"within tolerance (platform {platform_key()})"
    assert not diffs, (f"{which} differ from the golden tables of commit {REFERENCE['commit']}, {how}: "
                       + "; ".join(diffs[:8]))


def test_the_comparison_catches_a_change_and_allows_its_tolerance(current):
    """The guard is not blind: a one-ulp change fails bit for bit and passes within a tolerance
    of that size; a change in a word or a NaN fails either way."""
    import numpy as np
    now = current["results"].copy()
    golden = now.copy()
    now.loc[0, "final_body_theta"] = np.nextafter(now.loc[0, "final_body_theta"], np.inf)
    assert differences(now, golden, None)
    tol = golden.groupby("case", sort=False)[["final_body_theta"]].max().reset_index()
    tol["final_body_theta"] = 2 * np.spacing(abs(golden.loc[0, "final_body_theta"]))
    assert not differences(now, golden, tol)
    tol["final_body_theta"] = 0.0
    assert differences(now, golden, tol)
    worded = golden.copy()
    worded.loc[0, "status"] = "failed"
    assert differences(worded, golden, tol)
    nan = golden.copy()
    nan.loc[0, "final_body_theta"] = np.nan
    assert differences(nan, golden, tol)
