"""Taichi start-up: the compile modes, and compile errors that still point at the source."""
import pytest
import taichi as ti

from tisolar.sim import backend


def test_compile_mode_resolution(monkeypatch):
    monkeypatch.delenv("TISOLAR_COMPILE", raising=False)
    assert backend.compile_mode(work=backend.AUTO_OPTIMIZED_WORK) == "optimized"
    assert backend.compile_mode(work=20.0) == "fast"
    assert backend.compile_mode("optimized", work=1.0) == "optimized"
    monkeypatch.setenv("TISOLAR_COMPILE", "fast")
    assert backend.compile_mode(work=1e9) == "fast"
    monkeypatch.setenv("TISOLAR_COMPILE", "quick")
    with pytest.raises(ValueError, match="TISOLAR_COMPILE"):
        backend.compile_mode()
    # the test process was started by conftest, fast unless the environment said otherwise
    assert backend.current_compile() in ("fast", "optimized")


@ti.func
def _uses_an_undefined_name(x):
    return x + undefined_name_here  # noqa: F821


@ti.kernel
def _broken() -> ti.f64:
    return _uses_an_undefined_name(1.0)


def test_compile_errors_keep_their_source_excerpt():
    # the front end reads each function's source through tisolar.sim.backend's per-function
    # cache (pinned Taichi); the excerpt and its caret must be the same as without it
    from taichi.lang import kernel_impl
    assert hasattr(kernel_impl.getsourcelines, "cache_info") or ti.__version__ != (1, 7, 4)
    with pytest.raises(ti.TaichiCompilationError) as e:
        _broken()
    msg = str(e.value)
    assert "test_backend.py" in msg and "undefined_name_here" in msg
    line = next(ln for ln in msg.splitlines() if "return x + undefined_name_here" in ln)
    caret = msg.splitlines()[msg.splitlines().index(line) + 1]
    assert set(caret.strip()) == {"^"} and caret.index("^") == line.index("undefined_name_here")


def test_a_bad_compile_mode_in_the_environment_is_one_error_line(monkeypatch, capsys, tmp_path):
    from tisolar.cli import main
    monkeypatch.setenv("TISOLAR_COMPILE", "quick")
    assert main(["run", "--model", "III", "--t-end", "0.1", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "TISOLAR_COMPILE" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()
