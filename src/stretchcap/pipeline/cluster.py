"""The Dask cluster a run goes to: connected with bounded waits, and checked before any
sample runs (pre-flight).

:func:`cluster_client` connects to a scheduler's address (or takes a connected
``distributed.Client``) and checks, in this order, each with its own bound:

1. the address answers as a Dask scheduler: a plain TCP connection must receive Dask's
   handshake within :data:`PROBE_TIMEOUT` before ``distributed`` reads from it (another
   service on the port, a dashboard's HTTP server say, would otherwise be read as a frame
   of 3.5e18 bytes, or waited on for ever);
2. it has at least one worker, waiting at most ``wait_workers`` seconds for the first;
3. every worker runs this process's stretchcap code: the same
   :func:`~stretchcap._hashing.code_sha256` (SHA-256 of the installed
   ``stretchcap/**/*.py``), computed on the worker (``Client.run``), whatever its version
   string says;
4. every worker can read the campaign and write the output, tried on one file each.

A worker whose code differs, or no worker passing, is a :class:`~stretchcap.errors.ClusterError`
(one line naming the worker and what it lacks). A worker that fails file access is left
out, with a note: the run's tasks are restricted to the workers that passed
(``workers=[...]``, ``allow_other_workers=False``) by :class:`CheckedClient`.

During the run, :func:`run_isolated` keeps one unhealthy node from excluding a sample or
aborting the run: a task whose file cannot be read on a worker (:func:`on_worker` returns
a :class:`ReadFailure` naming the worker and the path) is resubmitted to the workers it
has not failed on (``workers=[...]``, ``allow_other_workers=False``: Dask's own
``retries`` may rerun it on the same worker); only when every worker failed is the sample
excluded (:func:`unread_sample`), and such an exclusion is never cached. Each future is
released as soon as its result is stored.

``distributed`` (the ``dask`` extra) is imported where it is used.
"""

from __future__ import annotations

import os
import socket
import struct
import time
import uuid
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from stretchcap import paper
from stretchcap._hashing import code_sha256
from stretchcap.errors import ClusterError, InputReadError, StretchcapError
from stretchcap.pipeline.results import SampleResult

if TYPE_CHECKING:
    from stretchcap.io.manifest import Sample

__all__ = [
    "CONNECT_TIMEOUT",
    "PROBE_TIMEOUT",
    "answer_time",
    "CheckedClient",
    "ClusterChecks",
    "ReadFailure",
    "check_code",
    "on_worker",
    "read_failure_reason",
    "run_isolated",
    "unread_sample",
    "cluster_client",
    "connect",
    "preflight",
    "probe_scheduler",
    "worker_access",
    "worker_report",
]

PROBE_TIMEOUT = 5.0
"""Seconds for the scheduler's Dask handshake on a plain TCP connection [s]."""

CONNECT_TIMEOUT = 10.0
"""Seconds for ``distributed.Client`` to connect to the scheduler [s]."""


def answer_time(workers: int, wait_workers: float = 0.0) -> float:
    """Seconds the workers get to answer the pre-flight's checks (fingerprint and file
    access, one call on all of them) [s]: :data:`~stretchcap.paper.PREFLIGHT_ANSWER_S`, or
    ``wait_workers`` where longer (a worker that has just joined is still importing), plus
    :data:`~stretchcap.paper.PREFLIGHT_ANSWER_PER_WORKER_S` per worker (ours; a fixed 15 s
    once ran out under load while the workers were still importing stretchcap)."""
    base = max(paper.PREFLIGHT_ANSWER_S, wait_workers)
    return base + paper.PREFLIGHT_ANSWER_PER_WORKER_S * workers


_MAX_HANDSHAKE = 1 << 16  # bytes: a Dask handshake is a small msgpack mapping
_HANDSHAKE_KEY = b"pickle-protocol"  # a key of every Dask comm handshake


