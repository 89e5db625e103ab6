"""The common shape of a system part: a batch's Model, State and Workspace, and its sizes."""

__all__ = ["Part"]


class Part:
    """Base of the ``@ti.data_oriented`` physics parts: each reads ``self.model.par``,
    evolves ``self.state`` and uses ``self.ws`` as scratch; ``self.dims`` are the sizes."""

    def __init__(self, model, state, ws):
        self.model, self.state, self.ws = model, state, ws
        self.dims = model.dims
