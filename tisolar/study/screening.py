"""Morris screening (elementary effects): which inputs can be dropped before a Saltelli design,
from r (d + 1) runs — SALib's trajectories and estimators (``SALib.sample.morris``,
``SALib.analyze.morris``), on the study's own input distributions.

The trajectories move on a grid of ``levels`` values per input in the unit cube; each grid value
u = k/(p − 1) is mapped to the probability (k + ½)/p — the centre of its stratum, so a normal
or lognormal input is never asked for its 0 or 1 quantile — and then through the input's own
``ppf``. The elementary effects are taken in the unit cube (per unit of an input's stratum range,
Campolongo et al. 2007's reading for inputs that are not uniform): μ* ranks the inputs' overall
influence, σ their non-linearity and interaction; μ* carries SALib's bootstrap interval.
SALib is an extra (``pip install 'tisolar[uq]'``).
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["MorrisDesign", "morris_design", "require_salib"]


def require_salib():
    try:
        import SALib  # noqa: F401
    except ImportError:
        raise ImportError("Morris screening needs the optional dependency 'SALib': pip install 'tisolar[uq]'") from None


class MorrisDesign:
    """The runs of a Morris design and how to read the outputs back.

    Attributes:
        table: one row per run (r (d + 1) rows, trajectory by trajectory), the inputs' values;
            ``unit``: the same runs in the unit cube (the trajectories' grid), (rows, d).
        inputs: the inputs, in order; trajectories: r; levels: p.
    """

    def __init__(self, table: pd.DataFrame, unit: np.ndarray, inputs: Sequence[str], trajectories: int, levels: int):
        self.table, self.unit, self.inputs = table, unit, list(inputs)
        self.trajectories, self.levels = trajectories, levels

    def problem(self) -> dict:
        return dict(num_vars=len(self.inputs), names=list(self.inputs), bounds=[[0.0, 1.0]] * len(self.inputs))

    def analyze(self, y, *, level: float = 0.95, n_boot: int = 1000, seed: int = 0) -> pd.DataFrame:
        """μ, μ* (with its bootstrap interval ``mu_star_low``/``mu_star_high``) and σ of the
        elementary effects of ``y`` (outputs in run order; a trajectory with a NaN output, a
        failed run, is dropped whole): one row per input, with ``trajectories`` used."""
        from SALib.analyze import morris

        from .. import arguments as arg
        level, n_boot = arg.level(level), arg.count(n_boot, "n_boot")
        y = np.asarray(y, float)
        if y.shape != (len(self.table),):
            raise arg.ArgumentError(f"y: {y.shape[0] if y.ndim else 0} outputs for a design of {len(self.table)} runs")
        d = len(self.inputs)
        per = y.reshape(self.trajectories, d + 1)
        keep = np.all(np.isfinite(per), axis=1)
        if keep.sum() < 2:
            raise arg.ArgumentError(f"{int(keep.sum())} complete trajectories are too few for Morris screening")
        x = self.unit.reshape(self.trajectories, d + 1, d)[keep].reshape(-1, d)
        res = morris.analyze(self.problem(), x, per[keep].reshape(-1), num_resamples=n_boot, conf_level=level,
                             num_levels=self.levels, seed=seed)
        mu_star, conf = np.asarray(res["mu_star"], float), np.asarray(res["mu_star_conf"], float)
        return pd.DataFrame(dict(input=self.inputs, mu=np.asarray(res["mu"], float), mu_star=mu_star,
                                 mu_star_low=mu_star - conf, mu_star_high=mu_star + conf,
                                 sigma=np.asarray(res["sigma"], float), trajectories=int(keep.sum())))


def morris_design(dists: Mapping[str, object], trajectories: int, seed: int, levels: int = 4) -> MorrisDesign:
    """r (d + 1) runs (``trajectories`` = r) on a ``levels``-value grid of each input's
    distribution (each with a ``ppf``)."""
    require_salib()
    from SALib.sample import morris

    from .. import arguments as arg
    trajectories = arg.count(trajectories, "trajectories", 2)
    levels = arg.count(levels, "levels", 2)
    if levels % 2:
        raise arg.ArgumentError(f"levels = {levels} is invalid: an even number is required (Morris' jump of "
                                "p / (2 (p − 1)) lands on the grid only then)")
    names = list(dists)
    if not names:
        raise arg.ArgumentError("dists: at least one input is required")
    d = len(names)
    unit = morris.sample(dict(num_vars=d, names=names, bounds=[[0.0, 1.0]] * d), N=trajectories,
                         num_levels=levels, seed=seed)
    prob = (unit * (levels - 1) + 0.5) / levels
    table = pd.DataFrame({k: np.asarray(dists[k].ppf(prob[:, j]), float) for j, k in enumerate(names)})
    return MorrisDesign(table, unit, names, trajectories, levels)
