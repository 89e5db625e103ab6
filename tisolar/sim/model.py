"""Model: the static per-instance data of a batch, in Taichi fields (never written by a step)."""

import numpy as np
import taichi as ti

from .dims import Dims
from .kernels.ancf import element_mass_pattern
from .kernel_params import kernel_row, member_types
from ..params.instance import InstanceParams

__all__ = ["Model", "check_batch", "KERNEL_PARAMS"]


KERNEL_PARAMS = tuple(member_types())
"""Names of the per-instance kernel parameters (members of ``Model.par``, :mod:`tisolar.sim.kernel_params`)."""
_INTEGER = member_types()


@ti.data_oriented
class Model:
    """Static, per-instance data of a batch, in fields of a fixed capacity.

    Fields are allocated once per (element count, capacity) and reloaded for each batch
    (:meth:`load`), so the kernels compile once per process and hit Taichi's offline cache
    across processes; a batch uses slots ``0 … n_active − 1``.

    Attributes:
        dims: sizes; ``dims.instance_count`` is the capacity.
        params: the host-side :class:`InstanceParams` of the loaded batch.
        n_active: number of loaded instances.
        par: struct field (capacity,) with one member per name in :data:`KERNEL_PARAMS`
            (SI units; integer flags/enums for switches).
        mass_pattern: (4, 4) ∫SᵀS dξ of a unit element, shared by all instances.
        sleeve_wear: the worn sleeve's depth profile the contact meets, B-spline control
            points on the wear bins (capacity, wear_bin_count) [m]; zero (unworn) after
            :meth:`load`, set by :meth:`load_sleeve_wear` (:mod:`tisolar.sim.kernels.worn`).
        sleeve_worn: 1 where an instance's profile is not identically zero (capacity,).
    """

    def __init__(self, dims: Dims):
        self.dims = dims
        self.params: list[InstanceParams] = []
        self.n_active = 0
        self._encoded: dict[str, np.ndarray] = {}
        members = {k: (ti.i32 if _INTEGER[k] else ti.f64) for k in KERNEL_PARAMS}
        self.par = ti.types.struct(**members).field(shape=dims.instance_count)
        self.mass_pattern = ti.field(ti.f64, shape=(4, 4))
        self.mass_pattern.from_numpy(element_mass_pattern())
        self.sleeve_wear = ti.field(ti.f64, shape=(dims.instance_count, dims.wear_bin_count))
        self.sleeve_worn = ti.field(ti.i32, shape=dims.instance_count)

    @ti.kernel
    def _load_par(self, table: ti.types.ndarray(dtype=ti.f64, ndim=2)):
        """par[i].<KERNEL_PARAMS[k]> = table[i, k]; the integer members hold small integers
        (flags, enums, counts), exact in f64."""
        n = ti.static(len(KERNEL_PARAMS))
        for i in range(table.shape[0]):
            # unrolled in groups of 16 (Taichi warns about a static loop of more than 32)
            for g in ti.static(range(0, n, 16)):
                for k in ti.static(range(g, min(g + 16, n))):
                    member = ti.static(self.par.get_member_field(KERNEL_PARAMS[k]))
                    if ti.static(_INTEGER[KERNEL_PARAMS[k]]):
                        member[i] = ti.cast(table[i, k], ti.i32)
                    else:
                        member[i] = table[i, k]

    def load(self, params: list[InstanceParams]) -> None:
        """Write a batch's parameters into slots 0 … len(params) − 1."""
        check_batch(params)
        if batch_dims(params, self.dims.instance_count) != self.dims or len(params) > self.dims.instance_count:
            raise ValueError("batch does not fit this model's dims")
        rows = [kernel_row(p) for p in params]
        pad = self.dims.instance_count - len(rows)
        rows = rows + [rows[-1]] * pad
        # one kernel for all members: StructField.from_numpy launches one template kernel per
        # member (87), each through Taichi's front end again on every start (docs/performance.md)
        table = np.array([[r[k] for k in KERNEL_PARAMS] for r in rows], dtype=np.float64)
        self._load_par(table)
        self.params = list(params)
        self.n_active = len(params)
        self._encoded = {k: np.array([r[k] for r in rows[:self.n_active]]) for k in KERNEL_PARAMS}
        self.sleeve_wear.fill(0.0)
        self.sleeve_worn.fill(0)
        self.sleeve_profile = np.zeros((self.n_active, self.dims.wear_bin_count))

    def load_sleeve_wear(self, profiles) -> None:
        """Give the loaded instances worn sleeves: ``profiles`` (n_active, wear_bin_count),
        the wear depth per bin [m] (≥ 0, finite), in the layout of the wear profile a run
        reports (bin k centred at −π + (k + ½)·2π/bins, body frame). ``None`` unworn."""
        bins = self.dims.wear_bin_count
        if profiles is None:
            profiles = np.zeros((self.n_active, bins))
        prof = np.asarray(profiles, dtype=np.float64)
        if prof.shape != (self.n_active, bins):
            raise ValueError(f"sleeve wear profiles: shape {prof.shape} given, ({self.n_active}, {bins}) "
                             "(instances, wear.bin_count) required")
        if not np.all(np.isfinite(prof)) or np.any(prof < 0):
            raise ValueError("sleeve wear profiles must be finite and >= 0 [m]")
        full = np.zeros((self.dims.instance_count, bins))
        full[:self.n_active] = prof
        self.sleeve_wear.from_numpy(full)
        self.sleeve_worn.from_numpy((full.max(axis=1) > 0).astype(np.int32))
        self.sleeve_profile = prof.copy()

    def encoded(self, name: str) -> np.ndarray:
        """One kernel parameter of the loaded instances as the kernels see it (host copy), (n_active,)."""
        return self._encoded[name]


_SIZE_FIELDS = (("panel", "elem_count"), ("thermal", "face_elements"), ("thermal", "core_elements"),
                ("wear", "bin_count"))


def check_batch(params: list[InstanceParams]) -> None:
    """A batch must be non-empty and share the mesh sizes (compile-time constants)."""
    if not params:
        raise ValueError("a batch needs at least one instance")
    for sec, name in _SIZE_FIELDS:
        values = {getattr(getattr(p, sec), name) for p in params}
        if len(values) != 1:
            raise ValueError(f"{sec}.{name} must be equal across a batch (got {sorted(values)}); "
                             f"split the table into batches by {sec}.{name}")


def batch_dims(params: list[InstanceParams], capacity: int) -> Dims:
    """The :class:`Dims` of a (checked) batch for a given slot capacity."""
    p = params[0]
    return Dims(instance_count=capacity, elem_count=p.panel.elem_count,
                thermal_face_elements=p.thermal.face_elements,
                thermal_core_elements=p.thermal.core_elements, wear_bin_count=p.wear.bin_count)
