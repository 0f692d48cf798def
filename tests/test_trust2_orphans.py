"""Trust, round two, item 2: workers die with their parent, whatever kills it.

``python -m stretchcap analyze … --workers 2`` is sent SIGKILL or SIGTERM at a random moment
of its run (start-up, imports, workers starting, samples, figures): afterwards no process
it started is left (each worker has the parent-death signal and a sentinel thread,
``stretchcap._processes.process_pool``), and a SIGTERM ends the command within seconds.
3 + 3 trials here, 20 + 20 more in the slow suite; the moments come from a seeded generator
(named in a failure's message, so a failing trial can be rerun).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from stretchcap._processes import FORK_OR_SPAWN, process_pool, terminate

SRC = Path(__file__).resolve().parents[1] / "src"
pytestmark = [
    pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc and prctl"),
    pytest.mark.serial,  # signals at random moments of a run: alone on the machine
]

RUN_S = 4.0
"""About how long the small campaign's analysis with 2 workers runs here; moments are drawn
over [0.05, RUN_S] s."""


def _marked(mark: str) -> list[int]:
    """Live processes (zombies excluded) whose environment holds ``mark``."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if mark.encode() not in (proc / "environ").read_bytes():
                continue
            if (proc / "stat").read_text().rsplit(")", 1)[-1].split()[0] == "Z":
                continue
        except OSError:
            continue
        pids.append(int(proc.name))
    return pids


def _wait_for(condition, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.02)
    return condition()


def _trial(campaign: Path, tmp: Path, signum: int, delay: float, what: str) -> None:
    mark = f"STRETCHCAP_ORPHAN_TRIAL={uuid.uuid4()}"
    env = {
        **os.environ,
        "PYTHONPATH": str(SRC),
        mark.split("=")[0]: mark.split("=")[1],
        "PYTHONFAULTHANDLER": "1",
    }  # fmt: skip  (a SIGABRT prints every thread's stack)
    out = tmp / "out"
    cmd = [sys.executable, "-m", "stretchcap", "analyze", str(campaign), "--out", str(out),
           "--workers", "2", "--format", "json"]  # fmt: skip
    with open(tmp / "stderr", "wb") as err:  # a file: an orphan holding a pipe cannot hang us
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=err)
    try:
        time.sleep(delay)
        workers = [p for p in _marked(mark) if p != proc.pid]
        proc.send_signal(signum)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGABRT)  # where it waits, for the message
            proc.wait(timeout=10)
            stacks = (tmp / "stderr").read_text(errors="replace")[-4000:]
            pytest.fail(f"{what}: {signal.Signals(signum).name} at {delay:.2f} s ignored for "
                        f"10 s; its threads:\n{stacks}")  # fmt: skip
        left = [] if _wait_for(lambda: not _marked(mark), 10) else _marked(mark)
        assert not left, f"{what}: at {delay:.2f} s, {len(workers)} worker(s) running; left: {left}"
        if signum == signal.SIGTERM:
            assert proc.returncode in (0, 143, -signal.SIGTERM), (what, proc.returncode)
    finally:
        if proc.poll() is None:  # pragma: no cover - only when the test fails
            proc.kill()
        for pid in _marked(mark):  # pragma: no cover - only when the test fails
            os.kill(pid, signal.SIGKILL)


def _moments(signum: int, n: int, offset: int = 0) -> list[tuple[float, str]]:
    rng = random.Random(f"orphans-{int(signum)}-{offset}")
    name = signal.Signals(signum).name
    return [(rng.uniform(0.05, RUN_S), f"{name} trial {offset + i}") for i in range(n)]


@pytest.mark.parametrize(
    ("signum", "delay", "what"),
    [(s, d, w) for s in (signal.SIGKILL, signal.SIGTERM) for d, w in _moments(s, 3)],
)
def test_no_worker_outlives_a_killed_analyze(small_campaign, tmp_path, signum, delay, what):
    _trial(small_campaign, tmp_path, signum, delay, what)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("signum", "delay", "what"),
    [(s, d, w) for s in (signal.SIGKILL, signal.SIGTERM) for d, w in _moments(s, 20, 100)],
)
def test_no_worker_outlives_a_killed_analyze_many(small_campaign, tmp_path, signum, delay, what):
    _trial(small_campaign, tmp_path, signum, delay, what)


def _parent_pid_and_watch() -> tuple[int, int, bool]:
    import threading

    watching = any(t.name == "stretchcap-parent-watch" for t in threading.enumerate())
    status = Path("/proc/self/status").read_text()
    return os.getppid(), os.getpid(), watching and "SigIgn" in status


def _pdeathsig() -> int:
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    value = ctypes.c_int(0)
    libc.prctl(2, ctypes.byref(value), 0, 0, 0)  # PR_GET_PDEATHSIG
    return value.value


@pytest.mark.parametrize("method", sorted({FORK_OR_SPAWN, "spawn"}))
def test_every_pool_worker_has_the_parent_death_signal_and_the_watch(method):
    pool = process_pool(1, method=method)
    try:
        ppid, pid, watching = pool.submit(_parent_pid_and_watch).result(timeout=60)
        assert ppid == os.getpid() and pid != os.getpid() and watching
        assert pool.submit(_pdeathsig).result(timeout=60) == signal.SIGKILL
    finally:
        terminate(pool)


def test_the_pools_of_analyze_and_simulate_are_made_by_process_pool():
    """No module makes a pool of its own (a test of the source: one start for every pool)."""
    src = SRC / "stretchcap"
    makers = [
        p.relative_to(src).as_posix()
        for p in src.rglob("*.py")
        if "ProcessPoolExecutor(" in p.read_text(encoding="utf-8")
    ]
    assert makers == ["_processes.py"]
