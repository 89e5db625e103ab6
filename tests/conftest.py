"""Shared fixtures. Taichi starts on the CPU in f64 once per test process, at import,
because test modules allocate their small probe fields at import time — compiled ``fast``
unless ``TISOLAR_COMPILE`` says otherwise (the suite's runs are short; the modes give the
same numbers, which the golden tables, generated optimized, check)."""
import os

import numpy as np
import pytest

from tisolar import backend

backend.init("cpu", compile=os.environ.get("TISOLAR_COMPILE") or "fast")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
