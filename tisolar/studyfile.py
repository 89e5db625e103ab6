"""Study files (TOML) → :class:`tisolar.study.ensemble.EnsembleStudy` plus the maps to draw.

Top-level keys: ``name, arch, base, t_end, output_dt, chunk_size, seed, settle_time,
attitude_threshold, settle_by, table`` and the tables ``[overrides]``, ``[grid]``,
``[sample]`` (``method`` = one of :data:`tisolar.study.sampling.SAMPLERS`, ``n``,
``[sample.dists.<param>]``), ``[sensitivity]`` (``method = "sobol"``, ``n``, ``outputs``,
``[sensitivity.dists.<param>]``: a Saltelli design, or ``method = "morris"`` with ``n``
trajectories on ``levels`` (4) values: Morris screening; both with ``noise_replicates``, the
replicate pairs of the noise floor, :data:`NOISE_REPLICATES` by default, 0 for none, and none
for a sample crossed with a grid), ``[outputs]`` (``timeseries``,
``timeseries_dt``), ``[maps.wear]``, ``[maps.stability]``, ``[mc]`` (``columns``,
``[mc.exceed]``), ``[life]`` (``cycles``, ``max_update_fraction``, ``max_updates``,
``smoothing_deg``, map axes ``x``, ``y``: a wear-over-a-mission study, ``tisolar life``,
whose ``t_end`` is the duty cycle) and ``[quick]`` (the same keys, replacing the full ones for ``--quick``).
``table = "rows.csv"`` reads the whole parameter table from a CSV or Parquet file. Numbers
may be expressions (``"0.75*pi"``). Unknown keys and bad values raise
:class:`StudyFileError` naming the file and the key, before any table is built.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .study.checks import check_study_settings, study_summary_columns
from .sim.dims import OUTPUT_NAMES
from .study.spec import EnsembleStudy
from .study.analyses import SURROGATE_KEYS, parse_analyses, parse_metrics
from .study.sampling import SAMPLERS, distribution_from_dict, grid
from .study.sampling import sample as draw_sample

__all__ = ["StudyFileError", "StudySpec", "load_study", "NOISE_REPLICATES"]

NOISE_REPLICATES = 8
"""Default number of noise-floor replicate pairs of a [sample] or [sensitivity] design
(tisolar.study.sensitivity.add_noise_replicates): 8 pairs give σ²_noise to within a factor ~2 (χ²_8)."""


class StudyFileError(ValueError):
    pass


_TOP = {"name", "arch", "base", "t_end", "output_dt", "chunk_size", "seed", "settle_time",
        "attitude_threshold", "settle_by", "overrides", "grid", "sample", "table", "sensitivity", "outputs",
        "maps", "mc", "life", "quick", "surrogate"}
_TABLES = {"sample": {"method", "n", "dists", "noise_replicates", "copula"},
           "sensitivity": {"method", "n", "dists", "outputs", "noise_replicates", "levels"},
           "outputs": {"timeseries", "timeseries_dt", "metrics", "bands"},
           "maps": {"wear", "stability"}, "mc": {"columns", "exceed", "target"},
           "surrogate": SURROGATE_KEYS,
           "life": {"cycles", "max_update_fraction", "max_updates", "smoothing_deg", "conformity_margin", "x", "y"}}
_MAP_KEYS = {"x", "y", "value"}


@dataclass
class StudySpec:
    """A loaded study: the runnable study plus what to reduce and plot afterwards."""
    study: EnsembleStudy
    maps: dict = field(default_factory=dict)
    mc: dict = field(default_factory=dict)
    sensitivity: dict = field(default_factory=dict)
    """``design`` (:class:`tisolar.study.sensitivity.SaltelliDesign`) and ``outputs`` of a [sensitivity] study."""
    sampled: list = field(default_factory=list)
    """The inputs drawn from distributions ([sample] or [sensitivity]): the rank measures' inputs."""
    cells: list = field(default_factory=list)
    """The [grid] axes a [sample] is crossed with: statistics are taken per cell, never pooled."""
    life: dict = field(default_factory=dict)
    """``settings`` (:class:`tisolar.life.mission.LifeSettings`) and the map axes ``x``, ``y`` of a [life] study."""
    dists: dict = field(default_factory=dict)
    """The sampled inputs' distributions (:mod:`tisolar.study.sampling`)."""
    surrogate: dict = field(default_factory=dict)
    """The checked ``[surrogate]`` table (:mod:`tisolar.study.analyses`)."""


