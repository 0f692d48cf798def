"""SIGINT and SIGTERM as an exception, so that a command stops cleanly.

Inside :func:`interruptible` both signals raise :class:`Interrupted` in the main thread: the
pipeline's process pool terminates its workers as the exception passes
(:func:`stretchcap.pipeline.runner.run_samples`), the atomic folder writer removes its
temporary folder (:func:`stretchcap.pipeline.outputs.atomic_folder`), and
:func:`stretchcap.cli.main` prints one line and returns 130 (SIGINT) or 143 (SIGTERM).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["Interrupted", "interruptible"]


class Interrupted(BaseException):  # noqa: N818 - a signal, not an error of the input
    """A SIGINT or SIGTERM received while a command ran (a BaseException, like
    KeyboardInterrupt, so that no ``except Exception`` swallows it)."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def signal_name(self) -> str:
        """``SIGINT`` or ``SIGTERM``."""
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        """128 + the signal's number: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum


_IMPORT_MACHINERY = "<frozen importlib._bootstrap>"


def _raise(signum: int, frame: FrameType | None) -> None:
    """Raise :class:`Interrupted`, unless the signal came inside the import machinery's own
    code: an exception raised there can land in a callback of a module lock, where Python
    only prints it ("Exception ignored in …", with a traceback) and the command goes on.
    There the signal is delivered again (``_thread.interrupt_main``), so that it raises
    once this process runs code of its own again."""
    if frame is not None and frame.f_code.co_filename == _IMPORT_MACHINERY:
        import _thread

        _thread.interrupt_main(signal.Signals(signum))
        return
    raise Interrupted(signum)


@contextmanager
def interruptible() -> Iterator[None]:
    """Within the block SIGINT and SIGTERM raise :class:`Interrupted` (main thread only;
    elsewhere the block runs with the handlers as they are)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
