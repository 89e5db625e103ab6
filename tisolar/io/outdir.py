"""Output folders that cannot lose or mix data.

Every folder tisolar writes into is *held* for the run: an exclusive ``flock`` on
``OUT/.tisolar.lock`` (released by the kernel when the process ends, however it ends, so a
killed run never leaves a stale lock), whose text names the holder (pid, host, command,
start time) for the error a second process gets. A marker ``OUT/.tisolar.json`` records what
made the folder (``run``, ``study``, ``paper``, ``validation``) and, for a study, its
fingerprint. tisolar refuses, before any work, to write into

- a path that is a file, lies under a file, or cannot be created or written;
- a folder held by another process;
- a non-empty folder without a marker (made by something else: a user's data folder);
- a folder made by another kind of job (a ``run`` into a study's folder would replace its
  ``summary.parquet``);

unless ``force=True`` (``--force``), which still never breaks another process's lock.
"""
from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import socket
import sys
from pathlib import Path

__all__ = ["OutDirError", "OutDir", "LOCK_NAME", "MARKER_NAME", "check_out_path"]

LOCK_NAME = ".tisolar.lock"
MARKER_NAME = ".tisolar.json"


class OutDirError(ValueError):
    """The output folder cannot be used; the message says why and what to do."""


def check_out_path(path, *, option: str = "--out") -> Path:
    """Create the folder (and its parents) and check that it is a writable folder."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise OutDirError(f"{option} {out}: is a file, not a folder")
    for parent in out.parents:
        if parent.exists() and not parent.is_dir():
            raise OutDirError(f"{option} {out}: {parent} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutDirError(f"{option} {out}: cannot create the folder ({e.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise OutDirError(f"{option} {out}: the folder is not writable")
    return out


class OutDir:
    """An output folder held by this process for one job (a context manager).

    Args:
        path: the folder (created if missing).
        kind: what writes into it: ``"run"``, ``"study"``, ``"life"``, ``"paper"`` or ``"validation"``.
        identity: for a study, its fingerprint (recorded in the marker).
        force: write into a foreign or other-kind folder anyway.
        option: the name of the option the path came from, for messages.
    """

    def __init__(self, path, kind: str, *, identity: str | None = None, force: bool = False,
                 option: str = "--out"):
        self.path, self.kind, self.identity, self.force, self.option = Path(path), kind, identity, force, option
        self._fd: int | None = None

    # -- the lock ---------------------------------------------------------------------------
    def _lock(self) -> None:
        import fcntl
        lock = self.path / LOCK_NAME
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
        except OSError as e:
            if e.errno == errno.ELOOP:
                raise OutDirError(f"{self.option} {self.path}: {lock} is a symbolic link; remove it") from None
            raise OutDirError(f"{self.option} {self.path}: cannot create {LOCK_NAME} ({e.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 4096).decode(errors="replace").strip() or "another process"
            os.close(fd)
            raise OutDirError(f"{self.option} {self.path} is in use by {holder}; wait for it to finish "
                              "or choose another folder") from None
        info = (f"pid {os.getpid()} on {socket.gethostname()} (`{' '.join(sys.argv) or 'python'}`, "
                f"since {_dt.datetime.now().isoformat(timespec='seconds')})")
        os.ftruncate(fd, 0)
        os.write(fd, info.encode())
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)        # closing the descriptor drops the flock
            self._fd = None

    # -- what made the folder -----------------------------------------------------------------
    def marker(self) -> dict | None:
        m = self.path / MARKER_NAME
        if not m.is_file():
            return None
        try:
            return json.loads(m.read_text())
        except (OSError, ValueError):
            return {"kind": "unreadable"}

    def _check_owner(self) -> None:
        if self.force:
            return
        mark = self.marker()
        others = [p.name for p in self.path.iterdir() if p.name not in (LOCK_NAME, MARKER_NAME)]
        if mark is None:
            if others:
                shown = ", ".join(sorted(others)[:5]) + (" …" if len(others) > 5 else "")
                raise OutDirError(f"{self.option} {self.path}: the folder holds files tisolar did not make "
                                  f"({shown}); choose an empty or new folder, or pass --force to write into it")
            return
        if mark.get("kind") != self.kind and others:
            what = mark.get("kind")
            name = f" {mark['name']!r}" if mark.get("name") else ""
            raise OutDirError(f"{self.option} {self.path}: the folder holds the results of a tisolar {what}{name}; "
                              f"a {self.kind} would replace its tables. Choose another folder, or pass --force")

    def _write_marker(self, name: str | None) -> None:
        from .._version import __version__
        from .files import write_text
        mark = dict(kind=self.kind, identity=self.identity, name=name, version=__version__,
                    created=_dt.datetime.now().isoformat(timespec="seconds"))
        old = self.marker()
        if old and old.get("kind") == self.kind and old.get("identity") == self.identity:
            return
        write_text(json.dumps(mark, indent=1), self.path / MARKER_NAME)

    def write_marker(self, name: str | None = None) -> None:
        """Record what made the folder (deferred by ``acquire(mark=False)`` until the job's own
        checks have passed, so that a refused job leaves the marker as it was)."""
        self._write_marker(name)

    def acquire(self, name: str | None = None, *, mark: bool = True) -> "OutDir":
        check_out_path(self.path, option=self.option)
        self._lock()
        try:
            self._check_owner()
            if self.marker() is not None:
                # a killed write's temporary files: no other writer can be at work here now
                from .manifest import remove_temporaries
                remove_temporaries(self.path)
            if mark:
                self._write_marker(name)
        except BaseException:
            self.release()
            raise
        return self

    def __enter__(self) -> "OutDir":
        return self.acquire() if self._fd is None else self

    def __exit__(self, *exc) -> None:
        self.release()
