"""Worker processes shared with the caller (stretchcap._processes)."""

from __future__ import annotations

import os
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from stretchcap._processes import map_shared, start_workers, terminate
from stretchcap.errors import StretchcapError

pytestmark = pytest.mark.serial  # workers, signals and their timing: alone on the machine


def _where(x: int) -> tuple[int, int]:
    time.sleep(0.002)
    return x, threading.get_ident()


def test_map_shared_keeps_the_order_and_shares_the_work():
    with ThreadPoolExecutor(2) as pool:
        out = list(map_shared(_where, range(200), pool, workers=2))
    assert [x for x, _ in out] == list(range(200))
    here = threading.get_ident()
    mine = sum(1 for _, t in out if t == here)
    assert 0 < mine < 200  # this thread took some, the pool the others
    assert len({t for _, t in out}) == 3


def test_map_shared_holds_no_more_than_its_share():
    held = []

    class Counting(ThreadPoolExecutor):
        def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
            future = super().submit(fn, *args, **kwargs)
            held.append(future)
            live = sum(1 for f in held if not f.done())
            assert live <= 3 * 1, live
            return future

    with Counting(1) as pool:
        out = list(map_shared(_where, range(50), pool, workers=1, ahead=3))
    assert [x for x, _ in out] == list(range(50))
    assert held  # the pool took part


def test_map_shared_of_nothing_and_of_one():
    with ThreadPoolExecutor(1) as pool:
        assert list(map_shared(_where, [], pool, workers=1)) == []
        assert [x for x, _ in map_shared(_where, [7], pool, workers=1)] == [7]


def _fails_at_3(x: int) -> int:
    if x == 3:
        raise ValueError("three")
    return x


def test_map_shared_raises_what_the_function_raised():
    with ThreadPoolExecutor(1) as pool, pytest.raises(ValueError, match="three"):
        list(map_shared(_fails_at_3, range(10), pool, workers=1))


def _in_worker() -> tuple[int, bool, bool, int]:
    import signal

    return (
        os.getpid(),
        "stretchcap.imaging.gauge" in sys.modules,
        "pandas" in sys.modules,
        int(signal.getsignal(signal.SIGINT) == signal.SIG_IGN),
    )


@pytest.mark.slow
def test_start_workers_runs_its_initializer_in_a_fresh_process():
    pool = start_workers(1, "stretchcap.imaging.sequence:_worker_init")
    try:
        pid, gauge, pandas, ignores_sigint = pool.submit(_in_worker).result(timeout=60)
        processes = list(pool._processes.values())  # type: ignore[attr-defined]
    finally:
        terminate(pool)
    assert pid != os.getpid()
    assert gauge  # imported there, by the initializer
    assert not pandas  # a gauging worker never needs pandas (memory, start-up)
    assert ignores_sigint  # the parent decides on a Ctrl-C
    assert [p.pid for p in processes] == [pid]
    # terminate ended it: the process itself is gone (its Popen's bookkeeping may lag, the
    # pool's own thread reaping it at the same time)
    assert not _alive(pid)


def test_terminate_leaves_nothing_for_the_exit_hook_to_race():
    """After terminate the pool's manager thread has ended and closed its wake-up pipe, so
    the interpreter's exit hook for process pools (which writes to every such pipe not
    closed) cannot write to it as it closes: that race printed "Bad file descriptor"
    after a Ctrl-C while `measure` started its workers."""
    from concurrent.futures import process

    pool = start_workers(2)  # terminated at once: the workers still starting
    manager = pool._executor_manager_thread  # type: ignore[attr-defined]
    wakeup = process._threads_wakeups[manager]  # type: ignore[attr-defined]
    terminate(pool)
    assert manager is not None and not manager.is_alive()
    assert wakeup._closed


