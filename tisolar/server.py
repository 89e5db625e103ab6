"""A resident process that keeps the compiled kernels loaded, so that a command line's warm
start costs its own work and not Taichi's (docs/performance.md, "Warm start": why, the key, the
measurements).

``tisolar serve`` starts Taichi, loads the kernels of the presets' mesh and waits on a Unix
socket. While it runs, the simulating commands (:data:`FORWARDED`) of the same environment run in
it, one at a time, in the caller's folder and environment; their output, exit code and Ctrl-C
travel between the two processes, and the files are those of a run in its own process (tested).
It is found by a key over the Python executable, tisolar's sources and every ``TISOLAR_*`` and
``TI_*`` variable but :data:`_NOT_KEYED`; a job asking for another compile mode or arch runs in
its own process. ``TISOLAR_SERVER=0`` bypasses a server. Unix only; the socket lives in a 0700
folder (``TISOLAR_SERVER_DIR``, default ``~/.cache/tisolar/server``).

Only the standard library is imported until the server starts Taichi: where no server runs, the
caller's side costs a glance into the socket folder; where one does, ≈ 0.15 s for the key.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import socket
import struct
import sys
import threading
import time
from pathlib import Path

__all__ = ["FORWARDED", "add_parser", "forward", "socket_path", "serve"]

USE_ENV, DIR_ENV = "TISOLAR_SERVER", "TISOLAR_SERVER_DIR"
FORWARDED = ("run", "validate", "ensemble", "life", "paper")
"""The commands a running server executes; the others are as quick in their own process."""
_NOT_KEYED = {USE_ENV, DIR_ENV, "TISOLAR_COMPILE"}
"""Variables outside the key: the compile mode is checked per job against the server's."""
_HEADER = struct.Struct("!cI")
_BUSY_NOTICE_S = 1.0


# ------------------------------------------------------------------ frames
def _send(conn, kind: bytes, payload: bytes = b"") -> None:
    conn.sendall(_HEADER.pack(kind, len(payload)) + payload)


def _recv_exact(conn, n: int) -> bytes | None:
    buf = b""
    while len(buf) < n:
        part = conn.recv(n - len(buf))
        if not part:
            return None
        buf += part
    return buf


def _recv(conn):
    """The next frame as (kind, payload), or None when the other side has gone."""
    head = _recv_exact(conn, _HEADER.size)
    if head is None:
        return None
    kind, n = _HEADER.unpack(head)
    body = _recv_exact(conn, n) if n else b""
    return None if body is None else (kind, body)


# ------------------------------------------------------------------ where
def _key() -> str:
    from .sim.kernel_cache import _source_digest
    h = hashlib.sha256()
    h.update(sys.executable.encode())
    h.update(_source_digest().encode())
    for k in sorted(os.environ):
        if (k.startswith("TISOLAR_") or k.startswith("TI_")) and k not in _NOT_KEYED:
            h.update(f"{k}={os.environ[k]}\0".encode())
    return h.hexdigest()[:16]


def _folder() -> Path:
    return Path(os.environ.get(DIR_ENV) or Path.home() / ".cache" / "tisolar" / "server")


def socket_path() -> Path:
    """The socket of this environment's server (it may not be running)."""
    return _folder() / f"{_key()}.sock"


def _connect(path: Path):
    """A connection to the server at ``path``, or None (a stale socket is removed)."""
    if not path.exists():
        return None
    conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        conn.connect(str(path))
    except ConnectionRefusedError:
        conn.close()
        with contextlib.suppress(OSError):
            path.unlink()                   # a server that died without removing it
        return None
    except OSError:
        conn.close()
        return None
    return conn


