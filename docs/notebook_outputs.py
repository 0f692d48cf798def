"""The notebooks of ``examples/`` executed, their outputs stored for the docs site.

The site renders each notebook with the outputs stored here (myst-nb with
``nb_execution_mode = "off"``, ``docs/conf.py``): the build itself executes nothing, since
``lab-files-to-model`` simulates and analyses a campaign of its own (about a minute). The
outputs are written by ``tests/test_notebooks.py``, which executes every notebook anyway, and
by ``make docs`` (``python docs/notebook_outputs.py``: only the notebooks whose stored outputs
are stale). They are stored in ``build/notebooks/NAME.ipynb`` with a fingerprint in the
notebook's metadata: the SHA-256 of the notebook, of the example files beside it and of
stretchcap's code (``code_sha256``, as the gallery's demo), so outputs of other code or of an
edited notebook are never shown.

Run: ``python docs/notebook_outputs.py [--force]``.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
STORE = ROOT / "build" / "notebooks"
FINGERPRINT = "stretchcap_fingerprint"  # the key in the stored notebook's metadata
TIMEOUT_S = 300  # per cell [s]


def notebooks() -> list[Path]:
    """The notebooks of ``examples/``, by name."""
    return sorted(EXAMPLES.glob("*.ipynb"))


def fingerprint(path: Path) -> str:
    """SHA-256 of the notebook, every other file of its folder (what it reads) and the code."""
    if str(ROOT / "src") not in sys.path:
        sys.path.insert(0, str(ROOT / "src"))
    from stretchcap._hashing import code_sha256

    h = hashlib.sha256(code_sha256().encode())
    for file in [path, *sorted(p for p in path.parent.iterdir() if p.suffix != ".ipynb")]:
        if file.is_file():
            h.update(f"\0{file.name}\0".encode() + file.read_bytes())
    return h.hexdigest()


def execute(path: Path) -> Any:
    """The notebook at ``path`` run top to bottom in a fresh kernel (nbclient, as nbmake),
    with its folder as the working folder and this checkout's ``src`` first on the path."""
    import nbclient
    import nbformat

    nb = nbformat.read(path, as_version=4)
    env = dict(os.environ, MPLBACKEND="Agg")  # %matplotlib inline in the notebook overrides it
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "src"), env.get("PYTHONPATH")]))
    client = nbclient.NotebookClient(
        nb, timeout=TIMEOUT_S, kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )  # fmt: skip
    client.execute(env=env)
    return nb


def store(path: Path, nb: Any, folder: Path = STORE) -> Path:
    """Write the executed ``nb`` of notebook ``path`` into ``folder`` with its fingerprint
    (atomically: a half-written notebook is never read)."""
    import nbformat

    nb.metadata[FINGERPRINT] = fingerprint(path)
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / path.name
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    nbformat.write(nb, tmp)
    os.replace(tmp, target)
    return target


def stored(path: Path, folder: Path = STORE) -> Path | None:
    """The stored, executed notebook of ``path`` when it is of this notebook and this code,
    else None."""
    import json

    target = folder / path.name
    try:
        meta = json.loads(target.read_text(encoding="utf-8")).get("metadata", {})
    except (OSError, ValueError):
        return None
    return target if meta.get(FINGERPRINT) == fingerprint(path) else None


def main(argv: list[str]) -> int:
    for path in notebooks():
        if "--force" not in argv and stored(path) is not None:
            print(f"notebooks: {path.name}: stored outputs are current")
            continue
        print(f"notebooks: executing {path.name} for the site", flush=True)
        store(path, execute(path))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