def _check_keys(where: str, d: dict, allowed: set):
    extra = sorted(set(d) - allowed)
    if extra:
        raise StudyFileError(f"{where}: unknown key(s) {', '.join(map(repr, extra))}; "
                             f"allowed: {', '.join(sorted(allowed))}")


def _merge(full: dict, quick: dict) -> dict:
    out = dict(full)
    for k, v in quick.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k not in ("grid", "sample", "sensitivity"):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out


def _number(where: str, v, *, integer: bool = False, positive: bool = False, nonneg: bool = False) -> float:
    """A finite number from a TOML value: a number or an expression string (``"0.1*pi"``)."""
    from .expr import ExprError, evaluate, looks_numeric
    if isinstance(v, str):
        if not looks_numeric(v):
            raise StudyFileError(f"{where} = {v!r} is invalid: a number (or an expression such as \"0.1*pi\") "
                                 "is required")
        try:
            v = evaluate(v)
        except ExprError as e:
            raise StudyFileError(f"{where}: {e}") from None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise StudyFileError(f"{where} = {v!r} is invalid: a number is required")
    if not math.isfinite(v):
        raise StudyFileError(f"{where} = {v!r} is invalid: a finite number is required")
    if integer:
        if not float(v).is_integer():
            raise StudyFileError(f"{where} = {v!r} is invalid: an integer is required")
        v = int(v)
    if positive and not v > 0:
        raise StudyFileError(f"{where} = {v!r} is invalid: it must be > 0")
    if nonneg and v < 0:
        raise StudyFileError(f"{where} = {v!r} is invalid: it must be >= 0")
    return v


def _param_value(where: str, v):
    """A parameter value as a user writes it: a number, an expression string, a word, a bool."""
    from .expr import looks_numeric
    if isinstance(v, dict):
        # TOML reads `spring.preload_angle = …` as a table `spring`
        inner = next(iter(v), "field")
        raise StudyFileError(f"{where}: a dotted parameter name must be quoted in TOML: "
                             f"\"{where.rsplit(' ', 1)[-1]}.{inner}\" = …")
    if isinstance(v, str):
        return _number(where, v) if looks_numeric(v) else v
    if isinstance(v, float) and not math.isfinite(v):
        raise StudyFileError(f"{where} = {v!r} is invalid: a finite number is required")
    if not isinstance(v, (bool, int, float)):
        raise StudyFileError(f"{where} = {v!r} is invalid: a number, a word or true/false is required")
    return v


def _table(where: str, v) -> dict:
    if not isinstance(v, dict):
        raise StudyFileError(f"{where} must be a table ([...] section), got {v!r}")
    return v


def _string(where: str, v) -> str:
    if not isinstance(v, str):
        raise StudyFileError(f"{where} = {v!r} is invalid: a string is required")
    return v


def _read(path: Path) -> str:
    if not path.exists():
        raise StudyFileError(f"{path}: no such file")
    if path.is_dir():
        raise StudyFileError(f"{path}: is a folder, not a study file")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise StudyFileError(f"{path}: not a text (TOML) file") from None
    except OSError as e:
        raise StudyFileError(f"{path}: cannot read it ({e.strerror})") from None


