"""Files written so that nothing is half-written, shared or redirected: atomic replacement
through an exclusively created temporary file; Parquet with tisolar's JSON metadata."""
from __future__ import annotations

import contextlib
import json
import os
import secrets
from pathlib import Path
from typing import Callable

import pandas as pd

__all__ = ["WriteError", "write_atomic", "write_csv", "write_text", "write_parquet", "read_parquet_metadata", "read_parquet_units"]


class WriteError(OSError):
    """A file could not be written (disk full, quota, read-only, I/O error): the message names
    the file; nothing of the write was kept (its temporary file is removed)."""

    def __str__(self) -> str:
        return str(self.strerror)


def _write_error(path: Path, e: OSError) -> WriteError:
    reason = e.strerror or str(e) or type(e).__name__
    return WriteError(e.errno, f"cannot write {path}: {reason}")


def _exclusive_temporary(path: Path) -> str:
    """Create (O_EXCL, never through a link) an empty file beside ``path`` with a random name
    and the permissions an ordinary file gets (0666 less the umask, unlike mkstemp's 0600)."""
    for _ in range(100):
        tmp = path.with_name(f".{path.stem}.{secrets.token_hex(6)}{path.suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return str(tmp)
    raise FileExistsError(f"no free temporary name beside {path}")


_OBSERVERS: list[Callable[[Path], object]] = []
"""Called with every path :func:`write_atomic` has written (a result folder's manifest records
what a job writes while it writes its result: :meth:`tisolar.io.manifest.Manifest.recording`)."""


def write_atomic(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """Write a file atomically: ``write(tmp)`` fills a temporary file that this call created
    exclusively (``O_EXCL``, random name, same folder, same extension), which then replaces
    ``path``. A link planted at any name in the folder is never followed (the temporary name
    is new; ``os.replace`` replaces a link at ``path`` itself, not what it points to), and two
    writers of one file never share a temporary file."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = _exclusive_temporary(path)
    except FileExistsError:
        raise
    except OSError as e:
        raise _write_error(path, e) from None
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException as e:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(e, OSError) and not isinstance(e, WriteError):
            raise _write_error(path, e) from None
        raise
    for observe in list(_OBSERVERS):
        observe(path)
    return path


def write_csv(df: pd.DataFrame, path: str | os.PathLike) -> Path:
    """``df.to_csv(path, index=False)``, atomically (:func:`write_atomic`)."""
    return write_atomic(path, lambda tmp: df.to_csv(tmp, index=False))


def write_text(text: str, path: str | os.PathLike) -> Path:
    return write_atomic(path, lambda tmp: tmp.write_text(text))


def write_parquet(df: pd.DataFrame, path: str | os.PathLike, metadata: dict | None = None) -> Path:
    """Write ``df`` to ``path`` atomically (:func:`write_atomic`) with JSON metadata under b"tisolar"."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    from .units import describe
    table = pa.Table.from_pandas(df, preserve_index=False)
    # every column's unit and meaning as Parquet field metadata (a user's metric: as declared)
    declared = (metadata or {}).get("metric_units", {})
    fields = []
    for f in table.schema:
        d = describe(f.name) or (tuple(declared[f.name]) if f.name in declared else None)
        fields.append(f.with_metadata({b"unit": d[0].encode(), b"doc": d[1].encode()}) if d else f)
    table = table.cast(pa.schema(fields, metadata=table.schema.metadata))
    meta = dict(table.schema.metadata or {})
    meta[b"tisolar"] = json.dumps(metadata or {}, default=str).encode()
    table = table.replace_schema_metadata(meta)
    return write_atomic(path, lambda tmp: pq.write_table(table, tmp))


def read_parquet_metadata(path: str | os.PathLike) -> dict:
    import pyarrow.parquet as pq
    meta = pq.read_schema(path).metadata or {}
    return json.loads(meta.get(b"tisolar", b"{}"))


def read_parquet_units(path: str | os.PathLike) -> dict[str, str]:
    """Column → unit, from the Parquet field metadata tisolar writes."""
    import pyarrow.parquet as pq
    return {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in pq.read_schema(path)}