# ------------------------------------------------------------------ the caller's side
def forward(argv: list[str]) -> int | None:
    """Run ``argv`` in this environment's server: its exit code, or None where no server serves
    it (none running, another key, ``TISOLAR_SERVER=0``, not a simulating command, another
    compile mode or arch) and the command runs in this process."""
    if (os.environ.get(USE_ENV, "").strip() == "0" or not hasattr(socket, "AF_UNIX") or not argv
            or argv[0] not in FORWARDED or {"-h", "--help"} & set(argv)):
        return None
    if not any(_folder().glob("*.sock")):   # no server at all: the key (0.1 s of imports) is not needed
        return None
    conn = _connect(socket_path())
    if conn is None:
        return None
    with conn:
        try:
            return _follow(conn, argv)
        except KeyboardInterrupt:           # before the job was sent, or a second Ctrl-C's
            print("\nerror: interrupted (Ctrl-C)", file=sys.stderr)
            return 130
        except BrokenPipeError:             # `tisolar … | head`: the reader has gone; end the job
            with contextlib.suppress(OSError):
                _send(conn, b"i")
            with contextlib.suppress(OSError):
                sys.stdout = open(os.devnull, "w")
            return 0


def _follow(conn, argv: list[str]) -> int | None:
    """Send the job, then show its output as it comes: the exit code, or None if refused."""
    _send(conn, b"j", json.dumps({"argv": list(argv), "cwd": os.getcwd(), "env": dict(os.environ)}).encode())
    conn.settimeout(_BUSY_NOTICE_S)
    try:
        try:
            frame = _recv(conn)
        except socket.timeout:
            print("tisolar: the server is busy with another job; waiting "
                  f"({USE_ENV}=0 runs this one here instead)", file=sys.stderr, flush=True)
            conn.settimeout(None)
            frame = _recv(conn)
    except KeyboardInterrupt:               # the server ends the job at once: its caller has gone
        print("\nerror: interrupted (Ctrl-C) before the server began the job; nothing was run", file=sys.stderr)
        return 130
    conn.settimeout(None)
    if frame is not None and frame[0] == b"r":
        print(f"tisolar: {frame[1].decode()}; running here", file=sys.stderr, flush=True)
        return None
    interrupted = False
    while frame is not None:
        try:                                # Ctrl-C may come while a frame is shown or awaited
            kind, body = frame
            if kind == b"o":
                sys.stdout.write(body.decode())
                sys.stdout.flush()
            elif kind == b"e":
                sys.stderr.write(body.decode())
                sys.stderr.flush()
            elif kind == b"x":
                return int(body.decode())
            frame = _recv(conn)
        except KeyboardInterrupt:
            if interrupted:
                return 130
            interrupted = True
            with contextlib.suppress(OSError):
                _send(conn, b"i")           # the job ends as on Ctrl-C in its own process
            frame = (b"", b"")
    print("error: the tisolar server ended during the job (its own terminal says why); "
          f"run the command again ({USE_ENV}=0 runs it here)", file=sys.stderr)
    return 1


# ------------------------------------------------------------------ the server's side
class _Stream(io.TextIOBase):
    """A job's stdout or stderr, sent to the caller as frames."""

    def __init__(self, conn, kind: bytes):
        self.conn, self.kind = conn, kind

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        if text:
            try:
                _send(self.conn, self.kind, text.encode())
            except OSError:
                raise BrokenPipeError("the caller has gone") from None
        return len(text)


def _refusal(argv: list[str], env: dict, mode: str) -> str | None:
    """Why the server does not run this job, or None."""
    def option(name):
        for k, a in enumerate(argv):
            if a == name and k + 1 < len(argv):
                return argv[k + 1]
            if a.startswith(name + "="):
                return a.split("=", 1)[1]
        return None
    want = option("--compile") or env.get("TISOLAR_COMPILE", "").strip() or "auto"
    if want not in ("auto", mode):
        return f"the server runs {mode}-mode kernels and this job asks for {want}"
    arch = option("--arch")
    if arch not in (None, "cpu"):
        return f"the server runs on the cpu arch and this job asks for {arch}"
    return None


