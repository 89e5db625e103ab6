"""Where things are in an instance's coordinate vector, for kernels (the host side is
:class:`tisolar.sim.dims.Dims`)."""
import taichi as ti

from ..dims import BODY_COORDS, NODE_COORDS

__all__ = ["node_base"]


@ti.func
def node_base(k):
    """Index of node k's first coordinate (x_k) in q: the body's 3, then 4 per node."""
    return BODY_COORDS + NODE_COORDS * k