def load_study(path, *, quick: bool = False, limits=None, overrides=None, n: int | None = None,
               seed: int | None = None) -> StudySpec:
    """Read and validate a study file; ``quick`` applies its ``[quick]`` table.

    Every key is checked (type, range, the map and statistics columns it names) and the
    study's size against ``limits`` (:class:`tisolar.sim.limits.Limits`) before any table is
    built, so a bad file costs an error line naming the file and the key.

    Args:
        overrides: ``{parameter: value}`` applied on top of the file's ``[overrides]``
            (the CLI's ``--set``).
        n: replaces ``[sample] n``; seed: replaces ``seed``.
    """
    from .sim.limits import LimitError, check_job, estimate_job
    path = Path(path)
    text = _read(path)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise StudyFileError(f"{path}: {e}") from None
    _check_keys(str(path), raw, _TOP)
    if quick and "quick" not in raw:
        raise StudyFileError(f"{path}: --quick, but the study has no [quick] table")
    quick_tbl = _table(f"{path} [quick]", raw.pop("quick", {}))
    _check_keys(f"{path} [quick]", quick_tbl, _TOP - {"quick"})
    cfg = _merge(raw, quick_tbl) if quick else raw
    for tbl, allowed in _TABLES.items():
        if tbl in cfg:
            _check_keys(f"{path} [{tbl}]", _table(f"{path} [{tbl}]", cfg[tbl]), allowed)
    for tbl in ("overrides", "grid"):
        if tbl in cfg:
            _table(f"{path} [{tbl}]", cfg[tbl])
    where = str(path)
    name = _string(f"{where}: name", cfg.get("name", path.stem))
    base = _string(f"{where}: base", cfg.get("base", "III"))
    arch = _string(f"{where}: arch", cfg.get("arch", "cpu"))
    from .sim.backend import ARCHES
    if arch not in ARCHES:
        raise StudyFileError(f"{where}: arch = {arch!r} is invalid: allowed {', '.join(ARCHES)}")
    t_end = _number(f"{where}: t_end", cfg.get("t_end", 10.0), positive=True)
    output_dt = _number(f"{where}: output_dt", cfg.get("output_dt", 0.05), positive=True)
    chunk_size = _number(f"{where}: chunk_size", cfg.get("chunk_size", 256), integer=True, positive=True)
    seed = _number(f"{where}: seed", cfg.get("seed", 0) if seed is None else seed, integer=True, nonneg=True)
    settle_time = _number(f"{where}: settle_time", cfg.get("settle_time", 0.0), nonneg=True)
    threshold = _number(f"{where}: attitude_threshold", cfg.get("attitude_threshold", 1e-4), positive=True)
    settle_by = cfg.get("settle_by")
    if settle_by is not None:
        settle_by = _number(f"{where}: settle_by", settle_by, nonneg=True)
    file_ov = {k: _param_value(f"{where} [overrides] {k}", v) for k, v in cfg.get("overrides", {}).items()}
    ov = {**file_ov, **(overrides or {})}
    outputs = cfg.get("outputs", {})
    metrics = parse_metrics(where, outputs["metrics"], path.parent, StudyFileError) if "metrics" in outputs else {}
    ts_cols = outputs.get("timeseries")
    if ts_cols is not None and (not isinstance(ts_cols, list) or not all(isinstance(c, str) for c in ts_cols)):
        raise StudyFileError(f"{where} [outputs] timeseries = {ts_cols!r} is invalid: a list of channel names")
    ts_dt = outputs.get("timeseries_dt")
    if ts_dt is not None:
        ts_dt = _number(f"{where} [outputs] timeseries_dt", ts_dt, positive=True)
    maps = dict(cfg.get("maps", {}))
    for m, spec in maps.items():
        _check_keys(f"{where} [maps.{m}]", _table(f"{where} [maps.{m}]", spec), _MAP_KEYS)
        if "x" not in spec or (m == "stability" and "y" not in spec):
            raise StudyFileError(f"{where} [maps.{m}]: needs x" + (" and y" if m == "stability" else ""))
        for k, v in spec.items():
            _string(f"{where} [maps.{m}] {k}", v)
    mc = dict(cfg.get("mc", {}))
    if "columns" in mc and (not isinstance(mc["columns"], list) or not mc["columns"]
                            or not all(isinstance(c, str) for c in mc["columns"])):
        raise StudyFileError(f"{where} [mc] columns = {mc['columns']!r} is invalid: a list of summary columns")
    if "exceed" in mc:
        mc["exceed"] = {k: _number(f"{where} [mc.exceed] {k}", v)
                        for k, v in _table(f"{where} [mc.exceed]", mc["exceed"]).items()}
    # the size, before any table is built
    grid_axes = {}
    for k, v in cfg.get("grid", {}).items():
        if isinstance(v, dict):
            _param_value(f"{where} [grid] {k}", v)
        if not isinstance(v, list) or not v:
            raise StudyFileError(f"{where} [grid] {k}: a non-empty list of values is required")
        grid_axes[k] = [_param_value(f"{where} [grid] {k}[{i}]", x) for i, x in enumerate(v)]
    rows = math.prod(len(v) for v in grid_axes.values()) if grid_axes else 1
    sample, sens = cfg.get("sample"), cfg.get("sensitivity")
    file_table = None
    if "table" in cfg:
        file_table = _read_table(path, _string(f"{where}: table", cfg["table"]), where)
        if grid_axes or sample or sens:
            raise StudyFileError(f"{where}: table = … is the whole parameter table; it cannot be combined "
                                 "with [grid], [sample] or [sensitivity]")
        rows = len(file_table)
    if sample and sens:
        raise StudyFileError(f"{where}: [sample] and [sensitivity] are two designs; give one")
    if sens and grid_axes:
        raise StudyFileError(f"{where}: a [sensitivity] design cannot be crossed with a [grid]")
    design_cfg = sample or sens
    dists: dict = {}
    if design_cfg:
        label = "sample" if sample else "sensitivity"
        method = design_cfg.get("method", "lhs" if sample else "sobol")
        allowed = SAMPLERS if sample else ("sobol", "morris")
        if method not in allowed:
            raise StudyFileError(f"{where} [{label}] method = {method!r} is invalid: allowed "
                                 + ", ".join(map(repr, allowed)))
        n_s = design_cfg.get("n") if n is None else n
        if isinstance(n_s, bool) or not isinstance(n_s, int) or n_s < (1 if sample else 2):
            raise StudyFileError(f"{where} [{label}] n = {n_s!r} is invalid: a positive integer is required")
        if method == "lhs-maximin" and n_s > 2000:
            raise StudyFileError(f"{where} [sample] method = 'lhs-maximin' is for n <= 2000 (it compares all "
                                 "pairs); use 'lhs-cd' for larger samples")
        for k, v in _table(f"{where} [{label}.dists]", design_cfg.get("dists", {})).items():
            spec = _table(f"{where} [{label}.dists.{k}]", v)
            spec = {kk: (vv if kk == "dist" else [_number(f"{where} [{label}.dists.{k}] {kk}[{i}]", x)
                                                   for i, x in enumerate(vv)] if isinstance(vv, list)
                         else _number(f"{where} [{label}.dists.{k}] {kk}", vv)) for kk, vv in spec.items()}
            try:
                dists[k] = distribution_from_dict(k, spec)
            except ValueError as e:
                raise StudyFileError(f"{where}: {e}") from None
        if not dists:
            raise StudyFileError(f"{where} [{label}]: no [{label}.dists.<parameter>] given")
        copula = None
        if "copula" in design_cfg:
            from .study.sampling import copula_from_dict
            try:
                copula = copula_from_dict(_table(f"{where} [sample.copula]", design_cfg["copula"]), list(dists))
            except ValueError as e:
                raise StudyFileError(f"{where} [sample.copula]: {e}") from None
        replicates = design_cfg.get("noise_replicates", 0 if grid_axes else NOISE_REPLICATES)
        if isinstance(replicates, bool) or not isinstance(replicates, int) or replicates < 0:
            raise StudyFileError(f"{where} [{label}] noise_replicates = {replicates!r} is invalid: an integer "
                                 ">= 0 is required")
        if replicates and grid_axes:
            raise StudyFileError(f"{where} [{label}] noise_replicates: a sample crossed with a [grid] has no index "
                                 "tables to give a noise floor to; set noise_replicates = 0 or drop the grid")
        replicates = min(replicates, n_s)
        rows = rows * n_s * ((len(dists) + (2 if method == "sobol" else 1)) if sens else 1) + replicates
    elif n is not None:
        raise StudyFileError(f"{where}: --n needs a [sample] or [sensitivity] table")
    # every parameter set in one place: one of two would win without a word (a row's value over
    # an override, the command line over the file)
    from .params.instance import first_conflict
    fixed = [(f"--set {k}", k) for k in overrides or {}] + [(f"[overrides] {k}", k) for k in file_ov]
    clash = first_conflict(fixed + [(f"[grid] {k}", k) for k in grid_axes] + [(f"[{label}.dists.{k}]", k) for k in dists])
    # a table's own columns may share a field row by row (a NaN cell sets nothing): only an
    # override beside one of them is a conflict
    for k in (file_table.columns if file_table is not None else []):
        clash = clash or first_conflict(fixed + [(f"the table's column {k!r}", k)])
    if clash:
        raise StudyFileError(f"{where}: {clash[0]} and {clash[1]} both set {clash[2]} (one of them would win "
                             "without a word); give it in one place")
    if not grid_axes and not design_cfg and file_table is None:
        raise StudyFileError(f"{where}: give a [grid], a [sample], a [sensitivity] table or table = \"file\"")
    sens_outputs = []
    if sens:
        sens_outputs = sens.get("outputs", ["max_wear_depth"])
        if not isinstance(sens_outputs, list) or not sens_outputs or not all(isinstance(c, str) for c in sens_outputs):
            raise StudyFileError(f"{where} [sensitivity] outputs = {sens_outputs!r} is invalid: a list of summary columns")
    try:
        est = estimate_job(instances=rows, batch=min(chunk_size, rows), t_end=t_end, output_dt=output_dt,
                           output_count=len(OUTPUT_NAMES), kept_channels=len(ts_cols or []), kept_dt=ts_dt)
        check_job(est, limits, what=f"{where}")
    except LimitError as e:
        raise StudyFileError(str(e)) from None
    tables = []
    design = None
    if file_table is not None:
        tables.append(file_table)
    if grid_axes:
        tables.append(grid(grid_axes))
    if sample or sens:
        from .study.sensitivity import add_noise_replicates
    if sample:
        t = draw_sample(method, dists, n_s, seed, copula)
        tables.append(add_noise_replicates(t, dists, replicates) if replicates else t)
    if sens:
        from .study.screening import morris_design
        from .study.sensitivity import saltelli_design
        try:
            design = saltelli_design(dists, n_s, seed) if method == "sobol" else morris_design(
                dists, n_s, seed, levels=sens.get("levels", 4))
        except (ImportError, ValueError) as e:
            raise StudyFileError(f"{where} [sensitivity]: {e}") from None
        tables.append(add_noise_replicates(design.table[design.inputs], dists, replicates))
    table = tables[0]
    if len(tables) == 2:
        table = tables[0].merge(tables[1], how="cross")
    try:
        study = EnsembleStudy(
            params=table, base=base, t_end=float(t_end), overrides=ov, output_dt=float(output_dt),
            timeseries_columns=ts_cols, timeseries_dt=ts_dt, chunk_size=chunk_size,
            settle_time=float(settle_time), attitude_threshold=float(threshold), settle_by=settle_by,
            seed=seed, name=name, source=text, arch=arch, metrics=metrics, bands=outputs.get("bands"))
        check_study_settings(study)
        study.validate()        # every row (ParamError names row and column), kept for plan_study
    except ValueError as e:
        raise StudyFileError(f"{where}: {e}") from None
    known = set(study_summary_columns(study))
    for m, spec in maps.items():
        for k in ("x", "y", "value"):
            if k in spec and spec[k] not in known:
                raise StudyFileError(f"{where} [maps.{m}] {k} = {spec[k]!r}: not a column of the summary"
                                     + _close(spec[k], known))
    for c in list(mc.get("columns", [])) + list(mc.get("exceed", {})) + sens_outputs:
        if c not in known:
            raise StudyFileError(f"{where} [mc]: {c!r} is not a column of the summary" + _close(c, known))
    analyses = parse_analyses(where, cfg, study=study, maps=maps, mc=mc, sens_outputs=sens_outputs, sample=sample,
                              crossed=bool(grid_axes), error=StudyFileError)
    if analyses["target"]:
        if replicates:
            raise StudyFileError(f"{where} [mc] target: the noise replicates come after the sample, which a "
                                 "target may stop before; set [sample] noise_replicates = 0")
        mc["target"] = analyses["target"]
    sensitivity = dict(design=design, outputs=sens_outputs) if design is not None else {}
    life = _life(where, cfg.get("life"), known) if "life" in cfg else {}
    return StudySpec(study=study, maps=maps, mc=mc, sensitivity=sensitivity, sampled=list(dists), life=life,
                     dists=dict(dists), surrogate=analyses["surrogate"],
                     cells=list(grid_axes) if sample and grid_axes else [])


