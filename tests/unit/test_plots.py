"""Plots a reader can trust: a heat map prints each cell's value, members and interval, greys
an empty cell, marks censored members, says when its grid is not to scale and goes logarithmic
when one column would saturate a linear scale; the convergence plot shows p_exceed."""
import numpy as np
import pandas as pd
import pytest

import tisolar.io.plotting as plotting


@pytest.fixture
def captured(monkeypatch):
    figs = []

    def keep(fig, path, dpi=110):
        figs.append(fig)
        return path
    monkeypatch.setattr(plotting, "save", keep)
    return figs


def _map(values):
    x = [5e-5, 1e-4, 2e-4, 8e-4]
    rows = [dict(cx=cx, sy=sy, mean=v, mean_low=0.9 * v, mean_high=1.1 * v, count=16)
            for (cx, v) in zip(x, values) for sy in (0.0, 2.0)]
    return pd.DataFrame(rows)


def test_a_heat_map_prints_what_each_cell_rests_on(captured, tmp_path):
    t = _map([1e-9, 2e-9, 4e-9, 8e-7])                      # the last column: 400× the first
    t.loc[0, ["mean", "mean_low", "mean_high", "count"]] = [np.nan, np.nan, np.nan, 0]
    plotting.plot_heatmap(t, "cx", "sy", "mean", tmp_path / "m.png", label="wear")
    ax = captured[0].axes[0]
    texts = [tt.get_text() for tt in ax.texts]
    assert "n = 0" in texts
    assert any("[1.8e-09, 2.2e-09]" in tt and "n = 16" in tt for tt in texts)
    assert "not to scale" in ax.get_xlabel() and "not to scale" not in ax.get_ylabel()
    from matplotlib.colors import LogNorm
    assert isinstance(ax.images[0].norm, LogNorm)
    assert "log scale" in captured[0].axes[1].get_ylabel()


def test_a_heat_map_of_a_narrow_range_stays_linear_and_marks_censored_members(captured, tmp_path):
    t = _map([1.0, 1.2, 1.1, 1.3]).assign(censored=[0, 3, 0, 0, 0, 0, 0, 0])
    plotting.plot_heatmap(t, "cx", "sy", "mean", tmp_path / "m.png", label="settling time [s]")
    ax = captured[0].axes[0]
    from matplotlib.colors import LogNorm
    assert not isinstance(ax.images[0].norm, LogNorm)
    assert sum("+3 never" in tt.get_text() for tt in ax.texts) == 1


def test_the_convergence_plot_shows_the_exceedance_probability(captured, tmp_path):
    from tisolar.study.statistics import convergence_table
    rng = np.random.default_rng(0)
    s = pd.DataFrame({"instance": range(64), "status": "finished", "w": rng.lognormal(size=64)})
    tab = convergence_table(s, ["w"], exceed={"w": 2.0})
    plotting.plot_convergence(tab, tmp_path / "c.png")
    axes = captured[0].axes
    assert len(axes) == 2 and "P(" in axes[1].get_ylabel() and len(axes[1].lines) == 1


def test_the_ecdf_carries_its_confidence_band(captured, tmp_path):
    rng = np.random.default_rng(1)
    s = pd.DataFrame({"instance": range(50), "status": "finished", "w": rng.normal(size=50)})
    plotting.plot_distributions(s, ["w"], tmp_path / "d.png")
    ax = captured[0].axes[1]
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    eps = np.sqrt(np.log(40) / 100)                           # DKW at n = 50
    assert band.max() <= 1.0 and (band.max() - band.min()) > 0.9
    assert "n = 50" in ax.get_legend_handles_labels()[1][0] and eps == pytest.approx(0.192, abs=1e-3)
