"""stretchcap.pipeline.cluster: the pre-flight of a Dask cluster, tested the way a cluster
runs (issue 27 items 1, 6, 7).

The cluster is real: a ``dask scheduler`` and ``dask worker`` processes on 127.0.0.1, each
started as its own process (``--no-nanny``, so that the PID is the worker's), with the
tree's code on its PYTHONPATH, every wait bounded, and each stopped by its PID at the end.
"""

from __future__ import annotations

import contextlib
import http.server
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import stretchcap

distributed = pytest.importorskip("distributed")

SRC = Path(stretchcap.__file__).resolve().parent.parent  # the tree whose code the tests run
START = 60.0  # seconds for a process of the cluster to start (a loaded machine)

# A worker that cannot see the campaign: its open() refuses every path under a folder.
DENY = """\
import _io, builtins, io, os

_DENIED = os.environ["STRETCHCAP_TEST_DENY"]
_open = _io.open  # the original, however often this preload is run


def _refusing(file, *args, **kwargs):
    if isinstance(file, (str, os.PathLike)):
        path = os.path.abspath(os.fspath(file))
        if path == _DENIED or path.startswith(_DENIED + os.sep):
            raise PermissionError(13, "Permission denied", os.fspath(file))
    return _open(file, *args, **kwargs)


builtins.open = io.open = _refusing
"""


