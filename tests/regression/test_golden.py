"""The golden regression guard: every case gives its stored summary and time-series samples
bit for bit (``cases.py`` says what the cases are and where the table came from)."""
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from cases import REFERENCE, run_cases  # noqa: E402

from tisolar.files import read_parquet_metadata  # noqa: E402


@pytest.fixture(scope="module")
def current():
    return run_cases()


def _compare(now: pd.DataFrame, golden: pd.DataFrame, what: str):
    assert list(now.columns) == list(golden.columns), f"{what}: columns changed"
    assert len(now) == len(golden), f"{what}: {len(now)} rows, golden {len(golden)}"
    diffs = []
    for c in golden.columns:
        a, b = now[c].to_numpy(), golden[c].to_numpy()
        if a.dtype.kind in "fc":
            same = (a == b) | (np.isnan(a) & np.isnan(b))
        else:
            same = a == b
        if not np.all(same):
            j = int(np.argmin(same))
            diffs.append(f"{c} (row {j}: {a[j]!r} vs golden {b[j]!r}; {int((~same).sum())} rows differ)")
    assert not diffs, f"{what} differs from the golden table of commit {REFERENCE['commit']}: " + "; ".join(diffs[:8])


def test_golden_table_has_provenance():
    meta = read_parquet_metadata(HERE / "golden_summary.parquet")
    assert meta["commit"] == REFERENCE["commit"] and meta["why"]


def test_summary_bit_for_bit(current):
    _compare(current[0], pd.read_parquet(HERE / "golden_summary.parquet"), "summary")


def test_timeseries_bit_for_bit(current):
    _compare(current[1], pd.read_parquet(HERE / "golden_timeseries.parquet"), "time series")
