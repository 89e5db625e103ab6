"""`tisolar paper` on a short horizon: every figure file and every claim row is produced."""
import pandas as pd

from tisolar.cli import main
from tisolar.paper import FIGURES


def test_paper_reduced(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), "--t-end", "3", "--quiet"]) == 0
    for n in FIGURES:
        f = tmp_path / f"fig{n:02d}.png"
        assert f.exists() and f.stat().st_size > 5000, f
    claims = pd.read_csv(tmp_path / "claims.csv")
    assert len(claims) >= 8
    assert claims["our_value"].notna().all() and claims["verdict"].notna().all()
    assert (claims["our_value"].astype(str).str.len() > 0).all()
    text = (tmp_path / "claims.md").read_text()
    assert "| claim | paper | ours | verdict | comment |" in text
    summary = pd.read_parquet(tmp_path / "summary.parquet")
    assert list(summary["model"]) == ["I", "II", "III", "IJ-T", "IJ-M", "IJ-T-M", "CJ-T", "CJ-M", "CJ-T-M",
                                      "IJ-0", "CJ-0"]
    assert (summary["status"] == "finished").all()


def test_superposition_error_is_zero_for_a_linear_system_and_not_for_a_nonlinear_one():
    import numpy as np

    from tisolar.paper import superposition_error
    t = np.linspace(0, 10, 2001)

    def respond(load):              # a linear oscillator driven by the load: responses add
        from scipy.integrate import solve_ivp
        sol = solve_ivp(lambda s, y: [y[1], -4.0 * y[0] - 0.2 * y[1] + load(s)], (0, 10), [0.0, 0.0],
                        t_eval=t, rtol=1e-11, atol=1e-13, max_step=0.01)
        return sol.y[0]
    thermal = lambda s: 1.0 * (1 - np.exp(-s / 2.0))            # noqa: E731 — peaks late
    motion = lambda s: 2.0 * np.exp(-((s - 1.0) / 0.2) ** 2)     # noqa: E731 — peaks early
    zero = np.zeros_like(t)
    lin = superposition_error(respond(lambda s: thermal(s) + motion(s)), respond(thermal), respond(motion), zero)
    assert lin < 1e-6
    # the old amplitude ratio says "not additive" for the same linear system
    y_tm, y_t, y_m = respond(lambda s: thermal(s) + motion(s)), respond(thermal), respond(motion)
    assert np.abs(y_tm).max() / (np.abs(y_t).max() + np.abs(y_m).max()) < 0.9
    # a clipped (one-sided) response does not superpose
    clip = lambda y: np.maximum(y, 0.05)                         # noqa: E731
    assert superposition_error(clip(y_tm), clip(y_t), clip(y_m), clip(zero)) > 0.05