class Cluster:
    """A scheduler and its workers as processes of their own, stopped by PID."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.procs: list[subprocess.Popen] = []
        self.names: dict[int, str] = {}  # PID → name (and log)
        self.address = ""

    def _env(self, pythonpath: Path = SRC, **extra: str) -> dict[str, str]:
        env = {**os.environ, "PYTHONPATH": str(pythonpath), **extra}
        env.pop("DASK_DISTRIBUTED__SCHEDULER_ADDRESS", None)
        return env

    def _spawn(self, args: list[str], name: str, env: dict[str, str]) -> subprocess.Popen:
        log = open(self.root / f"{name}.log", "wb")  # noqa: SIM115 - closed with the process
        proc = subprocess.Popen(
            [sys.executable, "-m", *args],
            cwd=self.root,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # no terminal signal reaches it; stopped below
        )
        log.close()
        self.procs.append(proc)
        self.names[proc.pid] = name
        return proc

    def start_scheduler(self) -> str:
        info = self.root / "scheduler.json"
        self._spawn(
            ["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0"]
            + ["--no-dashboard", "--scheduler-file", str(info)],
            "scheduler",
            self._env(),
        )
        deadline = time.monotonic() + START
        while time.monotonic() < deadline:
            with contextlib.suppress(OSError, ValueError):
                self.address = json.loads(info.read_text())["address"]
                return self.address
            time.sleep(0.1)
        raise AssertionError(f"no scheduler within {START} s: {self.log('scheduler')}")

    def start_worker(self, name: str, pythonpath: Path = SRC, **options: str) -> subprocess.Popen:
        args = ["distributed.cli.dask_worker", self.address, "--name", name, "--nthreads", "1"]
        args += ["--no-nanny", "--no-dashboard", "--local-directory", str(self.root / name)]
        env = self._env(pythonpath)
        if "deny" in options:
            preload = self.root / f"{name}-deny.py"
            preload.write_text(DENY)
            args += ["--preload", str(preload)]
            env["STRETCHCAP_TEST_DENY"] = options["deny"]
        return self._spawn(args, name, env)

    def workers(self) -> dict[str, str]:
        """Name → address of the workers the scheduler knows."""
        with distributed.Client(self.address, timeout="20s") as client:
            info = client.scheduler_info(n_workers=-1)["workers"]
        return {w["name"]: addr for addr, w in info.items()}

    def wait_for(self, names: set[str]) -> dict[str, str]:
        """Wait (bounded) until exactly the workers ``names`` are connected."""
        deadline = time.monotonic() + START
        while time.monotonic() < deadline:
            if ended := [self.names[p.pid] for p in self.procs if p.poll() is not None]:
                raise AssertionError(f"{ended} ended: {self.log(ended[0])}")
            known = self.workers()
            if set(known) == names:
                return known
            time.sleep(0.2)
        raise AssertionError(f"workers {sorted(known)}, expected {sorted(names)}")

    def stop(self, proc: subprocess.Popen) -> None:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(15)
        self.procs.remove(proc)

    def stop_all(self) -> None:
        for proc in reversed(list(self.procs)):  # the workers before their scheduler
            self.stop(proc)

    def log(self, name: str) -> str:
        path = self.root / f"{name}.log"
        return path.read_text(errors="replace")[-2000:] if path.exists() else ""


@pytest.fixture
def scheduler_only(tmp_path):
    cluster = Cluster(tmp_path)
    try:
        cluster.start_scheduler()
        yield cluster
    finally:
        cluster.stop_all()


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory):
    """A scheduler and two workers ("a", "b"), shared by the slow tests of this module;
    a test that adds a worker stops it before it ends."""
    cluster = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        cluster.start_scheduler()
        cluster.start_worker("a")
        cluster.start_worker("b")
        cluster.wait_for({"a", "b"})
        yield cluster
    finally:
        cluster.stop_all()


def _analyze(capsys, *args: str) -> tuple[int, str]:
    from stretchcap.cli import main

    code = main(["analyze", *args])
    return code, capsys.readouterr().err


def _error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("stretchcap: error:")]


def _cache_files(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "cache").iterdir())}


# ---------------------------------------------------------------------------------------------
# the fast suite


def test_an_http_server_on_the_port_is_one_clear_line_within_the_probe_timeout(
    small_campaign, tmp_path, capsys, monkeypatch
):
    """A web server (the dashboard's port, an easy slip) is refused as no Dask scheduler,
    quickly, and not read as a frame of 3.5e18 bytes ("out of memory")."""
    from stretchcap.pipeline import cluster

    monkeypatch.setattr(cluster, "PROBE_TIMEOUT", 1.0)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        address = f"tcp://127.0.0.1:{server.server_address[1]}"
        began = time.monotonic()
        code, err = _analyze(
            capsys, str(small_campaign), "--out", str(tmp_path / "r"), "--scheduler", address
        )
        took = time.monotonic() - began
    finally:
        server.shutdown()
        server.server_close()
    assert code == 2 and "Traceback" not in err and "memory" not in err
    assert _error_lines(err) == [
        f"stretchcap: error: scheduler {address!r}: does not answer as a Dask scheduler "
        "(no handshake within 1 s: another service on the port, such as the dashboard's "
        "web server?)"
    ]
    assert took < 10
    assert not (tmp_path / "r").exists() and not list(tmp_path.glob(".r.*"))


def test_a_port_that_answers_other_bytes_or_nothing_at_all_is_refused():
    """A service that speaks first (an SSH banner, say) is no Dask handshake; a closed
    port is a refused connection."""
    from stretchcap.errors import ClusterError
    from stretchcap.pipeline.cluster import probe_scheduler

    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]

    def banner() -> None:
        conn, _ = listener.accept()
        with conn:
            conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")
            time.sleep(0.5)

    thread = threading.Thread(target=banner, daemon=True)
    thread.start()
    try:
        with pytest.raises(ClusterError, match=r"its first bytes b'SSH-2.0-' are no Dask"):
            probe_scheduler(f"127.0.0.1:{port}", timeout=5)
    finally:
        thread.join(5)
        listener.close()
    with pytest.raises(ClusterError, match="cannot connect"):  # nothing listens there now
        probe_scheduler(f"tcp://127.0.0.1:{port}", timeout=5)


def test_worker_access_names_what_it_lacks(tmp_path):
    from stretchcap.pipeline.cluster import worker_access

    readable = tmp_path / "tensile.csv"
    readable.write_text("t,x\n")
    assert worker_access(str(readable), str(tmp_path)) == ""
    assert list(tmp_path.iterdir()) == [readable]  # the probe file is gone
    missing = tmp_path / "gone" / "tensile.csv"
    lacks = worker_access(str(missing), str(tmp_path / "gone"))
    assert lacks == (
        f"cannot read the campaign ({missing}: No such file or directory); "
        f"cannot write the output ({tmp_path / 'gone'}: No such file or directory)"
    )


def test_a_cache_key_hashed_elsewhere_holds_the_clients_code_fingerprint(small_campaign):
    """Item 6: the key hashed on a worker (``code=`` the client's fingerprint) is the key
    hashed here; a worker whose code differs refuses instead of keying by its own code."""
    from stretchcap._hashing import code_sha256
    from stretchcap.errors import ClusterError
    from stretchcap.io import read_manifest
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import hash_inputs, run_sample

    campaign, _ = read_manifest(small_campaign)
    sample = campaign.samples[0]
    design, settings = campaign.designs[sample.design], AnalysisSettings()
    with pytest.raises(ClusterError, match=r"^process \d+: runs other stretchcap code \(code "
                       rf"fingerprint {code_sha256()[:12]}…, the client's 0123456789ab…\)"):  # fmt: skip
        run_sample(sample, design, settings, code="0123456789abcdef")
    outcome = run_sample(sample, design, settings, code=code_sha256())
    assert outcome.key == hash_inputs(sample, design, settings) and outcome.result.ok


@pytest.mark.serial  # starts a scheduler process
def test_a_scheduler_without_workers_is_one_line_after_the_wait(
    scheduler_only, small_campaign, tmp_path, capsys
):
    """A scheduler with no worker: refused after --wait-workers S, not waited on for ever,
    before any sample runs or any output is made."""
    began = time.monotonic()
    code, err = _analyze(
        capsys,
        str(small_campaign),
        "--out",
        str(tmp_path / "r"),
        "--scheduler",
        scheduler_only.address,
        "--wait-workers",
        "0.5",
    )
    assert code == 2 and "Traceback" not in err
    assert _error_lines(err) == [
        f"stretchcap: error: scheduler {scheduler_only.address}: has no workers "
        "(waited 0.5 s; --wait-workers S waits longer)"
    ]
    assert time.monotonic() - began < 15
    assert not (tmp_path / "r").exists() and not list(tmp_path.glob(".r.*"))


# ---------------------------------------------------------------------------------------------
# the slow suite: a scheduler and two workers


@pytest.mark.slow
def test_two_workers_give_the_one_process_result_bit_for_bit(
    two_workers, small_campaign, small_analysis, tmp_path, capsys
):
    """Identity with ``--workers 1`` (``small_analysis``): results.json, input hashes (the
    cache keys, with the code fingerprint) and every cache entry the workers wrote."""
    out = tmp_path / "dask"
    code, err = _analyze(capsys, str(small_campaign), "--out", str(out), "--scheduler",
                         two_workers.address, "--format", "json")  # fmt: skip
    assert code == 0, err
    assert "note:" not in err  # both workers passed
    local = json.loads((small_analysis / "results.json").read_text())
    dask = json.loads((out / "results.json").read_text())
    assert dask == local
    assert dask["input_hashes"] == local["input_hashes"]
    assert _cache_files(out) == _cache_files(small_analysis)


@pytest.mark.slow
def test_a_worker_running_other_stretchcap_code_is_refused_by_name(
    two_workers, small_campaign, tmp_path, capsys
):
    """Same version string, one comment more in one module: the worker's code fingerprint
    differs, and the run is refused before any sample, naming that worker."""
    other = tmp_path / "other-src"
    shutil.copytree(SRC / "stretchcap", other / "stretchcap",
                    ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    poisson = other / "stretchcap" / "poisson.py"
    poisson.write_text(poisson.read_text() + "\n# a local edit\n")
    proc = two_workers.start_worker("other", pythonpath=other)
    try:
        address = two_workers.wait_for({"a", "b", "other"})["other"]
        code, err = _analyze(capsys, str(small_campaign), "--out", str(tmp_path / "r"),
                             "--scheduler", two_workers.address)  # fmt: skip
    finally:
        two_workers.stop(proc)
        two_workers.wait_for({"a", "b"})
    assert code == 2 and "Traceback" not in err
    (line,) = _error_lines(err)
    assert line.startswith(
        f"stretchcap: error: worker {address}: runs other stretchcap code (code fingerprint "
    )
    assert line.endswith("install the same stretchcap on every worker")
    assert not (tmp_path / "r").exists() and not list(tmp_path.glob(".r.*"))


@pytest.mark.slow
def test_a_worker_that_cannot_read_the_campaign_is_left_out_with_a_note(
    two_workers, small_campaign, small_analysis, tmp_path, capsys
):
    """A worker whose file system lacks the campaign (its open() refuses it) is named in a
    note and given no task; the healthy workers give the one-process result."""
    proc = two_workers.start_worker("blind", deny=str(small_campaign.resolve()))
    try:
        address = two_workers.wait_for({"a", "b", "blind"})["blind"]
        out = tmp_path / "dask"
        code, err = _analyze(capsys, str(small_campaign), "--out", str(out), "--scheduler",
                             two_workers.address)  # fmt: skip
    finally:
        two_workers.stop(proc)
        two_workers.wait_for({"a", "b"})
    assert code == 0, err
    notes = [line for line in err.splitlines() if line.startswith("note: worker")]
    assert len(notes) == 1 and notes[0].startswith(
        f"note: worker {address} left out of the run: cannot read the campaign "
        f"({small_campaign.resolve()}{os.sep}"
    )
    assert notes[0].endswith("tensile.csv: Permission denied)")
    results = json.loads((out / "results.json").read_text())
    local = json.loads((small_analysis / "results.json").read_text())
    assert results["run_notes"] == [notes[0].removeprefix("note: ")]
    assert {k: v for k, v in results.items() if k != "run_notes"} == {
        k: v for k, v in local.items() if k != "run_notes"
    }
    assert _cache_files(out) == _cache_files(small_analysis)


@pytest.mark.slow
def test_no_worker_that_can_read_the_campaign_is_one_line_naming_each(two_workers, tmp_path):
    """With no worker able to read the campaign's file the cluster is refused, each worker
    named with what it lacks, on one line."""
    from stretchcap.errors import ClusterError
    from stretchcap.pipeline.cluster import ClusterChecks, preflight

    missing = tmp_path / "unmounted" / "tensile.csv"
    with (
        distributed.Client(two_workers.address, timeout="20s") as client,
        pytest.raises(ClusterError) as caught,
    ):
        preflight(client, ClusterChecks(read=missing, write=tmp_path))
    message = str(caught.value)
    assert message.startswith(f"scheduler {two_workers.address}: no worker can run the samples: ")
    for address in sorted(two_workers.workers().values()):
        assert f"worker {address}: cannot read the campaign ({missing}: No such file" in message
    assert "\n" not in message and not list(tmp_path.glob(".preflight-*"))


@pytest.mark.slow
def test_a_worker_hashing_for_a_client_of_other_code_names_itself(two_workers, small_campaign):
    """A worker that joined after the pre-flight is checked by its first sample's task."""
    from stretchcap.errors import ClusterError
    from stretchcap.io import read_manifest
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import run_sample

    campaign, _ = read_manifest(small_campaign)
    sample = campaign.samples[0]
    args = (sample, campaign.designs[sample.design], AnalysisSettings())
    with distributed.Client(two_workers.address, timeout="20s") as client:
        future = client.submit(run_sample, *args, code="0123456789abcdef", pure=False)
        with pytest.raises(ClusterError, match=r"^worker tcp://127\.0\.0\.1:\d+: runs other"):
            future.result(timeout=60)


# ---------------------------------------------------------------------------------------------
# fault isolation (item 2)


_ATTEMPTS: dict[int, list[str]] = {}  # task → the workers that ran it (threads of one process)
_LOCK = threading.Lock()


def _read_second_time(i: int, folder: str) -> int:
    """A read that fails on the first worker to try it (task 3: on every worker)."""
    worker = distributed.get_worker().address
    with _LOCK:
        _ATTEMPTS.setdefault(i, []).append(worker)
        first = len(_ATTEMPTS[i]) == 1
    if first or i == 3:
        raise PermissionError(13, "Permission denied", os.path.join(folder, f"{i}.csv"))
    return 10 * i


def test_a_read_that_fails_on_one_worker_is_tried_on_the_other(tmp_path):
    """Each task's first attempt fails to read (on whichever worker took it): it is
    resubmitted to the other worker only; a task that fails on both is reported with both
    workers named; the client holds no future at the end."""
    import gc

    from stretchcap.pipeline.cluster import ReadFailure, run_isolated

    attempts = _ATTEMPTS
    attempts.clear()
    done: dict[int, int] = {}
    failed: dict[int, list[ReadFailure]] = {}
    with (
        distributed.LocalCluster(
            n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        run_isolated(client, _read_second_time, [(i, str(tmp_path)) for i in range(4)],
                     done.__setitem__, failed.__setitem__)  # fmt: skip
        gc.collect()
        assert not client.futures  # every future released once its result was stored
        workers = sorted(client.scheduler_info()["workers"])
    assert done == {0: 0, 1: 10, 2: 20}
    for i in range(3):
        assert len(attempts[i]) == 2 and attempts[i][0] != attempts[i][1]
    assert sorted(attempts[3]) == workers  # tried on each worker once, then given up
    assert [f.worker for f in failed[3]] == [f"worker {w}" for w in attempts[3]]
    assert {f.reason for f in failed[3]} == {f"{tmp_path / '3.csv'}: Permission denied"}


@pytest.mark.slow
def test_a_sample_no_worker_can_read_is_excluded_naming_them_and_never_cached(
    small_campaign, tmp_path, capsys
):
    """Both workers pass the pre-flight but cannot read the second sample's tensile log:
    that sample is excluded (exit 2) with each worker and the path named, the run goes on,
    and no cache entry holds the exclusion: the next run with the file readable analyses
    it."""
    from stretchcap.io import read_manifest

    campaign, _ = read_manifest(small_campaign)
    unreadable = str(Path(campaign.samples[1].tensile).resolve())
    cluster = Cluster(tmp_path / "cluster")
    cluster.root.mkdir()
    out = tmp_path / "r"
    try:
        cluster.start_scheduler()
        cluster.start_worker("a", deny=unreadable)
        cluster.start_worker("b", deny=unreadable)
        workers = cluster.wait_for({"a", "b"})
        code, err = _analyze(capsys, str(small_campaign), "--out", str(out), "--scheduler",
                             cluster.address, "--format", "json")  # fmt: skip
    finally:
        cluster.stop_all()
    assert code == 2 and "Traceback" not in err
    sid = campaign.samples[1].id
    reason = json.loads((out / "results.json").read_text())["samples"][sid]["excluded"]
    assert reason.startswith("files out of reach on every worker: worker ")
    for address in workers.values():
        assert f"worker {address}: {unreadable}: " in reason
    assert reason.count("Permission denied") == 2
    entries = {p.name for p in (out / "cache").iterdir()}
    code, err = _analyze(capsys, str(small_campaign), "--out", str(out), "--force")
    assert code == 0, err
    results = json.loads((out / "results.json").read_text())
    assert results["samples"][sid]["excluded"] is None
    assert {p.name for p in (out / "cache").iterdir()} > entries  # only now cached


@pytest.mark.slow
def test_a_worker_killed_mid_run_changes_nothing_in_the_result(tmp_path):
    """One of two workers is killed (SIGKILL) as the first sample is stored: the other
    finishes the run, and the result is the one-process result, cache entries included."""
    from stretchcap.pipeline import analyze
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(tmp_path / "lab", designs=["standard"], samples=4,
                            frame_scale=0.3, seed=1, workers=1)  # fmt: skip
    analyze(lab, tmp_path / "local", workers=1)
    cluster = Cluster(tmp_path / "cluster")
    cluster.root.mkdir()
    try:
        cluster.start_scheduler()
        cluster.start_worker("a")
        victim = cluster.start_worker("b")
        cluster.wait_for({"a", "b"})

        def kill_on_first(event) -> None:
            if event.done == 1:
                victim.kill()  # by its PID, no clean-up on its side

        analyze(lab, tmp_path / "dask", scheduler=cluster.address, progress=kill_on_first)
        assert victim.poll() is not None
    finally:
        cluster.stop_all()
    local, dask = (json.loads((tmp_path / d / "results.json").read_text())
                   for d in ("local", "dask"))  # fmt: skip
    assert dask == local
    assert _cache_files(tmp_path / "dask") == _cache_files(tmp_path / "local")


def test_wait_workers_without_a_scheduler_is_refused(tmp_path, capsys):
    # it was ignored silently: the wait is a cluster's
    from stretchcap.cli import main

    assert main(["analyze", str(tmp_path), "--wait-workers", "5"]) == 2
    err = capsys.readouterr().err
    assert err == "stretchcap: error: --wait-workers 5: needs --scheduler ADDRESS\n"


def test_the_preflights_answer_time_grows_with_the_workers_and_the_wait():
    """A fixed 15 s once ran out under load while workers were still importing stretchcap:
    the answer time is the paper module's floor, or ``--wait-workers`` where longer, plus a
    share per worker."""
    from stretchcap import paper
    from stretchcap.pipeline.cluster import answer_time

    floor, each = paper.PREFLIGHT_ANSWER_S, paper.PREFLIGHT_ANSWER_PER_WORKER_S
    assert answer_time(1) == floor + each
    assert answer_time(128) == floor + 128 * each > answer_time(2)
    assert answer_time(2, wait_workers=120.0) == 120.0 + 2 * each
    assert answer_time(2, wait_workers=1.0) == answer_time(2)


def test_workers_that_do_not_answer_in_time_are_named_with_what_was_waited_for():
    """No answer to the pre-flight within its time: one line naming each worker, what it was
    asked and how long it was waited for (a fake client whose call times out)."""
    from stretchcap import paper
    from stretchcap.errors import ClusterError
    from stretchcap.pipeline.cluster import preflight

    asked = {}

    class Silent:
        scheduler = type("S", (), {"address": "tcp://127.0.0.1:1"})()

        def scheduler_info(self, n_workers=-1):
            return {"workers": {"tcp://127.0.0.1:2": {}, "tcp://127.0.0.1:3": {}}}

        def _run(self, *args, **kwargs):
            pass

        def sync(self, func, *args, callback_timeout=None, **kwargs):
            asked["timeout"] = callback_timeout
            raise TimeoutError

    with pytest.raises(ClusterError) as err:
        preflight(Silent())
    waited = paper.PREFLIGHT_ANSWER_S + 2 * paper.PREFLIGHT_ANSWER_PER_WORKER_S
    assert asked["timeout"] == waited
    message = str(err.value)
    assert "\n" not in message and message.count(f"no answer within {waited:g} s") == 2
    assert "worker tcp://127.0.0.1:2" in message and "worker tcp://127.0.0.1:3" in message
    assert "fingerprint of its stretchcap code and the file checks" in message
    assert "--wait-workers" in message
