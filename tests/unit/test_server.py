"""`tisolar serve`: a command run in the resident server writes what it writes in its own
process, reports the same errors and exit codes, ends on the caller's Ctrl-C, and the server
stops on request; a job that asks for other kernels is not run there."""
import os
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest

from tisolar import server

pytestmark = pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="the server needs Unix sockets")


def _env(folder):
    env = {k: v for k, v in os.environ.items() if k != server.USE_ENV}
    env[server.DIR_ENV] = str(folder)
    env.pop("TISOLAR_COMPILE", None)
    return env


def _cli(env, *argv, timeout=300):
    return subprocess.run([sys.executable, "-m", "tisolar.cli", *argv], env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """A server of fast-mode kernels in its own process: (its environment, its process)."""
    folder = tmp_path_factory.mktemp("server")
    env = _env(folder)
    proc = subprocess.Popen([sys.executable, "-m", "tisolar.cli", "serve", "--compile", "fast", "--idle-minutes", "10"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.time() + 600
    line = ""
    while "ready" not in line:
        line = proc.stdout.readline()
        assert line or proc.poll() is None, "the server ended before it was ready"
        assert time.time() < deadline, "the server was not ready in 10 minutes"
    yield env, proc
    if proc.poll() is None:
        proc.terminate()
        proc.wait(60)


def test_a_run_in_the_server_writes_what_its_own_process_writes(served, tmp_path):
    env, proc = served
    there = _cli(env, "run", "--model", "CJ-M", "--t-end", "0.3", "--out", str(tmp_path / "served"), "--quiet")
    assert there.returncode == 0, there.stderr
    assert "CJ-M: finished at t = 0.3 s" in there.stdout and "wrote" in there.stdout
    here = _cli({**env, server.USE_ENV: "0"}, "run", "--model", "CJ-M", "--t-end", "0.3",
                "--out", str(tmp_path / "own"), "--quiet")
    assert here.returncode == 0, here.stderr
    for table in ("summary", "timeseries"):
        pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "served" / f"{table}.parquet"),
                                      pd.read_parquet(tmp_path / "own" / f"{table}.parquet"))
    assert sorted(p.name for p in (tmp_path / "served").iterdir()) == sorted(p.name for p in (tmp_path / "own").iterdir())


def test_a_bad_input_is_the_same_error_and_the_server_goes_on(served, tmp_path):
    env, proc = served
    bad = _cli(env, "run", "--model", "NO-SUCH-MODEL", "--t-end", "0.1", "--out", str(tmp_path / "bad"))
    assert bad.returncode == 2 and "error:" in bad.stderr
    assert not (tmp_path / "bad").exists()
    opt = _cli(env, "run", "--t-end", "-1")           # argparse's own exit through the server
    assert opt.returncode == 2 and "--t-end" in opt.stderr
    status = _cli(env, "serve", "--status")
    assert status.returncode == 0 and "serves this environment" in status.stdout
    assert proc.poll() is None


def test_ctrl_c_in_the_caller_ends_the_job_not_the_server(served, tmp_path):
    env, proc = served
    # Ctrl-C as a terminal sends it: SIGINT, with Python's own handler (a test runner started in
    # the background hands its children SIGINT ignored)
    caller = subprocess.Popen([sys.executable, "-m", "tisolar.cli", "run", "--model", "CJ-T-M", "--t-end", "120",
                               "--out", str(tmp_path / "long")], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = ""
    while " t = " not in seen:                              # stepping has begun in the server
        seen = caller.stderr.readline()
        assert seen, "the caller ended before the job stepped"
    caller.send_signal(signal.SIGINT)
    out, err = caller.communicate(timeout=120)
    assert caller.returncode == 130, err
    assert "interrupted (Ctrl-C)" in err
    assert not (tmp_path / "long" / "summary.parquet").exists()
    again = _cli(env, "run", "--model", "III", "--t-end", "0.1", "--out", str(tmp_path / "after"), "--quiet")
    assert again.returncode == 0, again.stderr


def test_a_job_for_other_kernels_is_not_run_in_the_server():
    assert server._refusal(["run", "--compile", "optimized"], {}, "fast")
    assert server._refusal(["run", "--compile=optimized"], {}, "fast")
    assert server._refusal(["run"], {"TISOLAR_COMPILE": "optimized"}, "fast")
    assert server._refusal(["run", "--arch", "cuda"], {}, "fast")
    assert server._refusal(["run", "--compile", "auto"], {}, "fast") is None
    assert server._refusal(["run"], {"TISOLAR_COMPILE": "fast"}, "fast") is None


def test_no_server_or_another_environment_runs_here(tmp_path, monkeypatch):
    monkeypatch.setenv(server.DIR_ENV, str(tmp_path))
    monkeypatch.delenv(server.USE_ENV, raising=False)
    assert server.forward(["run"]) is None                  # none running
    stale = server.socket_path()
    stale.parent.mkdir(parents=True, exist_ok=True)
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(stale))
    s.close()                                               # a socket file nobody listens on
    assert server.forward(["run"]) is None and not stale.exists()
    key = stale.name
    monkeypatch.setenv("TISOLAR_CAPACITY", "64")            # another engine: another server
    assert server.socket_path().name != key
    monkeypatch.setenv("TISOLAR_COMPILE", "optimized")      # checked per job instead
    monkeypatch.delenv("TISOLAR_CAPACITY")
    assert server.socket_path().name == key
    assert server.forward(["presets"]) is None and server.forward(["run", "--help"]) is None


def test_stop_ends_the_server(served):
    env, proc = served
    stopped = _cli(env, "serve", "--stop")
    assert stopped.returncode == 0, stopped.stderr
    proc.wait(60)
    rest = proc.stdout.read()
    assert "stopped on request" in rest
    assert "job 1 `run --model CJ-M" in rest
    assert not list(_folder(env).glob("*.sock"))
    assert _cli(env, "serve", "--status").returncode == 1


def _folder(env):
    from pathlib import Path
    return Path(env[server.DIR_ENV])
