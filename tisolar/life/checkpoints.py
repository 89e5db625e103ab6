"""A life study's checkpoints: after every update, ``OUT/life/update_NNNN.npz`` (the wear
state), ``update_NNNN_rows.parquet`` (the update's table rows) and, written last, the record
``update_NNNN.json`` with what both files must be (:mod:`tisolar.io.manifest`). A resume takes the
latest update whose files match their record; one of another study is refused before any work."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..io.files import write_atomic, write_parquet
from ..study.spec import LifeError

__all__ = ["write_checkpoint", "read_checkpoint", "checkpoint_count"]


def checkpoint_count(folder: Path) -> int:
    """How many updates of the life folder's ``life/`` have a checkpoint record (the message after a fault)."""
    folder = Path(folder)
    return sum(1 for _ in folder.glob("update_*.json")) if folder.is_dir() else 0


def write_checkpoint(folder: Path, state: dict, fp: str, bins: int) -> None:
    from ..io.manifest import FORMAT, file_record, write_record
    k = int(state["updates"].max())
    arrays = folder / f"update_{k:04d}.npz"
    rows_file = folder / f"update_{k:04d}_rows.parquet"
    rows = pd.DataFrame(state["rows"])
    write_atomic(arrays, lambda tmp: np.savez(tmp, W=state["W"], cycles=state["cycles"], updates=state["updates"],
                                              failed=state["failed"],
                                              profiles=np.array(state["profiles"]).reshape(-1, bins)))
    write_parquet(rows, rows_file, dict(fingerprint=fp))
    # last: the record, with what both files must be, marks the update complete
    write_record(dict(format=FORMAT, fingerprint=fp, update=k,
                      files=dict(arrays=file_record(arrays, "arrays"), rows=file_record(rows_file, "rows", rows))),
                 folder / f"update_{k:04d}.json")


def read_checkpoint(folder: Path, fp: str, n: int, bins: int, stream) -> dict | None:
    """The latest complete checkpoint that matches its record, or None; a damaged one is
    skipped (the one before is taken); one of another study is refused, before any work."""
    from ..io.manifest import check_file, read_record
    records = {f: read_record(f) for f in folder.glob("update_*.json")}
    for f, rec in sorted(records.items()):
        if rec is not None and rec.get("fingerprint") != fp:
            raise LifeError(f"{f} belongs to another life study (fingerprint {rec.get('fingerprint')} ≠ {fp}); "
                            "choose another --out")
    for f in sorted(folder.glob("update_*.npz"), reverse=True):
        rows_file = f.with_name(f.stem + "_rows.parquet")
        try:
            rec = records.get(f.with_suffix(".json"))
            if rec is None:
                raise ValueError("no readable record (a write that was interrupted, or an older tisolar)")
            for path, kind in ((f, "arrays"), (rows_file, "rows")):
                why = check_file(path, rec["files"][kind])
                if why is not None:
                    raise ValueError(f"{path.name}: {why}")
            with np.load(f) as z:
                state = dict(W=z["W"].copy(), cycles=z["cycles"].copy(), updates=z["updates"].copy(),
                             failed=z["failed"].copy(), profiles=list(z["profiles"].copy()))
            state["rows"] = pd.read_parquet(rows_file).to_dict("records")
            if state["W"].shape != (n, bins) or len(state["profiles"]) != len(state["rows"]):
                raise ValueError("it does not match the study's instances")
            return state
        except LifeError:
            raise
        except Exception as e:           # a half-written or damaged checkpoint: take the one before
            stream.write(f"[tisolar life] skipping damaged checkpoint {f.name} ({e})\n")
            stream.flush()
    return None
