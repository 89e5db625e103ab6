"""Wear over a mission (issue 16): the shipped life study end to end in its quick form, the
extrapolation's bound per update, resume after a crash, and what a life study refuses."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tisolar.cli import main
from tisolar.life.mission import LifeError, LifeSettings, extrapolate_wear, run_life, smooth_profile
from tisolar.study.spec import EnsembleStudy

ROOT = Path(__file__).resolve().parents[2]


def test_quick_life_study_end_to_end(tmp_path):
    out = tmp_path / "life"
    assert main(["life", str(ROOT / "studies" / "wear_life.toml"), "--quick", "--quiet", "--out", str(out)]) == 0
    import tisolar
    u = pd.read_parquet(out / "life_updates.parquet")
    s = pd.read_parquet(out / "life_summary.parquet")
    for f in ("life_map.csv", "life_map_wear.png", "life_depth.png", "life_profiles.png", "life_profiles.parquet"):
        assert (out / f).is_file(), f
    assert (s["life_status"] == "finished").all() and (s["mission_cycles"] == 1e7).all()
    beta = 0.05                                   # [quick.life] max_update_fraction
    c = s.set_index("instance")["joint.clearance"]
    for i, g in u.groupby("instance"):
        assert (g["update"].to_numpy() == np.arange(len(g))).all()
        assert np.all(np.diff(g["cycles_end"]) > 0) and np.all(np.diff(g["wear_depth_end"]) >= 0)
        assert np.all(g["cycles_start"].to_numpy()[1:] == g["cycles_end"].to_numpy()[:-1])
        # the bound per update: the profile grows by at most β c (the smoothed increment's peak)
        assert np.all(g["cycles_in_update"] * g["cycle_wear_depth"] <= beta * c[i] * (1 + 1e-9))
        assert len(g) >= 2                        # the mission needs more than one update
    assert s["life_wear_depth"].min() > 0
    # the cells' members are a grid (no random draws): a spread, not a confidence interval
    from tisolar.study.tables import SPREAD_MEMBERS
    lm = pd.read_csv(out / "life_map.csv")
    assert (lm["interval"] == SPREAD_MEMBERS).all() and lm["life_wear_depth_ci_low"].isna().all()
    assert np.allclose(s["life_effective_clearance"], s["joint.clearance"] + s["life_contact_depth"])
    assert np.all(s["life_contact_depth"] <= s["life_wear_depth"] * (1 + 1e-12))
    # the final profile of every instance is in the profiles table, and its max is the depth
    p = pd.read_parquet(out / "life_profiles.parquet")
    last = p[p["update"] == p.groupby("instance")["update"].transform("max")]
    assert np.allclose(last.groupby("instance")["wear_depth"].max().to_numpy(), s["life_wear_depth"].to_numpy())
    back = tisolar.load(out)                      # the folder reads back as the result that wrote it
    pd.testing.assert_frame_equal(back.updates, u)
    assert back.metadata["life"]["cycles"] == 1e7 and back.wall_time > 0


def _synthetic_study(n=3):
    return EnsembleStudy(params=pd.DataFrame({"clearance": [1e-4, 2e-4, 4e-4][:n]}), base="CJ-M", t_end=1.0,
                         name="synthetic")


def _groove_cycle(calls):
    """A duty cycle without the simulation: a groove at 30° whose wear rate grows with the
    local depth (as a loosening joint's would)."""
    ph = np.radians(np.arange(360) - 179.5)

    def cycle(active, W):
        calls.append(len(active))
        base = 1e-11 * np.exp(-0.5 * ((ph - 0.5) / 0.2) ** 2)
        return base[None, :] * (1 + 1e4 * W.max(axis=1, keepdims=True)), [dict(status="finished")] * len(active)
    return cycle


def test_life_resumes_after_a_crash_with_the_same_result(tmp_path):
    settings = LifeSettings(cycles=5e6, max_update_fraction=0.02)
    ref = run_life(_synthetic_study(), settings, cycle=_groove_cycle([]), progress=False)
    calls = []
    crash = _groove_cycle(calls)

    def crashing(active, W):
        if len(calls) == 3:
            raise KeyboardInterrupt
        return crash(active, W)
    with pytest.raises(KeyboardInterrupt):
        run_life(_synthetic_study(), settings, cycle=crashing, out_dir=tmp_path, progress=False)
    with pytest.raises(LifeError, match="--resume"):
        run_life(_synthetic_study(), settings, cycle=_groove_cycle([]), out_dir=tmp_path, progress=False)
    calls2 = []
    res = run_life(_synthetic_study(), settings, cycle=_groove_cycle(calls2), out_dir=tmp_path, resume=True,
                   progress=False)
    assert len(calls2) == len(ref.updates["update"].unique()) - 3      # only the updates not checkpointed ran
    pd.testing.assert_frame_equal(res.updates, ref.updates)
    pd.testing.assert_frame_equal(res.profiles, ref.profiles)
    # other settings are another study: its checkpoints are refused
    with pytest.raises(LifeError, match="another life study"):
        run_life(_synthetic_study(), LifeSettings(cycles=4e6, max_update_fraction=0.02), cycle=_groove_cycle([]),
                 out_dir=tmp_path, resume=True, progress=False)


def test_extrapolation_bound_and_accelerating_wear():
    st = extrapolate_wear(_groove_cycle([]), np.array([1e-4, 4e-4]), 360,
                          LifeSettings(cycles=5e6, max_update_fraction=0.01, smoothing_deg=0))
    rows = pd.DataFrame(st["rows"])
    for i, c in enumerate((1e-4, 4e-4)):
        g = rows[rows["instance"] == i]
        step = g["wear_depth_end"] - g["wear_depth_start"]
        assert np.all(step <= 0.01 * c * (1 + 1e-12))
        assert np.all(np.diff(g["cycle_wear_depth"]) > 0)            # the synthetic wear accelerates
    assert np.all(st["cycles"] == 5e6) and st["updates"].max() < 200


def test_smoothing_keeps_area_and_sign(rng):
    prof = np.zeros((2, 360))
    prof[0, 100] = 1e-9
    prof[1] = rng.random(360) * 1e-10
    sm = smooth_profile(prof, 5.0)
    assert np.allclose(sm.sum(axis=1), prof.sum(axis=1), rtol=1e-12) and sm.min() >= 0
    assert sm[0].max() < 0.2 * prof[0].max()          # a single-bin spike is spread over ~±5°
    assert np.array_equal(smooth_profile(prof, 0.0), prof)
    uniform = np.full((1, 360), 3e-9)
    assert np.allclose(smooth_profile(uniform, 5.0), uniform, rtol=1e-12)


@pytest.mark.parametrize("text,match", [
    ("[life]\nmax_update_fraction = 0.01\n", "needs cycles"),
    ("[life]\ncycles = -5\n", "cycles = -5"),
    ("[life]\ncycles = 1e5\nmax_update_fraction = 0.9\n", "at most 0.5"),
    ("[life]\ncycles = 1e5\nsmoothing_deg = 400\n", "smoothing_deg"),
    ("[life]\ncycles = 1e5\nmax_updates = 0\n", "max_updates"),
    ("[life]\ncycles = 1e5\nx = \"joint.clearence\"\n", "not a parameter column"),
    ("[life]\ncycles = 1e5\nbogus = 1\n", "unknown key"),
])
def test_bad_life_tables_are_refused(text, match, tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('base = "CJ-M"\nt_end = 1.0\n[grid]\nclearance = [1e-4]\n' + text)
    rc = main(["life", str(f), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and "error:" in err and match in err, err
    assert not (tmp_path / "out").exists()


def test_life_needs_clearance_joints_and_ensemble_refuses_life_studies(tmp_path, capsys):
    f = tmp_path / "ideal.toml"
    f.write_text('base = "IJ-M"\nt_end = 1.0\n[grid]\n"spring.stiffness" = [1.0]\n[life]\ncycles = 10\n')
    assert main(["life", str(f), "--out", str(tmp_path / "o1")]) == 2
    assert "clearance joints" in capsys.readouterr().err
    assert main(["ensemble", str(ROOT / "studies" / "wear_life.toml"), "--out", str(tmp_path / "o2")]) == 2
    assert "tisolar life" in capsys.readouterr().err
    with pytest.raises(LifeError):
        LifeSettings(cycles=math.nan)


def test_curvature_limit_keeps_the_groove_within_the_pin():
    from tisolar.life.mission import curvature_excess, limit_curvature
    ph = np.radians(np.arange(360) - 179.5)
    c = 2e-4
    narrow = 5e-6 * np.exp(-0.5 * (ph / np.radians(3)) ** 2)       # 3°-wide, 2.5 % of c: too curved
    assert curvature_excess(narrow, c, 0.5) > 0
    out, sigma = limit_curvature(narrow, c, 0.5)
    assert sigma > 0 and curvature_excess(out, c, 0.5) <= 0
    from tisolar.life.mission import smooth_profile as smooth
    assert curvature_excess(smooth(narrow, 0.99 * sigma), c, 0.5) > 0          # the least σ
    assert abs(out.sum() - narrow.sum()) <= 1e-12 * narrow.sum() and out.min() >= 0
    gentle = 1e-6 * (1 + np.cos(ph))                              # an eccentric wear, far within the pin
    same, s0 = limit_curvature(gentle, c, 0.5)
    assert s0 == 0 and np.array_equal(same, gentle)
