"""Shared fixtures. Taichi starts on the CPU in f64 once per test process, at import,
because test modules allocate their small probe fields at import time — compiled ``fast``
unless ``TISOLAR_COMPILE`` says otherwise (the suite's runs are short; the modes give the
same numbers, which the golden tables, generated optimized, check)."""
import os

import numpy as np
import pytest

from tisolar.sim import backend

backend.init("cpu", compile=os.environ.get("TISOLAR_COMPILE") or "fast")
os.environ["TISOLAR_SERVER"] = "0"      # the tests' commands run here, not in a developer's `tisolar serve`


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def run_study(tmp_path):
    """Write a study file from its text and run it through the command line, as a user does:
    ``run_study(text, *options, name="s")`` → (exit code, output folder, study file)."""
    from tisolar.cli import main

    def run(text: str, *options: str, name: str = "s"):
        study = tmp_path / f"{name}.toml"
        study.write_text(text)
        out = tmp_path / f"{name}_out"
        return main(["ensemble", str(study), "--out", str(out), "--quiet", *options]), out, study
    return run
