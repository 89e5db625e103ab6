"""The kernel bundle that starts Dask workers warm (tisolar/sim/kernel_cache.py), without
compiling: its key, the marker of the meshes it holds, packing, unpacking once per machine,
and the store's pruning. Shipping to real workers is tested in tests/ensemble/test_scaleout.py."""
import json
import os
import time

from tisolar import preset
from tisolar.sim import kernel_cache


def test_the_key_names_what_decides_the_compiled_code():
    from tisolar.sim.taichi_choice import distribution_version
    fast, opt = kernel_cache.bundle_key("cpu", "fast"), kernel_cache.bundle_key("cpu", "optimized")
    assert fast != opt and fast.startswith(distribution_version().replace("==", "-") + "_")
    assert "_cpu_fast_" in fast and kernel_cache.bundle_key("cpu", "fast") == fast


def test_a_mesh_is_missing_until_the_marker_lists_it(tmp_path, monkeypatch):
    a = preset("CJ-M")
    b = a.replace({"panel.elem_count": 4})
    assert kernel_cache.mesh_key(a, 2) != kernel_cache.mesh_key(b, 2)
    assert kernel_cache.missing(tmp_path, [a, b], 2) == [a, b]
    (tmp_path / "tisolar-primed.json").write_text(json.dumps([kernel_cache.mesh_key(a, 2)]))
    assert kernel_cache.missing(tmp_path, [a, b], 2) == [b]
    # Taichi keys its cache by the CPU threads too: kernels for 2 threads do not serve 1
    assert kernel_cache.missing(tmp_path, [a], 1) == [a]
    # the capacity is part of the engine: another capacity is another mesh
    monkeypatch.setenv("TISOLAR_CAPACITY", "64")
    assert kernel_cache.missing(tmp_path, [a], 2) == [a]


def test_pack_and_unpack_once_per_machine(tmp_path):
    src = tmp_path / "store"
    src.mkdir()
    (src / "T1.tic").write_bytes(b"\x00kernel")
    (src / "ticache.tcb").write_bytes(b"meta")
    (src / "ticache.lock").write_text("")
    blob = kernel_cache.pack(src)
    os.utime(src / "T1.tic", (1.0, 1.0))
    assert kernel_cache.pack(src) == blob        # the same files, the same bytes: a worker knows it has them
    dest = tmp_path / "worker" / "bundle"
    assert kernel_cache.unpack(blob, dest) == dest
    assert sorted(p.name for p in dest.iterdir()) == ["T1.tic", "ticache.tcb"]      # no lock file
    assert (dest / "T1.tic").read_bytes() == b"\x00kernel"
    # a folder already there (another worker process's) is kept, not overwritten
    (dest / "T2.tic").write_bytes(b"compiled there")
    kernel_cache.unpack(blob, dest)
    assert (dest / "T2.tic").exists() and not [p for p in dest.parent.iterdir() if p != dest]


def test_the_store_keeps_the_most_recent_bundles(tmp_path):
    for k in range(kernel_cache.STORE_KEEP + 3):
        f = tmp_path / f"key{k:02d}"
        f.mkdir()
        (f / "tisolar-primed.json").write_text("[]")
        os.utime(f, (time.time() + k, time.time() + k))
    (tmp_path / "not-a-bundle").mkdir()
    kernel_cache._prune(tmp_path, keep=kernel_cache.STORE_KEEP)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(["not-a-bundle"] + [f"key{k:02d}" for k in range(3, kernel_cache.STORE_KEEP + 3)])
