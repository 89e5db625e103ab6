"""The paper-claims robustness study runs as a user would run it (its quick form): every
reading and member gets the full claims table of `tisolar paper`, and the clearance claims
as ratios with intervals over the members."""
import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd

SCRIPT = Path(__file__).parents[2] / "studies" / "paper" / "claims_robustness.py"


def test_claims_robustness_quick(tmp_path):
    spec = importlib.util.spec_from_file_location("claims_robustness", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--quick", "--out", str(tmp_path)]) == 0
    t = pd.read_csv(tmp_path / "claims_by_reading.csv")
    singles = list(mod.READINGS)[:3]
    # the three readings, then the pair of the two that moved the clearance ratios most
    pairs = sorted(set(t["reading"]) - set(singles))
    assert set(singles) <= set(t["reading"]) and len(pairs) == 1 and " + " in pairs[0]
    assert all(p in singles for p in pairs[0].split(" + ")) and "as shipped" not in pairs[0]
    readings = singles + pairs
    assert t["member"].nunique() == 2
    per_group = t.groupby(["reading", "member"]).size()
    assert len(per_group) == 8 and per_group.nunique() == 1 and per_group.iloc[0] >= 10
    r = pd.read_csv(tmp_path / "claim_ratios.csv")
    # before 60 s and before CJ-T's sunrise: the whole-run ratios only
    assert set(r["ratio"]) == {"peak_force_CJM_over_CJT", "wear_CJTM_over_CJM", "superposition_IJ",
                               "superposition_CJ", "superposition_panel_IJ", "superposition_panel_CJ"}
    assert len(r) == 4 * 6 and (r["members"] == 2).all()
    assert ((r["geo_mean_low"] <= r["geo_mean"]) & (r["geo_mean"] <= r["geo_mean_high"])).all()
    assert ((r["min"] <= r["geo_mean"]) & (r["geo_mean"] <= r["max"])).all()
    # the six joint-independent models are shared by the members: their ratio has no spread
    ij = r[r["ratio"] == "superposition_IJ"]
    assert np.allclose(ij["min"], ij["max"])
    m = pd.read_csv(tmp_path / "claim_ratios_by_member.csv")
    cj = m[m["ratio"] == "peak_force_CJM_over_CJT"].groupby("reading")["value"]
    assert (cj.nunique() == 2).all(), "the members differ in their clearance runs"
    assert (tmp_path / "claim_ratios.png").stat().st_size > 5000
    v = pd.read_csv(tmp_path / "verdicts.csv")
    assert list(v.columns) == ["claim"] + sorted(readings)


def test_ratio_interval_is_a_t_interval_on_the_logarithm():
    spec = importlib.util.spec_from_file_location("claims_robustness", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    gm, lo, hi = mod.ratio_interval([1.0, 100.0])
    assert np.isclose(gm, 10.0) and lo < 1.0 and hi > 100.0 and np.isclose(lo * hi, 100.0)
    assert np.isnan(mod.ratio_interval([2.0])[1]) and np.isnan(mod.ratio_interval([-1.0, 0.0])[0])
