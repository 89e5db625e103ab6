"""Study files (TOML) → :class:`tisolar.ensemble.EnsembleStudy` plus the maps to draw.

Top-level keys: ``name, arch, base, t_end, output_dt, chunk_size, seed, settle_time,
attitude_threshold, settle_by`` and the tables ``[overrides]``, ``[grid]``, ``[sample]``
(``method = "lhs" | "mc"``, ``n``, ``[sample.dists.<param>]``), ``[outputs]``
(``timeseries``, ``timeseries_dt``), ``[maps.wear]``, ``[maps.stability]``, ``[mc]``
(``columns``, ``[mc.exceed]``) and ``[quick]`` (the same keys, replacing the full ones for
``--quick``). Unknown keys and bad values raise :class:`StudyFileError` naming them.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path


from .ensemble import EnsembleStudy
from .sampling import distribution_from_dict, grid, latin_hypercube, monte_carlo

__all__ = ["StudyFileError", "StudySpec", "load_study"]


class StudyFileError(ValueError):
    pass


_TOP = {"name", "arch", "base", "t_end", "output_dt", "chunk_size", "seed", "settle_time",
        "attitude_threshold", "settle_by", "overrides", "grid", "sample", "outputs", "maps", "mc", "quick"}
_TABLES = {"sample": {"method", "n", "dists"}, "outputs": {"timeseries", "timeseries_dt"},
           "maps": {"wear", "stability"}, "mc": {"columns", "exceed"}}
_MAP_KEYS = {"x", "y", "value"}


@dataclass
class StudySpec:
    """A loaded study: the runnable study plus what to reduce and plot afterwards."""
    study: EnsembleStudy
    maps: dict = field(default_factory=dict)
    mc: dict = field(default_factory=dict)


def _check_keys(where: str, d: dict, allowed: set):
    extra = sorted(set(d) - allowed)
    if extra:
        raise StudyFileError(f"{where}: unknown key(s) {', '.join(map(repr, extra))}; "
                             f"allowed: {', '.join(sorted(allowed))}")


def _merge(full: dict, quick: dict) -> dict:
    out = dict(full)
    for k, v in quick.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k not in ("grid", "sample"):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out


def load_study(path, *, quick: bool = False) -> StudySpec:
    """Read and validate a study file; ``quick`` applies its ``[quick]`` table."""
    path = Path(path)
    text = path.read_text()
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise StudyFileError(f"{path}: {e}") from None
    _check_keys(str(path), raw, _TOP)
    quick_tbl = raw.pop("quick", {})
    _check_keys(f"{path} [quick]", quick_tbl, _TOP - {"quick"})
    cfg = _merge(raw, quick_tbl) if quick else raw
    for tbl, allowed in _TABLES.items():
        if tbl in cfg:
            if not isinstance(cfg[tbl], dict):
                raise StudyFileError(f"{path}: [{tbl}] must be a table")
            _check_keys(f"{path} [{tbl}]", cfg[tbl], allowed)
    for m, spec in cfg.get("maps", {}).items():
        _check_keys(f"{path} [maps.{m}]", spec, _MAP_KEYS)
        if "x" not in spec or (m == "stability" and "y" not in spec):
            raise StudyFileError(f"{path} [maps.{m}]: needs x" + (" and y" if m == "stability" else ""))
    seed = int(cfg.get("seed", 0))
    # the parameter table: a grid, samples, or the product of both
    tables = []
    if cfg.get("grid"):
        for k, v in cfg["grid"].items():
            if not isinstance(v, list) or not v:
                raise StudyFileError(f"{path} [grid] {k}: a non-empty list of values is required")
        tables.append(grid(cfg["grid"]))
    if cfg.get("sample"):
        s = cfg["sample"]
        method = s.get("method", "lhs")
        if method not in ("lhs", "mc"):
            raise StudyFileError(f"{path} [sample] method = {method!r} is invalid: allowed 'lhs', 'mc'")
        n = s.get("n")
        if not isinstance(n, int) or n < 1:
            raise StudyFileError(f"{path} [sample] n = {n!r} is invalid: a positive integer is required")
        try:
            dists = {k: distribution_from_dict(k, v) for k, v in s.get("dists", {}).items()}
        except ValueError as e:
            raise StudyFileError(f"{path}: {e}") from None
        if not dists:
            raise StudyFileError(f"{path} [sample]: no [sample.dists.<parameter>] given")
        tables.append((latin_hypercube if method == "lhs" else monte_carlo)(dists, n, seed))
    if not tables:
        raise StudyFileError(f"{path}: give a [grid] or a [sample] table")
    table = tables[0]
    if len(tables) == 2:
        table = tables[0].merge(tables[1], how="cross")
    outputs = cfg.get("outputs", {})
    try:
        study = EnsembleStudy(
            params=table, base=cfg.get("base", "III"), t_end=float(cfg.get("t_end", 10.0)),
            overrides=dict(cfg.get("overrides", {})), output_dt=float(cfg.get("output_dt", 0.05)),
            timeseries_columns=outputs.get("timeseries"), timeseries_dt=outputs.get("timeseries_dt"),
            chunk_size=int(cfg.get("chunk_size", 256)), settle_time=float(cfg.get("settle_time", 0.0)),
            attitude_threshold=float(cfg.get("attitude_threshold", 1e-4)),
            settle_by=cfg.get("settle_by"), seed=seed, name=str(cfg.get("name", path.stem)), source=text,
            arch=str(cfg.get("arch", "cpu")))
        study.instances()        # validate the rows (ParamError names row and column)
    except ValueError as e:
        raise StudyFileError(f"{path}: {e}") from None
    if study.chunk_size < 1 or not study.t_end > 0:
        raise StudyFileError(f"{path}: chunk_size must be >= 1 and t_end > 0")
    return StudySpec(study=study, maps=dict(cfg.get("maps", {})), mc=dict(cfg.get("mc", {})))