def test_terminate_ends_a_manager_left_waiting_for_a_half_sent_result():
    """A worker terminated while it sent its result leaves part of a message in the results'
    pipe: the pool's manager thread waited for the rest for ever, and the interpreter's exit
    with it (an interrupted `analyze --workers 2` hung after its error line, one run in
    five). Here the half message is written by hand: a header announcing 100 bytes."""
    import struct

    pool = start_workers(1)
    assert pool.submit(os.getpid).result(timeout=60) != os.getpid()
    manager = pool._executor_manager_thread  # type: ignore[attr-defined]
    results = pool._result_queue  # type: ignore[attr-defined]
    os.write(results._writer.fileno(), struct.pack("!i", 100))
    try:
        terminate(pool)
        assert manager is not None and not manager.is_alive()
    finally:
        if manager is not None and manager.is_alive():  # pragma: no cover - the test failed
            results._writer.close()  # else this test's own exit hangs


@pytest.mark.skipif(not hasattr(__import__("signal"), "pthread_sigmask"), reason="POSIX")
def test_terminate_holds_a_second_signal_back_until_it_is_done(monkeypatch):
    """A second Ctrl-C while a pool is terminated is delivered once it is: cut short, the
    steps above were skipped for good (the pool forgets its queues as it shuts down)."""
    import signal

    import stretchcap._processes as processes

    held = []
    monkeypatch.setattr(
        processes,
        "_terminate",
        lambda pool: held.append(signal.pthread_sigmask(signal.SIG_BLOCK, [])),
    )
    terminate(object())
    assert {signal.SIGINT, signal.SIGTERM} <= held[0]
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])  # back after


_ORPHAN_SCRIPT = """
import os, sys, time
from stretchcap._processes import start_workers

if __name__ == "__main__":
    pool = start_workers(2)
    pids = {pool.submit(os.getpid).result(timeout=60) for _ in range(20)}
    print(" ".join(map(str, sorted(pids))), flush=True)
    time.sleep(120)
"""


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, dead but not reaped, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:  # no /proc (not Linux), or gone meanwhile
        return os.path.isdir("/proc") is False


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads process states from /proc")
def test_workers_end_when_their_parent_is_killed(tmp_path):
    """A SIGKILL of the parent (the OOM killer, a CI timeout) leaves no worker behind: each
    watches its parent's sentinel."""
    import signal
    import subprocess

    script = tmp_path / "orphans.py"
    script.write_text(_ORPHAN_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert pids and all(_alive(p) for p in pids)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(p) for p in pids), "a worker outlived its killed parent"
    finally:
        if proc.poll() is None:  # pragma: no cover - only if the test fails
            proc.kill()


@pytest.mark.slow
def test_a_ctrl_c_while_measure_starts_its_workers_prints_no_traceback(tmp_path):
    """SIGINT to the whole process group in the first half second of `measure --workers 3`
    (the workers still importing): one error line (or a finished run), no traceback."""
    import signal
    import subprocess

    import cv2
    import numpy as np

    image = np.full((1000, 1500), 200, np.uint8)  # a run that outlasts the last signal
    image[:, 500:1000] = 40
    for i in range(150):
        cv2.imwrite(str(tmp_path / f"f_{i:02d}.png"), image)
    cmd = [sys.executable, "-m", "stretchcap", "measure", "width", str(tmp_path),
           "--px-per-mm", "10", "--roi-mm", "10", "--workers", "3",
           "--out", str(tmp_path / "w.csv")]  # fmt: skip
    for delay in (0.15, 0.25, 0.35, 0.45, 0.6):
        proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, start_new_session=True)
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert "Traceback" not in err, (delay, err)
        assert proc.returncode in (0, 130), (delay, proc.returncode, err)
        if proc.returncode == 130:
            assert err.strip().splitlines()[-1] == "stretchcap: error: interrupted (SIGINT)"


def _die_unless_in(item: tuple[int, int]) -> int:
    parent, x = item
    if os.getpid() != parent:
        os._exit(3)
    return x


@pytest.mark.slow
def test_a_worker_that_dies_is_an_error_not_a_hang():
    pool = start_workers(1)
    try:
        with pytest.raises(StretchcapError, match="worker process ended unexpectedly"):
            list(map_shared(_die_unless_in, [(os.getpid(), i) for i in range(20)], pool, 1))
    finally:
        terminate(pool)


