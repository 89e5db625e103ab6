"""Where a result came from: code version and commit, the libraries, the machine, the time,
the command line and the arch — written into every table's metadata."""
from __future__ import annotations

import datetime as _dt
import functools
import platform
import socket
import subprocess
import sys
from pathlib import Path

__all__ = ["provenance"]


@functools.lru_cache(maxsize=1)
def _static() -> dict:
    from importlib import metadata

    from .._version import __version__
    from .taichi_choice import chosen
    versions = {}
    for pkg in (chosen(), "numpy", "pandas", "pyarrow", "scipy"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    commit = None
    here = Path(__file__).resolve().parent
    try:
        r = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
        if r.returncode == 0:
            commit = r.stdout.strip()
            dirty = subprocess.run(["git", "status", "--porcelain", "--", str(here)], cwd=here,
                                   capture_output=True, text=True, timeout=5).stdout.strip()
            commit += "+changes" if dirty else ""
    except (OSError, subprocess.SubprocessError):
        pass
    return dict(version=__version__, git_commit=commit, python=platform.python_version(), libraries=versions,
                host=socket.gethostname(), platform=platform.platform())


def provenance(*, arch: str | None = None) -> dict:
    """The provenance of a result made now in this process."""
    from .backend import current_compile
    return dict(_static(), created=_dt.datetime.now().astimezone().isoformat(timespec="seconds"),
                command=" ".join(sys.argv), arch=arch, compile=current_compile())
