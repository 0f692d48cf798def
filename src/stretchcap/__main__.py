"""``python -m stretchcap`` and the ``stretchcap`` console script: the command line.

Light on purpose (the standard library only, until the command line is imported): a Ctrl-C
that comes while the command line is still being imported, or just before or after a
command runs (outside :func:`stretchcap.cli.main`'s own handling), ends the same way as one
during the command: one line, ``stretchcap: error: interrupted (SIGINT)``, and exit code
130, not a traceback.
"""

import sys


def run() -> None:
    """Run the command line on ``sys.argv`` and exit with its code (``docs/exit-codes.md``)."""
    try:
        from stretchcap.cli import main

        code = main()
    except KeyboardInterrupt:
        sys.stderr.write("stretchcap: error: interrupted (SIGINT)\n")
        code = 130
    if code in (130, 143):  # interrupted: everything of ours is cleaned up by now
        _exit_now(code)
    sys.exit(code)


def _exit_now(code: int) -> None:
    """Exit at once after an interrupt, without the interpreter's exit hooks: the hook of
    ``concurrent.futures`` joins each pool's manager thread without a time limit, and one
    left waiting on a lock that the interrupt cut short would keep the command alive (a
    SIGTERM ignored for minutes). The workers are gone (terminated, and each dies with its
    parent); the streams are flushed first."""
    import os

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover - run as a module
    run()
