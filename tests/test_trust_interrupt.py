"""Issue 10, item 8: interrupted runs stop cleanly and leave the previous results intact.

``python -m stretchcap analyze … --workers 2 --force`` is killed (SIGINT or SIGTERM) at
several moments over a folder holding earlier results: it exits 130/143, no process it
started is left, the earlier results are intact, and after the next run no temporary
folder is left. Leftovers of a crash (``.NAME.<pid>.xxxx``, ``.NAME.old``) are removed or
recovered by the next run, with a note.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from conftest import copy_of
from stretchcap.pipeline import analyze
from stretchcap.pipeline.outputs import recover_leftovers

SRC = Path(__file__).resolve().parents[1] / "src"
pytestmark = [
    pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and /proc"),
    pytest.mark.serial,  # signals at moments of a run: alone on the machine
]


@pytest.fixture(scope="module")
def done(tmp_path_factory, small_campaign, small_analysis):
    """The shared campaign and a copy of its results, which the killed runs must leave."""
    out = copy_of(small_analysis, tmp_path_factory.mktemp("interrupt") / "results")
    return small_campaign, out, (out / "results.json").read_text()


def _marked(mark: str) -> list[int]:
    """Processes whose environment holds ``mark`` (the run and every process it started)."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if mark.encode() in (proc / "environ").read_bytes():
                pids.append(int(proc.name))
        except OSError:
            continue
    return pids


def _wait_for(condition, timeout: float = 30.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.02)
    return False


MOMENTS = {
    "early": lambda proc, mark, out: _wait_for(lambda: time.sleep(0.3) is None, 1),
    "workers-running": lambda proc, mark, out: _wait_for(lambda: len(_marked(mark)) >= 3),
    # the workers have written cache entries into the staging folder
    "entries-written": lambda proc, mark, out: _wait_for(
        lambda: (
            any(out.parent.glob(f".{out.name}.{proc.pid}.*/cache/*.json"))
            or proc.poll() is not None
        )
    ),
    # the samples are done: the figures and tables are being written
    "writing": lambda proc, mark, out: _wait_for(
        lambda: any(out.parent.glob(f".{out.name}.{proc.pid}.*/figures")) or proc.poll() is not None
    ),
}


@pytest.mark.parametrize(
    ("moment", "signum"),
    [
        ("early", signal.SIGTERM),
        ("workers-running", signal.SIGINT),
        # the later moments each wait for a run to get far (6-12 s): make test-slow
        pytest.param("workers-running", signal.SIGTERM, marks=pytest.mark.slow),
        pytest.param("entries-written", signal.SIGTERM, marks=pytest.mark.slow),
        pytest.param("writing", signal.SIGINT, marks=pytest.mark.slow),
    ],  # fmt: skip
)
def test_a_killed_run_leaves_the_previous_results_and_no_process(done, moment, signum):
    campaign, out, before = done
    shutil.rmtree(out / "cache", ignore_errors=True)  # every sample is computed, in workers
    mark = f"STRETCHCAP_TEST_RUN={uuid.uuid4()}"
    env = {**os.environ, "PYTHONPATH": str(SRC), mark.split("=")[0]: mark.split("=")[1]}
    cmd = [sys.executable, "-m", "stretchcap", "analyze", str(campaign), "--out", str(out),
           "--workers", "2", "--force", "--format", "json"]  # fmt: skip
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        MOMENTS[moment](proc, mark, out)
        finished = proc.poll() is not None
        if not finished:
            proc.send_signal(signum)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:  # pragma: no cover - only if the test fails
            proc.kill()
    if finished or proc.returncode == 0:  # it was done before the signal: a new result
        pytest.skip(f"the run ended before the {moment} signal")
    if moment == "early" and proc.returncode == -signum:
        pass  # killed while Python was still importing, before a handler or anything started
    else:
        assert proc.returncode == 128 + signum, err
        assert err.decode().strip().splitlines()[-1].startswith("stretchcap: error: interrupted")
    assert _wait_for(lambda: not _marked(mark), 10), f"processes left: {_marked(mark)}"
    assert (out / "results.json").read_text() == before, "the previous results changed"
    assert not list(out.parent.glob(f".{out.name}.*")), "a temporary folder was left"


def test_leftovers_of_a_crash_are_removed_with_a_note(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "results.json").write_text("{}")
    dead = tmp_path / f".results.{2**22 + 12345}.abcd"  # a pid above pid_max: not alive
    dead.mkdir()
    live = tmp_path / f".results.{os.getpid()}.efgh"  # a live run's: left alone
    live.mkdir()
    old = tmp_path / ".results.old"
    old.mkdir()
    notes = recover_leftovers(out)
    assert not dead.exists() and not old.exists() and live.exists()
    assert any("removed .results.old" in n for n in notes)
    assert any(dead.name in n for n in notes)


def test_a_replaced_folder_lost_mid_swap_is_recovered(done, tmp_path):
    campaign, out, before = done
    copy = tmp_path / "results"
    shutil.copytree(out, tmp_path / ".results.old")  # killed between its two renames
    from stretchcap.errors import StretchcapError

    with pytest.raises(StretchcapError, match="exists"):  # the old folder is back in place
        analyze(campaign, copy)
    assert (copy / "results.json").read_text() == before


def test_recovered_folder_then_replaced(done, tmp_path):
    campaign, out, before = done
    copy = tmp_path / "results"
    shutil.copytree(out, tmp_path / ".results.old")
    result = analyze(campaign, copy, force=True)
    assert any("recovered results" in n for n in result.results["run_notes"])
    assert json.loads((copy / "results.json").read_text())["run_notes"]
    assert not (tmp_path / ".results.old").exists()


@pytest.mark.parametrize("where", ["click", "stretchcap.cli._signals"])
def test_a_ctrl_c_while_the_command_line_is_imported_is_one_line(where):
    """A Ctrl-C that comes while ``stretchcap.cli`` is still being imported (a SIGINT in the
    first tenth of a second: CI's `measure` interrupt test met it) ends like one during a
    command: the one line and 130, no traceback. The import raises KeyboardInterrupt here as
    Python's own SIGINT handler would."""
    code = f"""
import sys
class Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == {where!r}:
            raise KeyboardInterrupt
sys.meta_path.insert(0, Interrupt())
sys.argv = ["stretchcap", "--version"]
from stretchcap.__main__ import run
run()
"""
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr == "stretchcap: error: interrupted (SIGINT)\n"


def test_the_console_script_runs_the_command_line():
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    code = "import sys; sys.argv = ['stretchcap', '--version']; from stretchcap.__main__ import run; run()"
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("stretchcap, version ")


def test_a_signal_inside_the_import_machinery_is_delivered_after_it():
    """A SIGINT whose handler runs in importlib's own code (a module lock's callback, where
    Python prints a raised exception and goes on: CI's `measure` interrupt test met it at
    0.6 s) is not raised there but delivered again: here, outside ``interruptible``, to
    Python's own handler, which raises KeyboardInterrupt (where Interrupted would mean it
    was raised in the machinery)."""
    import types

    from stretchcap.cli._signals import _raise

    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    frame = types.SimpleNamespace(f_code=compile("pass", "<frozen importlib._bootstrap>", "exec"))
    with pytest.raises(KeyboardInterrupt):
        _raise(signal.SIGINT, frame)  # type: ignore[arg-type]
        for _ in range(1000):  # the signal is handled again at the next check
            time.sleep(0.001)
