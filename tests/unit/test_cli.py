"""The CLI writes what the README promises."""
import math

import pandas as pd
import pytest

from tisolar.cli import main, parse_value
from tisolar.files import read_parquet_metadata


def test_parse_value():
    assert parse_value("0.75*pi") == pytest.approx(0.75 * math.pi)
    assert parse_value("90.5*deg") == pytest.approx(math.radians(90.5))
    assert parse_value("true") is True and parse_value("8") == 8 and parse_value("ideal") == "ideal"
    assert parse_value("__import__('os')") == "__import__('os')"   # never evaluated


def test_run_writes_tables_and_plot(tmp_path, capsys):
    rc = main(["run", "--model", "III", "--t-end", "0.3", "--output-dt", "0.1", "--quiet",
               "--set", "spring.preload_angle=0.7*pi", "--out", str(tmp_path)])
    assert rc == 0
    ts = pd.read_parquet(tmp_path / "timeseries.parquet")
    s = pd.read_parquet(tmp_path / "summary.parquet")
    assert len(ts) == 4 and s.loc[0, "spring.preload_angle"] == pytest.approx(0.7 * math.pi)
    assert (tmp_path / "overview.png").stat().st_size > 10_000
    assert read_parquet_metadata(tmp_path / "summary.parquet")["t_end"] == 0.3
    assert "III: finished" in capsys.readouterr().out


def test_run_rejects_bad_set(tmp_path, capsys):
    rc = main(["run", "--model", "III", "--set", "spring.preload_angle=-2", "--out", str(tmp_path)])
    assert rc == 2
    assert "spring.preload_angle = -2" in capsys.readouterr().err
