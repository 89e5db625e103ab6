"""docs/python.md runs as written: its Python blocks are executed in order in one namespace."""
import re
from pathlib import Path

import pytest

DOC = Path(__file__).parents[2] / "docs" / "python.md"


def test_the_python_walkthrough_runs(tmp_path, monkeypatch):
    pytest.importorskip("openturns")
    pytest.importorskip("SALib")
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) >= 7
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"{DOC.name}, block {k + 1}", "exec"), namespace)
    assert (tmp_path / "out" / "walkthrough" / "chaos_theta.png").stat().st_size > 5000
