"""One layout for time series: an xarray Dataset over instance × frame, whichever table they
come in — a run's wide table (``SimulationResult.timeseries``: instance, t and one column per
channel) or a study's long one (``EnsembleResult.timeseries``: instance, t, variable, value).
Frame k of an instance is its k-th recorded time; the coordinate ``t`` (instance, frame) holds
the time itself [s] (each instance records at the first step boundary at or after each output
time, so the times of one frame differ slightly between instances), and every variable carries
its unit and meaning as attributes. :func:`long_table` is the long view back. xarray is an
extra (``pip install 'tisolar[uq]'``)."""
from __future__ import annotations

import pandas as pd

__all__ = ["as_dataset", "long_table"]


def _xarray():
    try:
        import xarray
    except ImportError:
        raise ImportError("the Dataset layout of the series needs the optional dependency 'xarray': "
                          "pip install 'tisolar[uq]'") from None
    return xarray


def as_dataset(timeseries: pd.DataFrame):
    """The series of ``timeseries`` (wide or long) as an ``xarray.Dataset`` (instance × frame)."""
    from .units import describe
    xr = _xarray()
    if {"variable", "value"} <= set(timeseries.columns):
        wide = timeseries.pivot_table(index=["instance", "t"], columns="variable", values="value",
                                      aggfunc="first").reset_index()
        wide.columns.name = None
    else:
        wide = timeseries
    if not {"instance", "t"} <= set(wide.columns):
        from ..arguments import ArgumentError
        raise ArgumentError("timeseries: a table with instance and t columns is required")
    wide = wide.sort_values(["instance", "t"], kind="stable")
    frame = wide.groupby("instance").cumcount().rename("frame")
    indexed = wide.set_index([wide["instance"], frame]).drop(columns=["instance"])
    ds = xr.Dataset.from_dataframe(indexed)
    ds = ds.set_coords("t")
    for name in ds.data_vars:
        d = describe(str(name))
        if d:
            ds[name].attrs.update(unit=d[0], doc=d[1])
    ds["t"].attrs.update(unit="s", doc="the instance's recorded time of the frame")
    return ds


def long_table(ds) -> pd.DataFrame:
    """The long view of a series Dataset: instance, t, variable, value (frames that an instance
    did not record, NaN in the Dataset, left out)."""
    frame = ds.to_dataframe().reset_index()
    out = frame.melt(id_vars=["instance", "frame", "t"], var_name="variable", value_name="value")
    return out.dropna(subset=["t", "value"]).drop(columns="frame").reset_index(drop=True)
