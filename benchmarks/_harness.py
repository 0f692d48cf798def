"""What every benchmark shares: the table of ratios, skips with a reason, tree memory.

A benchmark calls :func:`record` for each figure it measures (a ratio against a baseline
timed in the same run, and its goal); :func:`skip` ends it (or a part of it, through
:func:`optional`) with the reason printed and listed; :class:`TreeMemory` samples the resident
memory of a process *and all its children* (psutil), so pools and workers count.
``benchmarks/run.py`` prints the table at the end.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any


@dataclass(frozen=True)
class Figure:
    """One measured ratio and its goal (``better``: ``"lower"`` means ratio ≤ goal passes)."""

    name: str
    ratio: float
    goal: float | None
    better: str = "lower"

    @property
    def passed(self) -> bool | None:
        if self.goal is None:
            return None
        return self.ratio <= self.goal if self.better == "lower" else self.ratio >= self.goal


FIGURES: list[Figure] = []
SKIPS: list[tuple[str, str]] = []


class Skipped(Exception):
    """A benchmark (or a part of it) cannot run here; the message says why."""


def record(name: str, ratio: float, goal: float | None = None, better: str = "lower") -> float:
    """Keep one figure for the final table (and return the ratio)."""
    FIGURES.append(Figure(name, float(ratio), goal, better))
    return ratio


def skip(part: str, reason: str) -> None:
    """Note that ``part`` did not run, and why (printed now and in the final table)."""
    SKIPS.append((part, reason))
    print(f"   skipped {part}: {reason}", flush=True)


def optional(module: str, part: str) -> ModuleType | None:
    """Import an optional dependency, or note the skip of ``part`` and return None."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        skip(part, f"{module} not installed ({exc})")
        return None


def _tree_rss(proc: Any) -> int:
    """Resident bytes of ``proc`` and every descendant (processes that vanish count 0)."""
    import psutil

    total = 0
    try:
        members = [proc, *proc.children(recursive=True)]
    except psutil.Error:
        return 0
    for p in members:
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total


class TreeMemory:
    """Peak resident memory [MB] of a process tree, sampled every ``interval`` [s].

    ``with TreeMemory() as mem: ...`` watches this process and its children;
    ``TreeMemory(pid)`` another process (a subprocess) and its children. ``mem.peak_mb``
    is the largest sum over the tree seen, ``mem.baseline_mb`` the first sample.
    """

    def __init__(self, pid: int | None = None, interval: float = 0.02) -> None:
        self.pid = os.getpid() if pid is None else pid
        self.interval = interval
        self.peak_mb = 0.0
        self.baseline_mb = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _run(self) -> None:
        import psutil

        try:
            proc = psutil.Process(self.pid)
        except psutil.Error:
            return
        first = True
        while True:
            mb = _tree_rss(proc) / 2**20
            if first:
                self.baseline_mb, first = mb, False
            self.peak_mb = max(self.peak_mb, mb)
            if self._stop.wait(self.interval):
                return

    def __enter__(self) -> TreeMemory:
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()


def run_process(
    args: Sequence[str], env: dict[str, str] | None = None, memory: bool = True
) -> tuple[float, float]:
    """Wall time [s] of a command and the peak memory [MB] of its process tree (psutil;
    NaN with ``memory=False``: a speed figure, which the sampling thread's own CPU time,
    taken from a 2-core machine's second core, would distort)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(list(args), env=env, stdout=subprocess.DEVNULL)
    if memory:
        with TreeMemory(proc.pid) as mem:
            code = proc.wait()
        peak = mem.peak_mb
    else:
        code, peak = proc.wait(), float("nan")
    wall = time.perf_counter() - t0
    if code != 0:
        raise RuntimeError(f"{' '.join(args[:3])} … failed with exit code {code}")
    return wall, peak


def bytecode_env(folder: str | os.PathLike) -> dict[str, str]:
    """This environment, with bytecode written (to ``folder``) and read back: a command run
    as a process starts as an installed package does (pip compiles the modules at install),
    not by compiling stretchcap's modules on every start where the environment forbids
    bytecode (``PYTHONDONTWRITEBYTECODE``). The first run of a command writes it."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = os.fspath(folder)
    return env


def python(*args: str) -> list[str]:
    """A command line running this interpreter."""
    return [sys.executable, *args]


def table() -> str:
    """The final table: one line per figure, then the skips."""
    lines = [f"{'benchmark figure':58} {'ratio':>9} {'goal':>9}  result"]
    for f in FIGURES:
        goal = "" if f.goal is None else ("≤ " if f.better == "lower" else "≥ ") + f"{f.goal:g}"
        verdict = {True: "pass", False: "FAIL", None: "-"}[f.passed]
        lines.append(f"{f.name[:58]:58} {f.ratio:9.3g} {goal:>9}  {verdict}")
    for part, reason in SKIPS:
        lines.append(f"{part[:58]:58} {'':>9} {'':>9}  skipped: {reason}")
    return "\n".join(lines)