@dataclass(frozen=True)
class ClusterChecks:
    """What the pre-flight tries on each worker.

    Parameters
    ----------
    read : path, optional
        One input file of the campaign, read (one byte) by each worker.
    write : path, optional
        A folder of the output (the run's staging folder), in which each worker creates and
        removes a file of its own.
    wait_workers : float
        Seconds to wait for a first worker when the scheduler has none [s].
    """

    read: Path | None = None
    write: Path | None = None
    wait_workers: float = 0.0


class CheckedClient:
    """A connected ``distributed.Client`` after pre-flight: its tasks (``submit``, ``map``,
    ``get_executor``) go only to the workers that passed when some were left out; every
    other attribute is the client's.

    Parameters
    ----------
    client : distributed.Client
    workers : list of str
        The addresses of the workers that passed.
    notes : list of str
        One note per worker left out, naming it and what it lacks.
    restrict : bool
        Restrict the tasks to ``workers`` (when some were left out; otherwise a worker that
        joins later may take tasks too).
    """

    def __init__(self, client: Any, workers: list[str], notes: list[str], restrict: bool) -> None:
        self.client = client
        self.workers = list(workers)
        self.notes = list(notes)
        self.restrict = restrict

    def _where(self, kwargs: dict[str, Any]) -> dict[str, Any]:
        if self.restrict and kwargs.get("workers") is None:
            kwargs = {**kwargs, "workers": list(self.workers), "allow_other_workers": False}
        return kwargs

    def submit(self, func: Any, *args: Any, **kwargs: Any) -> Any:
        """``Client.submit`` on the workers that passed."""
        return self.client.submit(func, *args, **self._where(kwargs))

    def map(self, func: Any, *iterables: Any, **kwargs: Any) -> Any:
        """``Client.map`` on the workers that passed."""
        return self.client.map(func, *iterables, **self._where(kwargs))

    def get_executor(self, **kwargs: Any) -> Any:
        """``Client.get_executor`` whose tasks go to the workers that passed."""
        return self.client.get_executor(**self._where(kwargs))

    def __getattr__(self, name: str) -> Any:
        return getattr(self.client, name)


@contextmanager
def cluster_client(scheduler: Any, checks: ClusterChecks | None = None) -> Iterator[Any]:
    """A :class:`CheckedClient` of ``scheduler`` for the block, after :func:`preflight`.

    ``scheduler`` is an address (connected here by :func:`connect`, and closed at the end),
    a connected ``distributed.Client`` (checked, and left open) or a :class:`CheckedClient`
    (used as it is).

    Raises
    ------
    ClusterError
        The scheduler or its workers cannot run the samples (:func:`preflight`).
    """
    if isinstance(scheduler, CheckedClient):
        yield scheduler
        return
    checks = checks or ClusterChecks()
    if not isinstance(scheduler, str):
        yield preflight(scheduler, checks)
        return
    client = connect(scheduler)
    with client:
        yield preflight(client, checks)


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise StretchcapError(
            "scheduler: needs the dask extra: pip install 'stretchcap[dask]'"
        ) from None
    return distributed


