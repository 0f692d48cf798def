"""Worker processes: started early, shared with the caller, ended at once.

- :func:`start_workers` starts fresh interpreters (the ``spawn`` method: safe whatever
  threads this process already runs, and the same on every platform) that import what
  their work needs while the caller goes on with its own imports; nothing waits for them.
- :func:`map_shared` runs a function over items in order, in the pool's processes *and* in
  this one: this process takes the next item whenever the pool holds enough, so ``n``
  workers are this process and ``n - 1`` others, and the others' start-up costs no wall
  time.
- :func:`terminate` ends a pool's processes now (the work is done, an interrupt, a worker
  that died), leaving no orphan; :func:`worker_signals` is the workers' signal set-up.
- :func:`process_pool` is the one way a pool is made (``start_workers``, ``analyze``'s
  pool, ``simulate``'s): an explicit start method (Python 3.14 changes the default), and
  in every worker :func:`worker_signals` and the parent watch of :func:`_end_with_parent`
  (a thread on the parent's sentinel and, on Linux, the parent-death signal), so that no
  worker outlives its parent however the parent ends (SIGKILL included); and its warnings
  printed as the command line prints the main process's (:func:`_route_warnings`).

Light on purpose: the standard library only, so that a command can start its workers before
it imports NumPy, OpenCV or SciPy itself.
"""

from __future__ import annotations

import importlib
import signal
import sys
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from contextlib import contextmanager
from typing import Any, TypeVar

from stretchcap.errors import StretchcapError

__all__ = [
    "FORK_OR_SPAWN",
    "VERBOSE",
    "map_shared",
    "process_pool",
    "signals_deferred",
    "spawning",
    "start_workers",
    "terminate",
    "worker_signals",
]

T = TypeVar("T")
R = TypeVar("R")

STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}
"""The signals that stop a run: a worker leaves them to its parent."""


