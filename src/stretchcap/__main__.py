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
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover - run as a module
    run()
