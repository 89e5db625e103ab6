"""Compiled kernels that travel: a study's Taichi offline cache as one small bundle, made once on
the driver and unpacked on every worker before its first shard (docs/scale-out.md, "Workers
start warm").

A Taichi process finds its compiled kernels in its offline cache folder; a fresh machine has
none, so without this every worker of a cluster compiles the same kernels on its first shard
(minutes each, docs/performance.md). The **kernel store** keeps one cache folder per
(Taichi, machine, arch, compile mode, tisolar source) — the things that decide the compiled code
— under ``TISOLAR_KERNEL_STORE`` (default ``~/.cache/tisolar/kernels``; the
:data:`STORE_KEEP` most recent). :func:`prime` fills it
for a study's meshes in a child process (Taichi's cache path is fixed when a process starts
Taichi, and the driver need not start it at all), once: a marker lists the meshes primed, so a
later study on the same meshes costs nothing here. :func:`pack` makes it a small tar.gz (one
mesh, fast mode, one thread count: 3.2 MB of cache, 0.46 MB packed, measured), :func:`unpack`
puts it where a worker's Taichi will look.

Taichi's CPU cache holds LLVM modules, compiled to the machine's code when loaded, so a bundle
serves any machine of the same architecture with the same Taichi; a GPU arch's bundle is made
only where that GPU is (the driver may have none), so :func:`shippable` says no for it.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import platform
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

__all__ = ["STORE_ENV", "bundle_key", "store_dir", "shippable", "missing", "prime", "pack", "unpack", "mesh_key"]

STORE_ENV = "TISOLAR_KERNEL_STORE"
_MARKER = "tisolar-primed.json"

_PRIME = r"""
import pickle, sys
from tisolar.sim.runner import simulate
for p in pickle.load(open(sys.argv[1], "rb")):
    simulate([p], t_end=0.01, output_dt=0.01, arch=sys.argv[2], progress=False)
"""


def _source_digest() -> str:
    """SHA-256 of tisolar's Python sources: the kernels are built from them."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def bundle_key(arch: str, mode: str) -> str:
    """The name of the cache folder that serves ``arch`` and compile ``mode`` with this Taichi,
    this machine architecture and these tisolar sources."""
    from .taichi_choice import distribution_version
    taichi = distribution_version().replace("==", "-")
    return f"{taichi}_{platform.machine()}_{arch}_{mode}_{_source_digest()}"


def store_dir(key: str) -> Path:
    root = Path(os.environ.get(STORE_ENV, "").strip() or Path.home() / ".cache" / "tisolar" / "kernels")
    return root / key


def shippable(arch: str) -> bool:
    """Whether the driver can make a bundle for ``arch``: the CPU's, yes; a GPU's needs the GPU."""
    return arch == "cpu"


def mesh_key(params, threads: int) -> list[int]:
    """The engine an instance needs, as the marker records it: its :class:`Dims`, the capacity
    (``TISOLAR_CAPACITY``) included, since the kernels are compiled for the field shapes; and
    the CPU threads, which Taichi's cache keys hold (a kernel cached for 2 threads is compiled
    again for 1)."""
    from .engine import capacity
    from .model import batch_dims
    return [int(v) for v in batch_dims([params], capacity())] + [int(threads)]


def _primed(folder: Path) -> list:
    marker = folder / _MARKER
    return json.loads(marker.read_text()) if marker.exists() else []


def missing(folder: Path, samples: list, threads: int) -> list:
    """The samples (one InstanceParams per mesh) whose kernels for ``threads`` CPU threads
    ``folder`` does not hold yet."""
    done = _primed(folder)
    return [p for p in samples if mesh_key(p, threads) not in done]


def prime(folder: Path, samples: list, mode: str, threads: int, arch: str = "cpu") -> bool:
    """Compile the kernels of ``samples`` (one InstanceParams per mesh) for Taichi on ``threads``
    CPU threads into ``folder`` in a child process, unless the marker says they are there. True
    if it ran the child."""
    folder.mkdir(parents=True, exist_ok=True)
    todo = missing(folder, samples, threads)
    if not todo:
        return False
    import pickle
    with tempfile.NamedTemporaryFile("wb", suffix=".pkl", delete=False) as f:
        pickle.dump(todo, f)
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(folder), TISOLAR_COMPILE=mode,
               TISOLAR_CPU_THREADS=str(int(threads)))
    try:
        r = subprocess.run([sys.executable, "-c", _PRIME, f.name, arch], env=env, capture_output=True, text=True)
    finally:
        os.unlink(f.name)
    if r.returncode:
        tail = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
        raise RuntimeError(f"compiling the kernels into {folder} failed: {tail}")
    (folder / _MARKER).write_text(json.dumps(_primed(folder) + [mesh_key(p, threads) for p in todo]))
    _prune(folder.parent, keep=STORE_KEEP)
    return True


STORE_KEEP = 8
"""Bundles the store keeps (the most recently made): each tisolar source change makes a new one."""


def _prune(root: Path, keep: int) -> None:
    import shutil
    folders = sorted((p for p in root.iterdir() if (p / _MARKER).exists()), key=lambda p: p.stat().st_mtime,
                     reverse=True)
    for old in folders[keep:]:
        shutil.rmtree(old, ignore_errors=True)


def pack(folder: Path) -> bytes:
    """The cache folder as tar.gz bytes (Taichi's lock files left out), the same bytes for the
    same files: no time stamps or owners, so a worker recognises a bundle it already has."""
    import gzip
    buf = io.BytesIO()
    with gzip.GzipFile(fileobj=buf, mode="wb", mtime=0) as gz, tarfile.open(fileobj=gz, mode="w") as tar:
        for path in sorted(folder.iterdir()):
            if path.is_file() and not path.name.endswith(".lock"):
                info = tarfile.TarInfo(path.name)
                info.size = path.stat().st_size
                info.mode = 0o644
                with open(path, "rb") as f:
                    tar.addfile(info, f)
    return buf.getvalue()


def unpack(blob: bytes, folder: Path) -> Path:
    """Unpack a bundle as ``folder``, once per machine: it is unpacked beside and renamed into
    place, so worker processes starting together on one machine neither race nor see half a
    cache; a folder already there (another process's, or an earlier study's) is kept."""
    if folder.exists():
        return folder
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=folder.name + ".", dir=folder.parent))
    with tarfile.open(fileobj=io.BytesIO(blob), mode="r:gz") as tar:
        tar.extractall(tmp, filter="data")
    try:
        os.rename(tmp, folder)
    except OSError:              # another process put it there first
        import shutil
        shutil.rmtree(tmp, ignore_errors=True)
    _prune(folder.parent, keep=STORE_KEEP)
    return folder
