"""Which Taichi tisolar runs on (``TISOLAR_TAICHI``): each case in a new process, since the
choice is made once, when tisolar is imported."""
import os
import subprocess
import sys
import textwrap

import pytest


def _run(code: str, env_extra: dict, cwd=None):
    env = {k: v for k, v in os.environ.items() if k != "TISOLAR_TAICHI"}
    env.update(env_extra)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True,
                          text=True, timeout=120, cwd=cwd)


def _stand_in_fork(root):
    """A stand-in fork package, ``taichi_forge`` with a submodule, for the child's path only."""
    fork = root / "taichi_forge"
    (fork / "lang").mkdir(parents=True)
    (fork / "__init__.py").write_text("__version__ = (0, 0, 1)\n")
    (fork / "lang" / "__init__.py").write_text("")
    (fork / "lang" / "impl.py").write_text("WHO = 'fork'\n")


def test_an_invalid_choice_is_refused_at_import():
    r = _run("import tisolar", {"TISOLAR_TAICHI": "taichi-nightly"})
    assert r.returncode and "TISOLAR_TAICHI = 'taichi-nightly' is invalid: allowed taichi, taichi-forge, auto" in r.stderr


def test_asking_for_forge_where_it_is_missing_says_what_to_install():
    import importlib.util
    if importlib.util.find_spec("taichi_forge") is not None:
        pytest.skip("taichi-forge is installed here")
    r = _run("import tisolar", {"TISOLAR_TAICHI": "taichi-forge"})
    assert r.returncode and "pip install 'tisolar[forge]'" in r.stderr


def test_upstream_is_chosen_by_default_without_forge_and_taichi_is_not_started():
    import importlib.util
    expect = "taichi-forge" if importlib.util.find_spec("taichi_forge") is not None else "taichi"
    r = _run("""
        import sys, tisolar
        from tisolar.sim import taichi_choice
        print(taichi_choice.chosen(), 'taichi' in sys.modules)
        """, {})
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [expect, "False"]


def test_a_taichi_imported_before_tisolar_decides_auto_and_contradicts_an_explicit_choice(tmp_path):
    _stand_in_fork(tmp_path)
    code = """
        import taichi, tisolar
        from tisolar.sim import taichi_choice
        print(taichi_choice.chosen(), taichi.__name__)
        """
    r = _run(code, {"PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])})
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1].split() == ["taichi", "taichi"]     # upstream was already there: auto keeps it
    r = _run(code, {"PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path]), "TISOLAR_TAICHI": "taichi-forge"})
    assert r.returncode and "upstream taichi was imported before tisolar" in r.stderr


def test_the_alias_makes_every_taichi_module_the_forks_own(tmp_path):
    _stand_in_fork(tmp_path)
    r = _run("""
        import sys, tisolar
        from tisolar.sim import taichi_choice
        import taichi as ti
        from taichi.lang import impl
        import taichi_forge.lang.impl as real
        print(taichi_choice.chosen(), ti.__name__, impl.WHO, impl is real, sys.modules['taichi'] is sys.modules['taichi_forge'])
        """, {"PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path]), "TISOLAR_TAICHI": "taichi-forge"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["taichi-forge", "taichi_forge", "fork", "True", "True"]
