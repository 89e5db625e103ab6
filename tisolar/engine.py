"""One compiled engine (Model + State + Workspace + integrator) per size, reused by batches."""
from __future__ import annotations

from dataclasses import dataclass

from .dims import Dims
from .params.instance import InstanceParams

__all__ = ["Engine", "get_engine", "MIN_CAPACITY"]

MIN_CAPACITY = 64
"""Smallest slot count allocated; batches up to this size share one compiled engine."""


@dataclass
class Engine:
    model: "object"
    state: "object"
    workspace: "object"
    integrator: "object"
    statics: "object"

    @property
    def dims(self) -> Dims:
        return self.model.dims


_ENGINES: dict[Dims, Engine] = {}


def _capacity(n: int) -> int:
    cap = MIN_CAPACITY
    while cap < n:
        cap *= 2
    return cap


def get_engine(params: list[InstanceParams], *, arch: str = "cpu") -> Engine:
    """The engine for this batch's size (allocated and compiled on first use), loaded with ``params``.

    Capacities are powers of two from :data:`MIN_CAPACITY`, so a process compiles its
    kernels once per capacity and mesh size; Taichi's offline cache then serves later
    processes.
    """
    from . import backend
    from .integrator import GeneralizedAlpha
    from .model import Model, batch_dims, check_batch
    from .state import State
    from .statics import Statics
    from .workspace import Workspace
    backend.init(arch)
    check_batch(params)
    dims = batch_dims(params, _capacity(len(params)))
    eng = _ENGINES.get(dims)
    if eng is None:
        model = Model(dims)
        state = State(dims)
        ws = Workspace(dims)
        integrator = GeneralizedAlpha(model, state, ws)
        eng = Engine(model, state, ws, integrator, Statics(integrator))
        _ENGINES[dims] = eng
    eng.model.load(params)
    return eng
