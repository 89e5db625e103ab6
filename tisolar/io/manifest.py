"""The manifest of a result folder: what the folder's result is, and what each of its files
must be, so that no file is read back on trust.

``OUT/manifest.json`` holds the job (``study``, ``run``, ``life``), its identity (a study's
fingerprint), the state of the result (``running`` while the job works, ``merging`` while it
writes the final tables, ``complete`` once every file of the result is written) and, for each
file of the result, a record: its kind, size, SHA-256 of its bytes and, for a table, its row
count and the instance ids it holds. A checkpoint (one study chunk, one life update) has a
record file of its own beside its data, written last, so that writing N checkpoints costs N
small files and not N rewrites of one growing manifest.

Every reader checks a file against its record before it trusts it: :func:`check_file` for the
bytes (missing, truncated, swapped, replaced by another study's or re-saved by another tool:
the hash differs), :func:`check_frame` for what the table holds. A checkpoint that fails is
run again; a final result that fails is refused (:class:`ResultError`) naming the file.

A folder holds one result: :meth:`Manifest.complete` removes every file the previous result's
manifest listed and this result did not write (an old ``mc_statistics.csv`` beside a new
result whose study no longer asks for Monte Carlo tables).
"""
from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

__all__ = ["MANIFEST_NAME", "ResultError", "Manifest", "file_record", "check_file", "check_frame", "read_checked_table",
           "write_record", "read_record", "remove_temporaries", "frame_record"]

MANIFEST_NAME = "manifest.json"
FORMAT = 1
STATES = ("running", "merging", "complete")


class ResultError(ValueError):
    """A result folder's file is not what its manifest says, or the result is not finished."""


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _ids(frame) -> dict | None:
    """The instance ids a table holds: count of distinct ids, their range and a hash of the
    sorted distinct ids (a swapped chunk holds the right number of other ids)."""
    if frame is None or "instance" not in getattr(frame, "columns", ()):
        return None
    import numpy as np
    ids = np.unique(frame["instance"].to_numpy(dtype=np.int64))
    if not len(ids):
        return dict(count=0)
    return dict(count=int(len(ids)), first=int(ids[0]), last=int(ids[-1]),
                sha256=hashlib.sha256(ids.tobytes()).hexdigest()[:16])


def frame_record(frame) -> dict:
    """What a table holds: rows and instance ids."""
    rec = dict(rows=int(len(frame)))
    ids = _ids(frame)
    if ids is not None:
        rec["instances"] = ids
    return rec


def file_record(path, kind: str, frame=None) -> dict:
    """The record of a written file (``frame``: the table written to it, for rows and ids)."""
    path = Path(path)
    rec = dict(kind=kind, bytes=path.stat().st_size, sha256=_sha256(path))
    if frame is not None:
        rec.update(frame_record(frame))
    return rec


def check_file(path, rec: dict) -> str | None:
    """Why the file at ``path`` is not the one ``rec`` describes, or None."""
    path = Path(path)
    if not path.is_file():
        return "missing"
    size = path.stat().st_size
    if size != rec.get("bytes"):
        return f"{size} bytes, the manifest says {rec.get('bytes')}"
    if _sha256(path) != rec.get("sha256"):
        return "its content differs from what was written (another file, or edited)"
    return None


def check_frame(frame, rec: dict) -> str | None:
    """Why a table read back does not hold what ``rec`` says, or None."""
    got = frame_record(frame)
    if got["rows"] != rec.get("rows", got["rows"]):
        return f"{got['rows']} rows, the manifest says {rec['rows']}"
    if "instances" in rec and got.get("instances") != rec["instances"]:
        return f"instances {got.get('instances')} ≠ {rec['instances']}"
    return None


def read_checked_table(path, rec: dict):
    """A table read back after checking it against its record: ``(frame, None)``, or
    ``(None, why)`` when its bytes, its readability or its rows and ids are not the record's."""
    import pandas as pd
    path = Path(path)
    why = check_file(path, rec)
    if why is not None:
        return None, f"{path.name}: {why}"
    try:
        frame = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    except Exception as e:      # noqa: BLE001 - any unreadable file is refused or re-run, whatever pyarrow raises
        return None, f"{path.name} is unreadable ({type(e).__name__})"
    why = check_frame(frame, rec)
    return (None, f"{path.name}: {why}") if why is not None else (frame, None)


def write_record(data: dict, path) -> Path:
    from .files import write_text
    return write_text(json.dumps(data, indent=1, sort_keys=True, default=str), path)


def read_record(path) -> dict | None:
    """A record file's content; None when it is missing, unreadable or not a record."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("format") == FORMAT else None


_TEMPORARY = re.compile(r"^\..+\.[0-9a-f]{12}(\.[A-Za-z0-9]+)?$")


def remove_temporaries(folder) -> list[Path]:
    """Remove the temporary files that a killed atomic write left (``.NAME.<12 hex>.EXT``,
    :func:`tisolar.io.files.write_atomic`) in ``folder`` and its sub-folders. Only call it while
    holding the folder: then no other writer's temporary can be there."""
    gone = []
    for root, _dirs, names in os.walk(folder):
        for n in names:
            if _TEMPORARY.match(n):
                p = Path(root) / n
                try:
                    p.unlink()
                    gone.append(p)
                except OSError:
                    pass
    return gone


