"""``python -m stretchcap.cli``: the command line (as ``python -m stretchcap``).

The package is imported before this module runs, so a Ctrl-C while the command line is
imported is caught by the entry point only (:func:`stretchcap.__main__.run`, that of
``python -m stretchcap`` and of the console script). The entry point imports the command
line and not the other way round: this runs :func:`~stretchcap.cli.main` itself.
"""

import sys

from stretchcap.cli import main

if __name__ == "__main__":  # pragma: no cover - run as a module
    sys.exit(main())