def worker_signals() -> None:
    """In a worker: ignore SIGINT (a Ctrl-C reaches the whole process group; the parent
    decides and terminates the workers), let SIGTERM end the process, then take the signals
    a forking parent held back while it started the worker (the analysis pool's forks,
    :func:`signals_deferred`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


@contextmanager
def signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM held back within the block and delivered at its end (where the
    platform allows it): around process forks, :func:`terminate`, and the final swap of an
    output folder."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _die_with_parent(parent_pid: int) -> None:
    """On Linux: the kernel sends this process SIGKILL when its parent ends
    (``prctl(PR_SET_PDEATHSIG)``, through ctypes); then, since the parent may have ended
    before the call, a check that ``getppid()`` is still the parent, else exit now.

    The signal fires when the parent's *thread* that forked this process ends: pools are
    started from the thread that runs the command (the main thread), which lives as long as
    the parent. Elsewhere (no prctl) nothing: the sentinel thread still watches."""
    import os
    import sys

    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no libc or no prctl in it
        pass
    if os.getppid() != parent_pid:  # the parent ended before the watch was in place
        os._exit(1)


def _end_with_parent() -> None:
    """End this worker when its parent ends, however it ended (killed with SIGKILL, say):
    the parent-death signal on Linux (:func:`_die_with_parent`) and, everywhere, a thread
    that waits on the parent's sentinel. Without them a worker would wait for work forever
    (and hold the dead command's stderr open)."""
    import multiprocessing
    import os
    import threading
    from multiprocessing.connection import wait as wait_for

    parent = multiprocessing.parent_process()
    if parent is None or parent.sentinel is None:
        return
    if parent.pid is not None:
        _die_with_parent(parent.pid)
    sentinel = parent.sentinel

    def watch() -> None:
        wait_for([sentinel])
        os._exit(1)

    threading.Thread(target=watch, name="stretchcap-parent-watch", daemon=True).start()


VERBOSE = {"on": False}
"""Whether this run was given ``--verbose`` (the command line's flag, kept here so that a
pool passes it on to its workers): the warnings of the libraries underneath are printed,
by the main process and by every worker. A pool's workers keep the value it had when the
pool was made."""


def _route_warnings(library_shown: bool) -> None:
    """In a worker: a warning printed as the command line prints it in the main process
    (``stretchcap.cli.main``), each text once a worker: a note of ours (a
    StretchcapWarning) as ``stretchcap: note: …``, a library's (NumPy's RuntimeWarning)
    only with ``library_shown``, as ``python warning: CATEGORY: … (FILE:LINE)``; never in
    Python's own two-line format. Every warning reaches the hook, as in the main process
    (a forked worker's filters are its parent's; a spawned one's Python's defaults, which
    hide a deprecation); the filters a worker's code sets within its own blocks hold."""
    import warnings

    from stretchcap.errors import StretchcapWarning

    seen: set[str] = set()

    def show(message: Any, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:  # fmt: skip
        text = " ".join(str(message).split())
        ours = issubclass(category, StretchcapWarning)
        out = (f"stretchcap: note: {text}" if ours
               else f"python warning: {category.__name__}: {text} ({filename}:{lineno})")  # fmt: skip
        if out in seen or not (ours or library_shown):
            return
        seen.add(out)
        print(out, file=sys.stderr, flush=True)

    warnings.simplefilter("always")
    warnings.showwarning = show


def _prepare(initializer: str, library_warnings: bool = False) -> None:
    """A started worker's set-up: :func:`worker_signals`, a watch on its parent, the
    parent's :data:`VERBOSE` and its warnings routed as the main process routes them
    (:func:`_route_warnings`), then
    ``module:function`` (imported here, in the worker, never in the parent) called, or a
    module only imported."""
    worker_signals()
    _end_with_parent()
    VERBOSE["on"] = library_warnings  # a spawned worker's modules start afresh
    _route_warnings(library_warnings)
    module, _, function = initializer.partition(":")
    if module:
        loaded = importlib.import_module(module)
        if function:
            getattr(loaded, function)()


FORK_OR_SPAWN = "fork" if sys.platform.startswith("linux") else "spawn"
"""The start method of pools whose caller may be any script (``analyze``, ``simulate``):
``fork`` on Linux (no re-import of the caller's main module, a start in milliseconds; the
pool forks from the calling thread before its own threads start), ``spawn`` elsewhere (as
macOS and Windows do by default). Named here, not left to Python's default, which is
``forkserver`` on Linux from Python 3.14."""


def process_pool(n: int, initializer: str = "", method: str = "spawn") -> Any:
    """A ``ProcessPoolExecutor`` of ``n`` processes started with ``method``, whose workers
    run :func:`_prepare` (their signals, the parent watch, then ``initializer``).

    Every pool of stretchcap is made here. Start it from the thread that will outlive it
    (the command's): on Linux the workers' parent-death signal fires when that thread ends.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if n < 1:
        raise StretchcapError(f"process_pool: n = {n}: must be at least 1")
    return ProcessPoolExecutor(
        max_workers=n,
        mp_context=multiprocessing.get_context(method),
        initializer=_prepare,
        initargs=(initializer, VERBOSE["on"]),
    )


def _ready() -> None:
    """A task that does nothing: submitting it makes the pool start a process."""


@contextmanager
def spawning() -> Iterator[None]:
    """Around starting fresh interpreters from the main thread: SIGINT ignored, so that a
    new interpreter (which keeps an ignored signal through ``exec``) ignores a Ctrl-C from
    its first instruction instead of printing a traceback while it imports; and held back
    here meanwhile (blocked: a Ctrl-C then is delivered, not lost, once the handler is
    back). Elsewhere (another thread) nothing changes."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    blocked = hasattr(signal, "pthread_sigmask")
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if blocked else None
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        if old_mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)


def start_workers(n: int, initializer: str = "") -> Executor:
    """A pool of ``n`` fresh worker processes, started now, which run ``initializer``
    (``"package.module:function"``, or a module to import) as they start.

    Returns at once: the processes import while the caller works (a task submitted before
    they are ready waits for them). End the pool with :func:`terminate` (or ``shutdown``);
    a worker also ends when this process does, however it ends.

    A fresh interpreter imports the caller's main module again (Python's ``spawn``), so a
    script that starts workers must keep its own work under
    ``if __name__ == "__main__":``.
    """
    if n < 1:
        raise StretchcapError(f"start_workers: n = {n}: must be at least 1")
    pool = process_pool(n, initializer, "spawn")
    try:
        with spawning():
            for _ in range(n):  # a spawning pool starts one process per task it cannot place
                pool.submit(_ready)
    except BaseException:  # a Ctrl-C held back while spawning arrives as the block ends
        terminate(pool)
        raise
    return pool


def terminate(pool: Any) -> None:
    """End a process pool now: its queued tasks cancelled, its processes terminated (killed
    after 5 s) and waited for, and then its manager thread.

    - A worker terminated while it sent a result leaves part of a message in the results'
      pipe, and the manager thread would wait for the rest for ever (this process holds the
      pipe's writing end too), and the interpreter's exit with it: once the workers are
      gone, this process closes its writing end, so that the thread reads the end of the
      pipe and stops.
      (A process forked while this pool ran holds a copy of that end too; no command forks
      while a spawned pool runs.)
    - Waiting for the manager thread matters at exit: until it has closed its wake-up pipe,
      the interpreter's exit hook for process pools may write to the pipe as the thread
      closes it, and print a traceback (``OSError: [Errno 9] Bad file descriptor``) after
      the command's own last line.

    A second Ctrl-C or SIGTERM meanwhile waits for the end (:func:`signals_deferred`): cut
    short, the steps above would be skipped, and a second call could not do them (the
    pool forgets its processes and queues as it shuts down).
    """
    with signals_deferred():
        _terminate(pool)


def _terminate(pool: Any) -> None:
    processes = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)  # shutdown() forgets them
    results = getattr(pool, "_result_queue", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout=5)
        if p.is_alive():
            p.kill()
            p.join(timeout=5)
    if results is not None:
        results._writer.close()
    if manager is not None:
        manager.join(timeout=5)