def _life(where: str, cfg: dict, known: set) -> dict:
    from .life.mission import LifeError, LifeSettings
    if "cycles" not in cfg:
        raise StudyFileError(f"{where} [life]: needs cycles (the mission's duty cycles)")
    kw = dict(cycles=_number(f"{where} [life] cycles", cfg["cycles"], positive=True))
    for k in ("max_update_fraction", "smoothing_deg", "conformity_margin"):
        if k in cfg:
            kw[k] = float(_number(f"{where} [life] {k}", cfg[k], nonneg=True))
    if "max_updates" in cfg:
        kw["max_updates"] = _number(f"{where} [life] max_updates", cfg["max_updates"], integer=True, positive=True)
    try:
        settings = LifeSettings(**kw)
    except LifeError as e:
        raise StudyFileError(f"{where}: {e}") from None
    axes = {}
    for k in ("x", "y"):
        if k in cfg:
            col = _string(f"{where} [life] {k}", cfg[k])
            if col not in known:
                raise StudyFileError(f"{where} [life] {k} = {col!r}: not a parameter column" + _close(col, known))
            axes[k] = col
    return dict(settings=settings, **axes)


def _close(name: str, known) -> str:
    import difflib
    close = difflib.get_close_matches(name, sorted(known), n=3)
    return f"; did you mean {', '.join(close)}?" if close else ""


def _read_table(path: Path, name: str, where: str):
    """A parameter table from CSV or Parquet, relative to the study file."""
    from .params.table import read_parameter_table
    try:
        return read_parameter_table((path.parent / name) if not Path(name).is_absolute() else Path(name))
    except ValueError as e:
        raise StudyFileError(f"{where}: table = {name!r}: {e}") from None