class _Job:
    """One job in the server's main thread, with a watcher that turns the caller's Ctrl-C (or
    its disappearance) into a KeyboardInterrupt in the job."""

    def __init__(self, conn, run):
        self.conn, self.run_argv, self.lock, self.running = conn, run, threading.Lock(), False

    def _watch(self) -> None:
        import _thread
        while True:
            try:
                frame = _recv(self.conn)
            except OSError:
                frame = None
            with self.lock:
                if not self.running:
                    return
                if frame is None or frame[0] == b"i":
                    _thread.interrupt_main()
                    return

    def run(self, job: dict) -> int:
        saved_env, saved_cwd = dict(os.environ), os.getcwd()
        out, err = _Stream(self.conn, b"o"), _Stream(self.conn, b"e")
        watcher = threading.Thread(target=self._watch, daemon=True)
        try:
            os.environ.clear()
            os.environ.update(job["env"])
            os.environ[USE_ENV] = "0"               # the job's own `main` must not call the server
            os.chdir(job["cwd"])
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                with self.lock:
                    self.running = True
                watcher.start()
                try:
                    code = self.run_argv(job["argv"])
                except SystemExit as e:             # argparse: a bad option, --help
                    code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
                except BrokenPipeError:
                    code = 130
                except Exception:                   # a defect: the caller gets the traceback
                    import traceback
                    traceback.print_exc()
                    code = 1
                finally:
                    with self.lock:
                        self.running = False
        finally:
            os.environ.clear()
            os.environ.update(saved_env)
            os.chdir(saved_cwd)
        return int(code)


def _prewarm() -> float:
    """Load (or compile) the kernels of the presets' mesh: [s]."""
    from .params import preset
    from .sim.runner import simulate
    t0 = time.perf_counter()
    simulate(preset("III"), t_end=0.01, output_dt=0.01, progress=False)
    return time.perf_counter() - t0


def serve(run, *, compile: str | None = None, idle_minutes: float = 60.0, prewarm: bool = True) -> int:
    """Run the server in this process until it is stopped, interrupted or idle for
    ``idle_minutes``; Taichi on the cpu arch in the compile mode ``compile`` (default:
    ``TISOLAR_COMPILE``; ``auto`` is ``fast`` here, as for a short run). ``run(argv) -> int``
    runs a job's command line (:func:`tisolar.cli.main`, handed in: the command line imports
    this module)."""
    if not hasattr(socket, "AF_UNIX"):
        print("error: tisolar serve needs Unix sockets (AF_UNIX), which this platform lacks", file=sys.stderr)
        return 2
    from .faults import Terminated
    from .sim import backend
    path = socket_path()
    if _serving(path):
        return 2
    import signal
    # the watcher ends a job by a simulated SIGINT, which does nothing where SIGINT is ignored
    # (a server started from a background shell inherits that)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    mode = backend.compile_mode(compile)
    mode = "fast" if mode == "auto" else mode
    backend.init("cpu", compile=mode)
    loaded = _prewarm() if prewarm else 0.0
    if _serving(path):                      # another one started while this one loaded
        return 2
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(str(path))
    listener.listen(16)
    listener.settimeout(idle_minutes * 60.0)
    print(f"tisolar server ready: {mode}-mode kernels loaded in {loaded:.1f} s, pid {os.getpid()}, "
          f"{path}; it stops after {idle_minutes:g} min idle or on `tisolar serve --stop`", flush=True)
    jobs = 0
    try:
        while True:
            try:
                conn, _ = listener.accept()
            except socket.timeout:
                print(f"tisolar server: idle for {idle_minutes:g} min; stopping", flush=True)
                break
            with conn:
                conn.settimeout(None)
                frame = _recv(conn)
                if frame is None or frame[0] != b"j":
                    continue
                job = json.loads(frame[1].decode())
                if job.get("stop"):
                    _send(conn, b"x", b"0")
                    print("tisolar server: stopped on request", flush=True)
                    break
                why = _refusal(job["argv"], job["env"], mode)
                if why is not None:
                    _send(conn, b"r", why.encode())
                    continue
                _send(conn, b"a")
                t0 = time.perf_counter()
                try:
                    code = _Job(conn, run).run(job)
                except KeyboardInterrupt:           # the caller's Ctrl-C, arrived as the job ended
                    code = 130
                jobs += 1
                print(f"tisolar server: job {jobs} `{' '.join(job['argv'])}` in {job['cwd']}: "
                      f"exit {code}, {time.perf_counter() - t0:.1f} s", flush=True)
                with contextlib.suppress(OSError):      # (a send that fails: the caller, gone, woke it)
                    _send(conn, b"x", str(code).encode())
                    conn.shutdown(socket.SHUT_RDWR)     # wakes the job's watcher, blocked in recv
                if code == 143:                     # SIGTERM was meant for the server
                    raise Terminated()
    except KeyboardInterrupt as e:
        how = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        print(f"tisolar server: {how}; stopping", flush=True)
    finally:
        listener.close()
        with contextlib.suppress(OSError):
            path.unlink()
    return 0


