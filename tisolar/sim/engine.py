"""One compiled engine (Model + State + Workspace + integrator) per mesh, of a fixed capacity,
reused by every batch."""
from __future__ import annotations

from dataclasses import dataclass

from .dims import Dims
from ..params.instance import InstanceParams

__all__ = ["Engine", "EngineCache", "ENGINES", "get_engine", "capacity", "DEFAULT_CAPACITY"]

DEFAULT_CAPACITY = 1024
"""Instance slots of every engine. The kernels are compiled for the field shapes, so one
capacity means one compilation (per mesh size and process, then Taichi's offline cache) for
every batch size up to it; :func:`tisolar.simulate` streams larger batches through the
engine in chunks of this size. The environment variable ``TISOLAR_CAPACITY`` sets another
(e.g. larger on a GPU, where thousands of threads are needed to fill the device)."""


def capacity() -> int:
    """The engine capacity in force: ``TISOLAR_CAPACITY`` if set, else :data:`DEFAULT_CAPACITY`."""
    import os
    text = os.environ.get("TISOLAR_CAPACITY", "").strip()
    if not text:
        return DEFAULT_CAPACITY
    try:
        cap = int(text)
    except ValueError:
        cap = 0
    if cap < 1:
        raise ValueError(f"TISOLAR_CAPACITY = {text!r} must be a whole number of instances >= 1")
    return cap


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


class EngineCache:
    """The compiled engines of this process, one per mesh (:class:`Dims`): Taichi's fields and
    kernels cannot be freed one engine at a time, so an engine, once built, is kept and reloaded
    with each batch of its mesh."""

    def __init__(self):
        self._engines: dict[Dims, Engine] = {}

    def built(self, dims: Dims) -> bool:
        """Whether this process has built (and compiled or loaded the kernels of) ``dims``' engine."""
        return dims in self._engines

    def get(self, dims: Dims) -> Engine:
        """The engine of ``dims``, built on first use."""
        eng = self._engines.get(dims)
        if eng is None:
            from .integrator import GeneralizedAlpha
            from .model import Model
            from .state import State
            from .statics import Statics
            from .workspace import Workspace
            model = Model(dims)
            state = State(dims)
            ws = Workspace(dims)
            integrator = GeneralizedAlpha(model, state, ws)
            eng = self._engines[dims] = Engine(model, state, ws, integrator, Statics(integrator))
        return eng


ENGINES = EngineCache()
"""This process's engines (:func:`get_engine` reads it)."""


def get_engine(params: list[InstanceParams], *, arch: str = "cpu", work: float = 0.0) -> Engine:
    """The engine for this batch's mesh (allocated and compiled on first use), loaded with
    ``params``: every engine has :func:`capacity` slots, so a process compiles its kernels
    once per mesh size, whatever the batch sizes; Taichi's offline cache then serves later
    processes. A batch larger than the capacity is refused (``simulate`` chunks it).
    ``work`` [instance-seconds] picks the compile mode of a process's first engine
    (:func:`tisolar.sim.backend.compile_mode`).
    """
    from . import backend
    from .model import batch_dims, check_batch
    backend.init(arch, work=work)
    check_batch(params)
    cap = capacity()
    if len(params) > cap:
        raise ValueError(f"a batch of {len(params)} instances exceeds the engine capacity of {cap}: "
                         "tisolar.simulate streams it in chunks; or set TISOLAR_CAPACITY")
    eng = ENGINES.get(batch_dims(params, cap))
    eng.model.load(params)
    return eng
