"""Which Taichi tisolar runs on: upstream Taichi 1.7.4 (installed with tisolar, every platform)
or taichi-forge (an install choice, ``pip install "tisolar[forge]"``; wheels for Linux x86-64
with glibc ≥ 2.35 and Windows x86-64): the same kernels and results, compiled in a fraction of
the time (docs/taichi.md has the figures and the reasons).

``TISOLAR_TAICHI`` = ``taichi`` | ``taichi-forge`` | ``auto`` (the default: taichi-forge where
it is installed, else taichi). A fork is reached through an alias: ``import taichi`` and every
``taichi.X`` answer with the fork's module of that name (one module object each), so the
kernels, the patches and the tests are written once, against ``taichi``. The alias is put in
place when tisolar is imported, before anything of tisolar imports Taichi; Taichi's runtime is
one per process, so the whole process then runs on the chosen one. This module imports nothing
but the standard library.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import os
import sys

__all__ = ["ENV", "CHOICES", "install", "alias", "chosen", "distribution_version"]

ENV = "TISOLAR_TAICHI"
CHOICES = {"taichi": "taichi", "taichi-forge": "taichi_forge"}
"""Distribution name → import name of each Taichi tisolar is tested on (CI runs the golden
regression cases on both)."""

_CHOSEN: str | None = None


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """``taichi`` and ``taichi.X`` as the fork's package and modules."""

    def __init__(self, real: str):
        self.real = real

    def find_spec(self, name, path, target=None):
        if name == "taichi" or name.startswith("taichi."):
            return importlib.util.spec_from_loader(name, self, is_package=True)
        return None

    def create_module(self, spec):
        return importlib.import_module(self.real + spec.name[len("taichi"):])

    def exec_module(self, module):
        pass


def _available(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def install() -> str:
    """Resolve ``TISOLAR_TAICHI`` and put the alias in place for a fork; the distribution chosen.
    An explicit choice that cannot be had is an ImportError that says what to do."""
    global _CHOSEN
    if _CHOSEN is not None:
        return _CHOSEN
    want = os.environ.get(ENV, "").strip() or "auto"
    if want not in (*CHOICES, "auto"):
        raise ValueError(f"{ENV} = {want!r} is invalid: allowed {', '.join(CHOICES)}, auto")
    loaded = sys.modules.get("taichi")
    if want == "auto":
        # a Taichi imported before tisolar decides; else the fork if it is installed
        if loaded is not None:
            want = next((d for d, m in CHOICES.items() if m == loaded.__name__), "taichi")
        else:
            want = "taichi-forge" if _available("taichi_forge") else "taichi"
    real = CHOICES[want]
    if real != "taichi":
        if not _available(real):
            raise ImportError(f"{ENV}={want}, but {want} is not installed: pip install 'tisolar[forge]' "
                              f"(or unset {ENV})")
        if loaded is not None and loaded.__name__ != real:
            raise ImportError(f"{ENV}={want}, but upstream taichi was imported before tisolar: import tisolar "
                              f"first, or set {ENV}=taichi")
        alias(real)
    _CHOSEN = want
    return want


def alias(real: str) -> None:
    """Make ``import taichi`` (and ``taichi.X``) answer with the package ``real`` in this process."""
    if not any(isinstance(f, _Alias) for f in sys.meta_path):
        sys.meta_path.insert(0, _Alias(real))


def chosen() -> str:
    """The distribution tisolar runs on (``taichi`` or ``taichi-forge``)."""
    return _CHOSEN or install()


def distribution_version() -> str:
    """``name==version`` of the Taichi in use, from the package metadata (Taichi not started)."""
    from importlib import metadata
    name = chosen()
    try:
        return f"{name}=={metadata.version(name)}"
    except metadata.PackageNotFoundError:
        return f"{name}==unknown"