def _serving(path: Path) -> bool:
    """Whether a server answers at ``path`` (then says so, for ``serve`` to refuse); a stale
    socket there is removed."""
    probe = _connect(path)
    if probe is None:
        return False
    probe.close()
    print(f"error: a tisolar server already serves this environment at {path}; "
          "`tisolar serve --stop` stops it", file=sys.stderr)
    return True


def stop(*, every: bool = False) -> int:
    """Stop this environment's server (``every``: every server in the folder, those of other
    sources or environments too): 0, or 1 where none runs."""
    here = socket_path()
    paths = sorted(here.parent.glob("*.sock")) if every else [here]
    stopped = 0
    for path in paths:
        conn = _connect(path)
        if conn is None:
            continue
        with conn:
            _send(conn, b"j", json.dumps({"stop": True}).encode())
            frame = _recv(conn)
        if frame and frame[0] == b"x":
            stopped += 1
            print(f"stopped the tisolar server at {path}")
        else:
            print(f"the tisolar server at {path} did not answer the stop", file=sys.stderr)
    if not stopped:
        others = [] if every else [p for p in here.parent.glob("*.sock") if p != here]
        print("no tisolar server runs for this environment"
              + (f" ({len(others)} of other sources or environments in {here.parent}: "
                 "`tisolar serve --stop --all`)" if others else ""), file=sys.stderr)
    return 0 if stopped else 1


def _command(args, run) -> int:
    if args.stop:
        return stop(every=args.all)
    if args.status:
        path = socket_path()
        conn = _connect(path)
        if conn is not None:
            conn.close()
        print(f"a tisolar server serves this environment at {path}" if conn is not None
              else "no tisolar server runs for this environment")
        return 0 if conn is not None else 1
    return serve(run, compile=args.compile, idle_minutes=args.idle_minutes)


def add_parser(sub, fmt, positive, run) -> None:
    """The ``serve`` command of :func:`tisolar.cli.build_parser`; ``run`` runs a job's command line."""
    sv = sub.add_parser("serve", formatter_class=fmt,
                        help="keep the compiled kernels loaded in a resident process, which later `run`, "
                             "`ensemble`, `validate`, `life` and `paper` commands of this environment run in")
    from .sim.backend import COMPILE_MODES
    sv.add_argument("--compile", default=None, choices=COMPILE_MODES,
                    help="the server's kernels (default: TISOLAR_COMPILE; auto is fast here); the jobs that "
                         "leave it to auto run on them, so long studies want optimized")
    sv.add_argument("--idle-minutes", type=positive, default=60.0, help="stop after this long without a job")
    sv.add_argument("--stop", action="store_true", help="stop this environment's server")
    sv.add_argument("--all", action="store_true", help="with --stop: every server in the folder (other "
                    "sources or environments too)")
    sv.add_argument("--status", action="store_true", help="say whether a server serves this environment")
    sv.set_defaults(func=lambda args: _command(args, run))
