"""The CLI writes what the README promises."""
import math

import pandas as pd
import pytest

from tisolar.cli import main, parse_value
from tisolar.io.files import read_parquet_metadata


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


def test_papercuts(tmp_path, capsys):
    """`tisolar params | head` ends quietly; the help lists every command; the clearance alias
    is a parameter users can find; a misspelt clearance is corrected to it."""
    import os
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).parents[2]
    env = dict(os.environ, PYTHONPATH=str(root))
    cmd = f"{sys.executable} -c 'from tisolar.cli import main; main([\"params\"])' | head -1"
    done = subprocess.run(cmd, shell=True, capture_output=True, text=True, env=env)
    assert done.stdout.strip() and "Broken pipe" not in done.stderr and "Traceback" not in done.stderr
    from tisolar.cli import build_parser, main
    usage = build_parser().format_help()
    for command in ("run", "validate", "ensemble", "life", "paper", "presets", "params"):
        assert command in usage
    assert main(["params"]) == 0
    assert any(line.startswith("clearance ") for line in capsys.readouterr().out.splitlines())
    assert main(["run", "--set", "clearence=1e-4", "--out", str(tmp_path / "o")]) == 2
    assert "did you mean clearance" in capsys.readouterr().err
