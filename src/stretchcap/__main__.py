"""``python -m stretchcap``: the ``stretchcap`` command line."""

from stretchcap.cli import entry

if __name__ == "__main__":  # pragma: no cover - run as a module
    entry()