def test_start_workers_refuses_none():
    with pytest.raises(StretchcapError, match="at least 1"):
        start_workers(0)


def test_the_measure_command_starts_gauging_workers_as_measure_frames_does(tmp_path, monkeypatch):
    import cv2
    import numpy as np

    import stretchcap._processes as processes
    from stretchcap.cli import main
    from stretchcap.imaging import sequence

    started, used = [], []

    class Recording(ThreadPoolExecutor):
        def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
            used.append(args[0][0])  # the frame's path
            return super().submit(fn, *args, **kwargs)

    def start(n, initializer=""):
        started.append((n, initializer))
        return Recording(n)

    monkeypatch.setattr(processes, "start_workers", start)
    image = np.full((80, 120), 200, np.uint8)
    image[:, 40:80] = 40
    for i in range(4):
        cv2.imwrite(str(tmp_path / f"f_{i}.png"), image)
    out = tmp_path / "w.csv"
    args = ["measure", "width", str(tmp_path), "--px-per-mm", "10", "--roi-mm", "4"]
    assert main([*args, "--workers", "3", "--out", str(out)]) == 0
    assert started == [(2, sequence.WORKER_INIT)]  # the workers measure_frames would start
    assert used  # and measure_frames gauged frames in them
    assert main([*args, "--workers", "1", "--out", str(tmp_path / "one.csv")]) == 0
    assert out.read_text() == (tmp_path / "one.csv").read_text()


def _warns(x: int) -> tuple[int, bool]:
    """NumPy's RuntimeWarning and a note of ours, twice each (each printed once); and the
    worker's --verbose flag."""
    import warnings

    import numpy as np

    from stretchcap._processes import VERBOSE
    from stretchcap.errors import StretchcapWarning

    for _ in range(2):
        np.log(np.array([-1.0]))  # invalid value encountered in log
        warnings.warn("a note of ours, from a worker", StretchcapWarning, stacklevel=1)
    return x, VERBOSE["on"]


_METHODS = ["fork", pytest.param("spawn", marks=pytest.mark.slow)]  # spawn: a fresh interpreter


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork")
@pytest.mark.parametrize("method", _METHODS)
@pytest.mark.parametrize("verbose", [False, True], ids=["quiet", "verbose"])
def test_a_worker_prints_warnings_as_the_command_line_does(method, verbose, monkeypatch, capfd):
    """Trust round two, item 5: a library's RuntimeWarning in a worker is never a note of
    ours; with --verbose it is printed as what it is, once; our notes as notes, once."""
    import stretchcap._processes as processes

    monkeypatch.setitem(processes.VERBOSE, "on", verbose)
    pool = processes.process_pool(1, method=method)
    try:
        assert pool.submit(_warns, 3).result(timeout=120) == (3, verbose)  # its flag, too
    finally:
        terminate(pool)
    lines = capfd.readouterr().err.splitlines()
    assert lines.count("stretchcap: note: a note of ours, from a worker") == 1, lines
    assert not any("note: invalid value" in line for line in lines), lines
    library = [line for line in lines if line.startswith("python warning: RuntimeWarning: ")]
    assert len(library) == verbose, lines
    assert all("invalid value encountered in log" in line for line in library)
    assert not any(line.startswith(("Traceback", "  ")) for line in lines), lines  # no two-line


def test_verbose_is_the_flag_the_pools_pass_on(tmp_path):
    """--verbose sets the flag a pool hands its workers, and main resets it for the next."""
    import stretchcap._processes as processes
    from stretchcap.cli import main

    args = ["check", str(tmp_path / "no-campaign")]  # refused at once: the flag is set first
    try:
        assert main(["--verbose", *args]) == 2 and processes.VERBOSE["on"]
        assert main(args) == 2 and not processes.VERBOSE["on"]
    finally:
        processes.VERBOSE["on"] = False
