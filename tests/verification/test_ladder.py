"""Every validation record, run as a test: closed forms and conservation laws (DESIGN §4).

References (see each record's text): P L³/3EI; the inextensible elastica (scipy BVP);
Euler–Bernoulli βL = 1.875, 4.694, 7.855; the circular arc (1 − cos κL)/κ ≈ κL²/2;
energy and momentum conservation of the free-floating system; batch bitwise equivalence.
"""
import json

import pytest

from tisolar.validation.ladder import CASES, run_ladder
from tisolar.validation.peer_clearance import PEER_CASES


@pytest.mark.parametrize("case", [c for c in CASES if c != "batch_equivalence" and c not in PEER_CASES])
def test_validation_case(case):
    records = CASES[case]({})
    assert records
    for r in records:
        assert r.passed, (r.name, r.value, r.reference, r.rel_error, r.tolerance)


def test_report_files(tmp_path):
    records = run_ladder(tmp_path, only=["cantilever_tip_small", "thermal_curvature"], progress=False)
    assert [r.name for r in records] == ["cantilever_tip_small_load", "thermal_curvature_tip"]
    data = json.loads((tmp_path / "validation.json").read_text())
    assert set(data[0]) >= {"name", "value", "reference", "rel_error", "tolerance", "passed"}
    assert "| thermal_curvature_tip |" in (tmp_path / "report.md").read_text()