class Manifest:
    """``OUT/manifest.json`` of one result folder.

    Args:
        folder: the result folder.
        job: ``"study"``, ``"run"`` or ``"life"``.
        identity: what the result is (a study's fingerprint); a resume must match it.
        plan: what the job was asked (instance count, chunking …), recorded as given.
    """

    def __init__(self, folder, job: str, identity: str | None = None, plan: dict | None = None):
        self.folder = Path(folder)
        self.job, self.identity, self.plan = job, identity, dict(plan or {})
        self.state = "running"
        self.files: dict[str, dict] = {}        # this result's files (name relative to the folder)
        self.inputs: dict[str, dict] = {}       # files the job reads back (the parameter table)
        self.previous: list[str] = []           # the files of the result this one replaces

    # -- reading -------------------------------------------------------------------------------
    @classmethod
    def read_replaceable(cls, folder) -> "Manifest | None":
        """The folder's manifest for a job that writes a new result over it: None when it has
        none, or when it is unreadable (the new result's manifest replaces it)."""
        try:
            return cls.read(folder)
        except ResultError:
            return None

    @classmethod
    def read(cls, folder) -> "Manifest | None":
        """The folder's manifest; None when it has none; ResultError when it is unreadable."""
        path = Path(folder) / MANIFEST_NAME
        if not path.exists():
            return None
        data = read_record(path)
        if data is None or data.get("state") not in STATES:
            raise ResultError(f"{path}: unreadable or not a tisolar manifest; the folder's files cannot be "
                              "checked (choose another folder, or remove it and run again)")
        m = cls(folder, data.get("job"), data.get("identity"), data.get("plan"))
        m.state = data["state"]
        m.files = dict(data.get("files", {}))
        m.inputs = dict(data.get("inputs", {}))
        m.previous = list(data.get("previous", []))
        return m

    def require_complete(self) -> None:
        if self.state != "complete":
            raise ResultError(f"{self.folder}: the {self.job} did not finish writing its result (state "
                              f"'{self.state}' in {MANIFEST_NAME}); run it again (a study: with --resume)")

    def checked_path(self, name: str) -> Path:
        """The path of a result file after checking it against its record (ResultError if not)."""
        rec = self.files.get(name)
        path = self.folder / name
        if rec is None:
            raise ResultError(f"{path}: not a file of this result ({MANIFEST_NAME} does not list it)")
        why = check_file(path, rec)
        if why is not None:
            raise ResultError(f"{path}: {why}; the result cannot be trusted (run it again)")
        return path

    def read_table(self, name: str):
        """A result table read back and checked (bytes, rows, instance ids)."""
        rec = self.files.get(name)
        if rec is None:
            raise ResultError(f"{self.folder / name}: not a file of this result ({MANIFEST_NAME} does not list it)")
        frame, why = read_checked_table(self.folder / name, rec)
        if why is not None:
            raise ResultError(f"{self.folder}/{why}; the result cannot be trusted (run it again)")
        return frame

    # -- writing -------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return dict(format=FORMAT, job=self.job, identity=self.identity, state=self.state, plan=self.plan,
                    files=self.files, inputs=self.inputs, previous=self.previous)

    def write(self) -> Path:
        return write_record(self.to_dict(), self.folder / MANIFEST_NAME)

    def begin(self, old: "Manifest | None") -> Path:
        """Mark the folder as being written (so that an interrupted job is never loaded as a
        result), remembering the files of the result it will replace."""
        self.state = "running"
        if old is not None:
            self.previous = sorted(set(old.previous) | set(old.files))
        return self.write()

    def _name(self, path) -> str | None:
        """``path`` relative to the folder, or None when it lies outside it."""
        try:
            return Path(path).absolute().relative_to(self.folder.absolute()).as_posix()
        except ValueError:
            return None

    def add(self, path, kind: str, frame=None, *, input: bool = False) -> None:
        """Record a written file; a file :meth:`recording` has already hashed keeps its hash and
        gains its kind and what the table ``frame`` holds."""
        name = self._name(path)
        files = self.inputs if input else self.files
        rec = files.get(name)
        if rec is None:
            files[name] = file_record(path, kind, frame)
        else:
            rec.update(kind=kind, **(frame_record(frame) if frame is not None else {}))

    def recording(self):
        """A context in which every file written (:func:`tisolar.io.files.write_atomic`) under the
        folder is recorded as a file of this result (kind: its extension)."""
        import contextlib

        from . import files

        def observe(path: Path) -> None:
            name = self._name(path)
            if name is not None and name != MANIFEST_NAME and name not in self.inputs:
                self.files[name] = file_record(path, Path(path).suffix.lstrip(".") or "file")

        @contextlib.contextmanager
        def ctx():
            files._OBSERVERS.append(observe)
            try:
                yield self
            finally:
                files._OBSERVERS.remove(observe)
        return ctx()

    def merging(self) -> Path:
        self.state = "merging"
        self.files = {}
        return self.write()

    def complete(self) -> list[Path]:
        """Mark the result complete and remove the previous result's files that this one did
        not write; returns the removed paths."""
        keep = set(self.files) | set(self.inputs)
        removed = []
        for name in self.previous:
            p = self.folder / name
            if Path(name).is_absolute() or ".." in Path(name).parts:
                continue                     # never outside the folder, whatever the manifest says
            if name not in keep and p.is_file() and not p.is_symlink():
                p.unlink()
                removed.append(p)
        self.previous = []
        self.state = "complete"
        self.write()
        return removed


def write_result(folder, job: str, write, frames: dict | None = None, identity: str | None = None) -> dict:
    """Write a one-step result (a run, a life study's tables) with its manifest: the folder is
    marked as being written, ``write()`` writes the files (returns name → path), each written
    file is recorded (``frames``: name → the table written, for its rows and ids), the result is
    marked complete and the previous result's files that this one lacks are removed."""
    folder = Path(folder)
    m = Manifest(folder, job, identity)
    m.begin(Manifest.read_replaceable(folder))
    m.merging()
    with m.recording():
        files = write()
    for name, frame in (frames or {}).items():
        if name in files:
            m.add(files[name], name, frame)
    m.complete()
    return files
