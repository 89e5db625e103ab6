"""The paper-claims robustness study runs as a user would run it (its quick form): every
reading and member gets the full claims table of `tisolar paper`."""
import importlib.util
from pathlib import Path

import pandas as pd

SCRIPT = Path(__file__).parents[2] / "studies" / "paper" / "claims_robustness.py"


def test_claims_robustness_quick(tmp_path):
    spec = importlib.util.spec_from_file_location("claims_robustness", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--quick", "--out", str(tmp_path)]) == 0
    t = pd.read_csv(tmp_path / "claims_by_reading.csv")
    readings = list(mod.READINGS)[:2]
    assert set(t["reading"]) == set(readings) and set(t["member"]) == set(mod.MEMBERS)
    per_group = t.groupby(["reading", "member"]).size()
    assert len(per_group) == 4 and per_group.nunique() == 1 and per_group.iloc[0] >= 10
    v = pd.read_csv(tmp_path / "verdicts.csv")
    assert list(v.columns) == ["claim"] + sorted(readings)