def map_shared(
    func: Callable[[T], R], items: Iterable[T], pool: Executor, workers: int, ahead: int = 4
) -> Iterator[R]:
    """``func`` over ``items``, in their order, run by the ``workers`` processes of ``pool``
    and by this process.

    The pool holds at most ``ahead`` items a worker (running or queued, so that none waits
    for this process to hand it the next) and, near the end, no more than its share of what
    is left, so that its workers and this process finish together; this process runs the
    next item itself whenever the pool holds enough. Results wait here until all before
    them are done (they are kept, so keep them small). An exception of ``func``, in either
    place, is raised here; a pool whose process died raises StretchcapError.
    """
    from concurrent.futures.process import BrokenProcessPool

    todo = list(items)
    done: dict[int, R] = {}
    pending: dict[Future[R], int] = {}
    taken = given = 0  # items started (here or in the pool); results yielded
    try:
        while given < len(todo):
            left = len(todo) - taken + len(pending)
            share = min(ahead * workers, -(-left * workers // (workers + 1)))
            while taken < len(todo) and len(pending) < share:
                pending[pool.submit(func, todo[taken])] = taken
                taken += 1
            for future in [f for f in pending if f.done()]:
                done[pending.pop(future)] = future.result()
            while given in done:
                yield done.pop(given)
                given += 1
            if taken < len(todo):
                done[taken] = func(todo[taken])
                taken += 1
            elif pending and given not in done:
                wait(pending, return_when=FIRST_COMPLETED)
    except BrokenProcessPool as exc:
        raise StretchcapError(
            f"a worker process ended unexpectedly ({exc}); if it said a new process was "
            "started before the current one finished its bootstrapping phase, put the "
            'calling script\'s code under `if __name__ == "__main__":`'
        ) from None
    finally:
        for future in pending:
            future.cancel()
