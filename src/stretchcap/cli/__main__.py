"""``python -m stretchcap.cli``: the command line (as ``python -m stretchcap``)."""

from stretchcap.cli import entry

if __name__ == "__main__":  # pragma: no cover - run as a module
    entry()
