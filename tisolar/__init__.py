"""tisolar: batched rigid-flexible-thermal simulation of a spacecraft with a flexible solar panel.

Importing tisolar does not start Taichi; :func:`tisolar.sim.backend.init` (called by the
runners) does.
"""
from .sim.taichi_choice import install as _choose_taichi

_choose_taichi()        # before anything imports Taichi: upstream, or taichi-forge (TISOLAR_TAICHI)

from .params import InstanceParams, ParamError, instances_from_table, preset, preset_names  # noqa: E402

from ._version import __version__  # noqa: E402

__all__ = ["InstanceParams", "ParamError", "instances_from_table", "preset", "preset_names",
           "simulate", "EnsembleStudy", "run_ensemble", "load", "Study", "__version__"]


def __getattr__(name):
    # the runners import lazily, so that `import tisolar` stays light and never starts Taichi
    if name == "simulate":
        from .sim.runner import simulate
        return simulate
    if name == "load":
        from .loading import load
        return load
    if name == "Study":
        from .study_object import Study
        return Study
    if name in ("EnsembleStudy", "run_ensemble"):
        from .study import ensemble
        return getattr(ensemble, name)
    raise AttributeError(f"module 'tisolar' has no attribute {name!r}")
