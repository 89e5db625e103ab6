"""What tisolar refuses, and how: every bad input is one `error:` line naming the argument or
the key, exit code 2, no traceback, nothing written, and no simulation started."""
import math
import socket

import pytest

from tisolar import expr
from tisolar.cli import main, parse_value

GRID = "[grid]\nclearance = [1e-4]\n"

# (arguments, text the error line must contain); "OUT" is replaced by the output folder
CLI_CASES = [
    (["run", "--t-end", "-1"], "--t-end"),
    (["run", "--t-end", "0"], "--t-end"),
    (["run", "--t-end", "nan"], "--t-end"),
    (["run", "--t-end", "inf"], "--t-end"),
    (["run", "--t-end", "1e9"], "--t-end 1e+09 s"),
    (["run", "--output-dt", "0"], "--output-dt"),
    (["run", "--output-dt", "nan"], "--output-dt"),
    (["run", "--t-end", "1", "--output-dt", "2"], "--output-dt 2 s is longer"),
    (["run", "--arch", "foo"], "--arch"),
    (["run", "--model", "IV"], "unknown model 'IV'"),
    (["run", "--set", "spring.preload_angle=9**9**9"], "exponents must be integers"),
    (["run", "--set", "spring.preload_angle='a'*10**10"], "spring.preload_angle"),
    (["run", "--set", "spring.preload_angle=1/0"], "division by zero"),
    (["run", "--set", "spring.preload_angle=pi/0"], "division by zero"),
    (["run", "--set", "spring.preload_angle=2**10000"], "exponents must be integers"),
    (["run", "--set", "spring.preload_angle='ab'*3"], "spring.preload_angle"),
    (["run", "--set", "spring.preload_angle=True"], "spring.preload_angle = True"),
    (["run", "--set", "spring.preload_angle"], "--set expects section.field=value"),
    (["run", "--set", "preload_angle=1.5", "--set", "spring.preload_angle=1.6"], "both set spring.preload_angle"),
    (["run", "--set", "clearance=1e-4", "--set", "joint.sleeve_radius=0.0102"], "both set joint.sleeve_radius"),
    (["paper", "--figures", "abc"], "--figures"),
    (["paper", "--figures", "3"], "--figures"),
    (["paper", "--t-end", "-5"], "--t-end"),
    (["validate", "--only", "bogus"], "--only 'bogus'"),
    (["ensemble", "STUDY", "--workers", "0", "--scheduler", "dask"], "--workers"),
    (["ensemble", "STUDY", "--workers", "2"], "need --scheduler dask"),
    (["ensemble", "STUDY", "--n", "4"], "--n needs a [sample] or [sensitivity] table"),
    (["ensemble", "STUDY", "--seed", "-1"], "--seed"),
    (["ensemble", "STUDY", "--quick"], "no [quick] table"),
    (["ensemble", "STUDY", "--set", "spring.preload_angle=1/0"], "division by zero"),
    (["ensemble", "MISSING"], "no such file"),
    (["ensemble", "FOLDER"], "is a folder"),
    (["ensemble", "BINARY"], "not a text (TOML) file"),
    # one parameter set in two places: the row's value would win without a word
    (["ensemble", "STUDY", "--set", "clearance=2e-4"], "--set clearance and [grid] clearance both set joint.sleeve_radius"),
    (["ensemble", "STUDY", "--set", "joint.sleeve_radius=0.0102"], "both set joint.sleeve_radius"),
    (["ensemble", "OVERRIDDEN", "--set", "preload_angle=2.0"], "--set preload_angle and"),
]