def connect(address: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, or a clear error, within
    :data:`PROBE_TIMEOUT` + :data:`CONNECT_TIMEOUT` seconds.

    Raises
    ------
    ClusterError
        Nothing listens at ``address``, something that is not a Dask scheduler does
        (:func:`probe_scheduler`), or the connection does not complete in time.
    """
    distributed = _distributed()
    probe_scheduler(address)
    try:
        return distributed.Client(address, timeout=f"{CONNECT_TIMEOUT}s")
    except (OSError, TimeoutError, ValueError) as exc:  # ValueError: a malformed address
        raise ClusterError(f"scheduler {address!r}: cannot connect ({exc})") from None


def probe_scheduler(address: str, timeout: float | None = None) -> None:
    """Refuse an address that does not answer as a Dask scheduler, within ``timeout`` [s]
    (default :data:`PROBE_TIMEOUT`).

    A Dask server writes its handshake first, the moment a connection is accepted: an
    8-byte length, then a small msgpack mapping. Anything else, silence included, is
    refused before ``distributed`` reads from the port. Addresses of other protocols than
    ``tcp://`` (``tls://``, ``ucx://``) are left to ``distributed``.

    Raises
    ------
    ClusterError
        A malformed address, a refused connection, or a reply that is not Dask's.
    """
    from distributed.comm.addressing import parse_address, parse_host_port

    where = f"scheduler {address!r}"
    timeout = PROBE_TIMEOUT if timeout is None else timeout
    try:
        scheme, loc = parse_address(address)
        if scheme != "tcp":
            return
        host, port = parse_host_port(loc)
    except ValueError as exc:
        raise ClusterError(f"{where}: cannot connect ({exc})") from None
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as sock:
            head = _receive(sock, 8, deadline)
            if len(head) < 8:
                raise ClusterError(
                    f"{where}: does not answer as a Dask scheduler "
                    + (
                        f"(no handshake within {timeout:g} s: another service on the port, "
                        "such as the dashboard's web server?)"
                        if not head
                        else f"(it sent {head!r} and closed the connection)"
                    )
                )
            (size,) = struct.unpack("<Q", head)
            body = _receive(sock, size, deadline) if size <= _MAX_HANDSHAKE else b""
    except OSError as exc:
        raise ClusterError(f"{where}: cannot connect ({exc.strerror or exc})") from None
    if _HANDSHAKE_KEY not in body:
        raise ClusterError(
            f"{where}: does not answer as a Dask scheduler (its first bytes {head!r} are "
            "no Dask handshake: another service on the port?)"
        )


def _receive(sock: socket.socket, n: int, deadline: float) -> bytes:
    """Up to ``n`` bytes from ``sock`` before ``deadline`` (fewer when it closes or the
    time is up)."""
    data = b""
    while len(data) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        sock.settimeout(left)
        try:
            block = sock.recv(n - len(data))
        except TimeoutError:
            break
        if not block:
            break
        data += block
    return data


def preflight(client: Any, checks: ClusterChecks | None = None) -> CheckedClient:
    """Check a connected cluster before any sample runs (the module's steps 2–4).

    Parameters
    ----------
    client : distributed.Client
    checks : ClusterChecks, optional
        The files to try and how long to wait for a first worker.

    Returns
    -------
    CheckedClient
        ``client``, its tasks restricted to the workers that passed when any was left out.

    Raises
    ------
    ClusterError
        No worker (after ``wait_workers``), a worker running other stretchcap code, or no
        worker that passes the file checks.
    """
    checks = checks or ClusterChecks()
    if not checks.wait_workers >= 0:
        raise StretchcapError(f"wait_workers = {checks.wait_workers}: must be at least 0")
    where = f"scheduler {_address(client)}"
    workers = _workers(client, checks.wait_workers, where)
    mine = code_sha256()
    read = None if checks.read is None else str(checks.read)
    write = None if checks.write is None else str(checks.write)
    lacks: dict[str, str] = {}
    timeout = answer_time(len(workers), checks.wait_workers)
    for addr, got in _on_workers(client, workers, timeout, worker_report, read, write).items():
        if isinstance(got, TimeoutError):  # an unhealthy worker, not other code
            lacks[addr] = f"did not answer the pre-flight ({got})"
            continue
        if isinstance(got, BaseException):
            raise ClusterError(
                f"worker {addr}: cannot run stretchcap ({type(got).__name__}: {got}); "
                "install this stretchcap on every worker"
            )
        theirs, lack = got
        if theirs != mine:
            raise ClusterError(
                f"worker {addr}: runs other stretchcap code (code fingerprint "
                f"{theirs[:12]}…, this process {mine[:12]}…): install the same "
                "stretchcap on every worker"
            )
        if lack:
            lacks[addr] = lack
    passed = [a for a in workers if a not in lacks]
    if not passed:
        told = "; ".join(f"worker {a}: {lacks[a]}" for a in workers)
        raise ClusterError(f"{where}: no worker can run the samples: {told}")
    notes = [f"worker {a} left out of the run: {lacks[a]}" for a in workers if a in lacks]
    return CheckedClient(client, passed, notes, restrict=bool(lacks))


def _address(client: Any) -> str:
    try:
        return str(client.scheduler.address)
    except AttributeError:
        return "?"


def _workers(client: Any, wait: float, where: str) -> list[str]:
    """The scheduler's workers' addresses, waiting up to ``wait`` seconds for a first."""
    workers = sorted(client.scheduler_info(n_workers=-1)["workers"])
    if not workers and wait > 0:
        try:
            client.wait_for_workers(1, timeout=wait)
        except TimeoutError:
            pass
        workers = sorted(client.scheduler_info(n_workers=-1)["workers"])
    if not workers:
        raise ClusterError(
            f"{where}: has no workers (waited {wait:g} s; --wait-workers S waits longer)"
        )
    return workers


def _on_workers(
    client: Any, workers: list[str], timeout: float, func: Any, *args: Any
) -> dict[str, Any]:
    """``func(*args)`` on each of ``workers`` outside the task graph (``Client.run``), at
    most ``timeout`` seconds (:func:`answer_time`): address → its value, or the exception it
    raised (a worker that did not answer in time: a TimeoutError saying what it was asked
    and how long it was waited for)."""
    try:  # Client.run itself, with a bound: its keyword arguments all go to ``func``
        got = client.sync(
            client._run,
            func,
            *args,
            workers=workers,
            on_error="return",
            callback_timeout=timeout,
        )
    except TimeoutError:
        late = TimeoutError(
            f"no answer within {timeout:g} s to the fingerprint of its stretchcap code and "
            f"the file checks ({len(workers)} workers asked at once; a worker still importing "
            "stretchcap? --wait-workers S waits at least S)"
        )
        return dict.fromkeys(workers, late)
    return {a: got.get(a, TimeoutError("no answer")) for a in workers}


def check_code(expected: str) -> None:
    """Refuse to go on in a process (a worker) whose stretchcap code is not ``expected``
    (the client's :func:`~stretchcap._hashing.code_sha256`): a worker that joined after
    the pre-flight is checked by the first task it runs.

    Raises
    ------
    ClusterError
        This process runs other stretchcap code; the message names the worker.
    """
    mine = code_sha256()
    if mine != expected:
        raise ClusterError(
            f"{_this_worker()}: runs other stretchcap code (code fingerprint {mine[:12]}…, "
            f"the client's {expected[:12]}…): install the same stretchcap on every worker"
        )


def _this_worker() -> str:
    try:
        from distributed import get_worker

        return f"worker {get_worker().address}"
    except (ImportError, ValueError):  # ValueError: not in a Dask worker
        return f"process {os.getpid()}"


def worker_report(read: str | None, write: str | None) -> tuple[str, str]:
    """What the pre-flight asks each worker: its :func:`~stretchcap._hashing.code_sha256`
    and what it lacks (:func:`worker_access`)."""
    return code_sha256(), worker_access(read, write)


def worker_access(read: str | None, write: str | None) -> str:
    """What this process (a worker) lacks to run a sample: "" when it can read one byte of
    the file ``read`` and create, write and remove a file of its own in the folder
    ``write``; otherwise what failed, with the path and the reason."""
    lacks = []
    if read is not None:
        try:
            with open(read, "rb") as fh:
                fh.read(1)
        except OSError as exc:
            lacks.append(f"cannot read the campaign ({read}: {exc.strerror or exc})")
    if write is not None:
        probe = Path(write) / f".preflight-{os.getpid()}-{uuid.uuid4().hex}"
        try:
            fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            try:
                os.write(fd, b"stretchcap pre-flight\n")
            finally:
                os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            lacks.append(f"cannot write the output ({write}: {exc.strerror or exc})")
    return "; ".join(lacks)


# ---------------------------------------------------------------------------------------------
# fault isolation during the run


@dataclass(frozen=True)
class ReadFailure:
    """A task that could not read its sample's files on one worker.

    Parameters
    ----------
    worker : str
        The worker (``worker tcp://…``; ``process PID`` outside a cluster).
    reason : str
        The path and why it could not be read (:func:`read_failure_reason`).
    """

    worker: str
    reason: str


def read_failure_reason(exc: BaseException) -> str:
    """The path and the reason of a failed read: an
    :class:`~stretchcap.errors.InputReadError`'s message, or ``PATH: strerror`` of an
    ``OSError``."""
    if isinstance(exc, OSError) and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return str(exc)


def on_worker(func: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``func(*args, **kwargs)`` on a worker; a file it cannot read, or write
    (:class:`~stretchcap.errors.InputReadError`, ``OSError``), comes back as a
    :class:`ReadFailure` naming this worker, so that the client can try another."""
    try:
        return func(*args, **kwargs)
    except (InputReadError, OSError) as exc:
        return ReadFailure(_this_worker(), read_failure_reason(exc))


def unread_sample(sample: Sample, failures: Sequence[ReadFailure]) -> SampleResult:
    """The sample excluded because no worker could reach its files, each worker and path
    named (never cached: the next run tries it again)."""
    tried = "; ".join(f"{f.worker}: {f.reason}" for f in failures)
    return SampleResult(
        sample.id, sample.design, sample.view, error=f"files out of reach on every worker: {tried}"
    )


def run_isolated(
    client: Any,
    func: Callable[..., Any],
    tasks: Sequence[tuple[Any, ...]],
    done: Callable[[int, Any], None],
    failed: Callable[[int, list[ReadFailure]], None],
    order: Iterable[int] | None = None,
    stop: Callable[[Any, list[Any]], None] | None = None,
    **kwargs: Any,
) -> None:
    """Each ``func(*tasks[i], **kwargs)`` as one task on the cluster, in ``order``.

    ``done(i, value)`` is called with each result as it completes, after which its future
    is released (the client holds no finished result). A task that returns a
    :class:`ReadFailure` (:func:`on_worker`) is resubmitted to the workers it has not yet
    failed on; when none is left, ``failed(i, failures)``. Any other exception ends the
    loop: ``stop(client, outstanding futures)`` is called, and the exception raised.
    """
    from distributed import as_completed

    failures: dict[int, list[ReadFailure]] = {}
    index: dict[Any, int] = {}
    outstanding: dict[Any, Any] = {}

    def submit(i: int, workers: list[str] | None = None) -> Any:
        where = {} if workers is None else {"workers": workers, "allow_other_workers": False}
        name = getattr(func, "__name__", "task")
        future = client.submit(on_worker, func, *tasks[i], key=f"{name}-{uuid.uuid4().hex}",
                               pure=False, **where, **kwargs)  # fmt: skip
        index[future.key] = i
        outstanding[future.key] = future
        return future

    pending = as_completed([submit(i) for i in (range(len(tasks)) if order is None else order)])
    try:
        for future in pending:
            i = index.pop(future.key)
            value = future.result()
            del outstanding[future.key]
            future.release()
            if not isinstance(value, ReadFailure):
                done(i, value)
                continue
            failures.setdefault(i, []).append(value)
            tried = {f.worker for f in failures[i]}
            others = [w for w in _candidates(client) if f"worker {w}" not in tried]
            if others:
                pending.add(submit(i, others))
            else:
                failed(i, failures.pop(i))
    except BaseException:
        if stop is not None:
            stop(client, list(outstanding.values()))
        raise


def _candidates(client: Any) -> list[str]:
    """The workers a task may be resubmitted to: those the scheduler knows now (and, after
    a pre-flight that left some out, only those that passed)."""
    known = sorted(client.scheduler_info(n_workers=-1)["workers"])
    if getattr(client, "restrict", False):
        return [w for w in known if w in client.workers]
    return known