# (study file text, text the error line must contain)
STUDY_CASES = [
    ('t_end = "abc"\n' + GRID, "t_end = 'abc' is invalid"),
    ("t_end = inf\n" + GRID, "t_end = inf is invalid"),
    ("t_end = -1\n" + GRID, "t_end = -1 is invalid"),
    ('seed = "abc"\n' + GRID, "seed = 'abc' is invalid"),
    ("chunk_size = 2.5\n" + GRID, "chunk_size = 2.5 is invalid"),
    ("chunk_size = 0\n" + GRID, "chunk_size = 0 is invalid"),
    ('arch = "tpu"\n' + GRID, "arch = 'tpu' is invalid"),
    ('settle_by = "bad"\n' + GRID, "settle_by = 'bad' is invalid"),
    ("base = 3\n" + GRID, "base = 3 is invalid"),
    ('base = "IV"\n' + GRID, "unknown model 'IV'"),
    ("overrides = 5\n" + GRID, "[overrides] must be a table"),
    ("[overrides]\n'spring.preload_angle' = nan\n" + GRID, "spring.preload_angle = nan"),
    (GRID + "[maps]\nwear = 3\n", "[maps.wear] must be a table"),
    (GRID + "[maps.wear]\nx = 'clearence'\n", "x = 'clearence': not a column"),
    (GRID + "[maps.stability]\nx = 'joint.clearance'\ny = 'nothing'\n", "y = 'nothing': not a column"),
    (GRID + "[maps.stability]\nx = 'joint.clearance'\n", "needs x and y"),
    (GRID + "[mc]\ncolumns = ['max_wear']\n", "'max_wear' is not a column"),
    (GRID + "[mc]\ncolumns = ['max_wear_depth']\n[mc.exceed]\nmax_wear_depth = 'lots'\n", "max_wear_depth = 'lots'"),
    (GRID + "[outputs]\ntimeseries = ['body_thetaa']\n", "unknown channels"),
    (GRID + "[outputs]\ntimeseries = 'body_theta'\n", "timeseries = 'body_theta' is invalid"),
    ("[sample]\nn = 4\n[sample.dists]\nx = 3.0\n", "[sample.dists.x] must be a table"),
    ("[sample]\nn = 4\n[sample.dists.clearance]\ndist = 'uniform'\nlo = 'x'\nhi = 2e-4\n", "lo = 'x' is invalid"),
    ("[sample]\nn = 4\n[sample.dists.clearance]\ndist = 'gauss'\n", "dist = 'gauss' is invalid"),
    ("[sample]\nn = 0\n[sample.dists.clearance]\ndist = 'uniform'\nlo = 1e-4\nhi = 2e-4\n", "n = 0 is invalid"),
    ("[sample]\nn = true\n[sample.dists.clearance]\ndist = 'uniform'\nlo = 1e-4\nhi = 2e-4\n", "n = True"),
    ("[sample]\nmethod = 'sobolev'\nn = 4\n", "method = 'sobolev' is invalid"),
    ("[grid]\npreload_angle = [nan, 1.5]\n", "preload_angle[0] = nan"),
    ("[grid]\npreload_angle = []\n", "non-empty list"),
    ("[grid]\nspring.preload_angle = [1.5]\n", "must be quoted"),
    ("[grid]\npreload_angle = [1.5]\n'spring.preload_angle' = [1.5]\n", "both set spring.preload_angle"),
    ("[grid]\nclearance = [1e-4]\nsleeve_radius = [0.0102]\n", "both set joint.sleeve_radius"),
    ("[grid]\npreload_angel = [1.5]\n", "preload_angel"),
    ("[grid]\nclearance = ['1/0']\n", "division by zero"),
    ("[sample]\nn = 10_000_000\n[sample.dists.clearance]\ndist = 'uniform'\nlo = 1e-4\nhi = 2e-4\n",
     "10,000,008 instances"),            # the sample and its 8 noise-floor replicates
    ("t_end = 1e9\n" + GRID, "GiB of memory per batch"),
    ("nme = 'x'\n" + GRID, "unknown key(s) 'nme'"),
    ("t_end = 1.0\n", "give a [grid], a [sample]"),
    ("[grid\n", "s.toml"),
    ("[overrides]\nclearance = 2e-4\n" + GRID, "[overrides] clearance and [grid] clearance both set"),
    ("[overrides]\npreload_angle = 2.0\n[sample]\nn = 4\n[sample.dists.'spring.preload_angle']\ndist = 'uniform'\n"
     "lo = 1.0\nhi = 2.0\n", "[sample.dists.spring.preload_angle] both set spring.preload_angle"),
    ("[grid]\npreload_angle = [1.5]\n[sample]\nn = 4\nnoise_replicates = 0\n[sample.dists.'spring.preload_angle']\n"
     "dist = 'uniform'\nlo = 1.0\nhi = 2.0\n", "[grid] preload_angle and [sample.dists.spring.preload_angle]"),
    # statistics of a word, or of a metric no instance's model has: refused now, not after the run
    ("base = 'CJ-M'\n" + GRID + "[mc]\ncolumns = ['status']\n", "[mc] columns = 'status': it is a word"),
    ("base = 'CJ-M'\n" + GRID + "[mc]\ncolumns = ['joint.kind']\n", "it is a word"),
    ("base = 'CJ-M'\n" + GRID + "[maps.wear]\nx = 'clearance'\nvalue = 'fail_reason'\n", "value = 'fail_reason'"),
    ("base = 'IJ-M'\n[grid]\npreload_angle = [1.5]\n[mc]\ncolumns = ['max_wear_depth']\n",
     "only a model with a clearance joint"),
    ("base = 'IJ-M'\n[grid]\npreload_angle = [1.5]\n[mc]\ncolumns = ['max_abs_dT_root']\n", "the thermal FEM"),
    ("base = 'IJ-M'\n[grid]\npreload_angle = [1.5]\n[maps.wear]\nx = 'preload_angle'\n",
     "[maps.wear] value (default) = 'max_wear_depth'"),
]


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if anything reaches the engine or a sampler after a bad input."""
    import tisolar.sim.engine
    import tisolar.studyfile

    def forbidden(*a, **k):
        raise AssertionError("a refused input reached the simulation")
    monkeypatch.setattr(tisolar.sim.engine, "get_engine", forbidden)
    import tisolar.study.sensitivity
    monkeypatch.setattr(tisolar.studyfile, "draw_sample", forbidden)
    monkeypatch.setattr(tisolar.study.sensitivity, "saltelli_design", forbidden)


def _refused(argv, tmp_path, capsys, match):
    before = sorted(p.name for p in tmp_path.iterdir())
    try:
        rc = main(argv)
    except SystemExit as e:         # argparse's own refusals
        rc = e.code
    out, err = capsys.readouterr()
    assert rc == 2, (argv, out, err)
    assert "error:" in err and match in err, (argv, err)
    assert "Traceback" not in err + out
    assert sorted(p.name for p in tmp_path.iterdir()) == before, "a refused input wrote something"


@pytest.mark.parametrize("argv,match", CLI_CASES, ids=[" ".join(a) for a, _ in CLI_CASES])
def test_bad_arguments_are_refused_before_any_work(argv, match, tmp_path, capsys, no_simulation):
    (tmp_path / "study.toml").write_text(GRID)
    (tmp_path / "folder").mkdir()
    (tmp_path / "binary.toml").write_bytes(b"\x00\x01\xff\xfe")
    (tmp_path / "overridden.toml").write_text("[overrides]\npreload_angle = 2.1\n" + GRID)
    names = {"STUDY": "study.toml", "MISSING": "missing.toml", "FOLDER": "folder", "BINARY": "binary.toml",
             "OVERRIDDEN": "overridden.toml"}
    argv = [str(tmp_path / names[a]) if a in names else a for a in argv] + ["--out", str(tmp_path / "out")]
    _refused(argv, tmp_path, capsys, match)


@pytest.mark.parametrize("text,match", STUDY_CASES, ids=[t.splitlines()[-1][:40] for t, _ in STUDY_CASES])
def test_bad_study_files_are_refused_before_any_work(text, match, tmp_path, capsys, no_simulation):
    f = tmp_path / "s.toml"
    f.write_text(text)
    _refused(["ensemble", str(f), "--out", str(tmp_path / "out")], tmp_path, capsys, match)


def test_study_errors_name_the_file(tmp_path, capsys, no_simulation):
    f = tmp_path / "named.toml"
    f.write_text("t_end = 'abc'\n" + GRID)
    _refused(["ensemble", str(f)], tmp_path, capsys, "named.toml: t_end")


def test_output_folders_that_cannot_be_used(tmp_path, capsys, no_simulation):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "thesis.tex").write_text("years of work")
    for out, match in [(tmp_path / "afile", "is a file"), (tmp_path / "afile" / "sub", "is a file"),
                       (tmp_path / "foreign", "tisolar did not make")]:
        _refused(["run", "--t-end", "0.1", "--out", str(out)], tmp_path, capsys, match)
    assert (tmp_path / "foreign" / "thesis.tex").read_text() == "years of work"


def test_a_run_is_refused_in_a_study_folder(tmp_path, capsys, no_simulation):
    from tisolar.io.outdir import OutDir
    study = tmp_path / "study"
    OutDir(study, "study", identity="abc").acquire(name="mc").release()
    (study / "summary.parquet").write_text("the study's table")
    _refused(["run", "--t-end", "0.1", "--out", str(study)], tmp_path, capsys, "results of a tisolar study 'mc'")
    assert (study / "summary.parquet").read_text() == "the study's table"


def test_a_held_folder_is_refused_to_a_second_process(tmp_path):
    import subprocess
    import sys
    from tisolar.io.outdir import OutDir
    out = tmp_path / "busy"
    with OutDir(out, "run"):
        p = subprocess.run([sys.executable, "-m", "tisolar.cli", "run", "--t-end", "0.1", "--quiet", "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "is in use by pid" in p.stderr and "Traceback" not in p.stderr
    assert not (out / "summary.parquet").exists()
    # released: a second holder in this process gets it now
    with OutDir(out, "run"):
        pass


def test_dask_address_that_does_not_answer(tmp_path, capsys, no_simulation):
    pytest.importorskip("distributed")
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()                       # nothing listens there now
    f = tmp_path / "s.toml"
    f.write_text("t_end = 0.1\n" + GRID)
    try:
        rc = main(["ensemble", str(f), "--scheduler", "dask", "--address", f"tcp://127.0.0.1:{port}",
                   "--out", str(tmp_path / "out"), "--quiet"])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2 and "cannot reach a Dask scheduler" in err and "Traceback" not in err


@pytest.mark.parametrize("text,value", [("0.75*pi", 0.75 * math.pi), ("90.5*deg", math.radians(90.5)),
                                        ("-2e-4", -2e-4), ("(1+2)*3", 9.0), ("10**-4", 1e-4), ("2*mm", 2e-3),
                                        ("2**-2", 0.25), ("+3", 3.0)])
def test_expressions_accepted(text, value):
    assert expr.evaluate(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text,match", [("9**9**9", "exponents"), ("2**10000", "exponents"), ("2**0.5", "exponents"),
                                        ("1/0", "division by zero"), ("0**-1", "division by zero"),
                                        ("'ab'*3", "not a number"), ("True", "not a number"),
                                        ("__import__('os')", "only numbers"), ("x+1", "unknown name 'x'"),
                                        ("1e308*10", "not a finite"), ("1+" * 150 + "1", "too long"),
                                        ("-" * 150 + "1", "too complex"), ("1 +", "not a number")])
def test_expressions_refused(text, match):
    with pytest.raises(expr.ExprError, match=match):
        expr.evaluate(text)


def test_parse_value_keeps_words_and_refuses_bad_numbers():
    assert parse_value("clearance") == "clearance" and parse_value("ideal") == "ideal"
    assert parse_value("yes") is True and parse_value("none") is None
    assert parse_value("__import__('os')") == "__import__('os')"       # a word, never evaluated
    with pytest.raises(expr.ExprError):
        parse_value("1/0")


def test_simulate_refuses_what_it_cannot_run():
    from tisolar import preset, simulate
    with pytest.raises(TypeError, match="preset name"):
        simulate("III", t_end=1.0)
    with pytest.raises(ValueError, match="t_end"):
        simulate(preset("III"), t_end=float("nan"))
    from tisolar.sim.limits import LimitError
    with pytest.raises(LimitError, match="GiB of memory"):
        simulate(preset("III"), t_end=1e9)


def test_a_parameter_the_model_ignores_is_one_warning_line(tmp_path, capsys, monkeypatch):
    import tisolar.study.ensemble

    def stop(*a, **k):
        raise SystemExit(7)              # the warning comes before the run; nothing need run
    monkeypatch.setattr(tisolar.study.ensemble, "run_ensemble", stop)
    f = tmp_path / "s.toml"
    f.write_text("base = 'IJ-M'\n[overrides]\n'joint.friction_coefficient' = 0.3\n[grid]\npreload_angle = [2.0]\n")
    with pytest.raises(SystemExit):
        main(["ensemble", str(f), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "friction_coefficient" in ln]
    assert lines == ["warning: overrides['joint.friction_coefficient'] sets joint.friction_coefficient, which has "
                     "no effect here: the joint is 'ideal'; only a clearance joint (joint.kind = 'clearance') reads it"]


def test_a_tables_columns_may_share_a_field_row_by_row(tmp_path, no_simulation):
    """A table's clearance and sleeve-radius columns, one of them empty in each row, set the
    field once per row: accepted; an override beside either is refused, and so is a row that
    sets both."""
    from tisolar.studyfile import StudyFileError, load_study
    (tmp_path / "rows.csv").write_text("model,clearance,joint.sleeve_radius\nCJ-M,1e-4,\nCJ-M,,0.0102\n")
    f = tmp_path / "s.toml"
    f.write_text("table = 'rows.csv'\nt_end = 0.1\n")
    assert len(load_study(f).study.params) == 2
    f.write_text("table = 'rows.csv'\nt_end = 0.1\n[overrides]\n'joint.sleeve_radius' = 0.0103\n")
    with pytest.raises(StudyFileError, match=r"\[overrides\] joint.sleeve_radius and the table's column 'clearance'"):
        load_study(f)
    (tmp_path / "rows.csv").write_text("model,clearance,joint.sleeve_radius\nCJ-M,1e-4,0.0102\n")
    f.write_text("table = 'rows.csv'\nt_end = 0.1\n")
    with pytest.raises(StudyFileError, match="both set joint.sleeve_radius"):
        load_study(f)
