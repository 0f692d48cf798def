"""The notebooks in examples/ run from top to bottom (nbclient, the engine nbmake uses).

Each runs in its own kernel with examples/ as the working folder, so a notebook reads the
example files beside it; what it writes goes to a temporary folder of its own. Nothing is
printed: the outputs stay in memory. ``pytest --nbmake examples/`` runs them the same way.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))

nbformat = pytest.importorskip(
    "nbformat", reason="notebooks need the test extra: pip install -e '.[test]'"
)
nbclient = pytest.importorskip(
    "nbclient", reason="notebooks need the test extra: pip install -e '.[test]'"
)
pytest.importorskip("ipykernel", reason="notebooks need the test extra: pip install -e '.[test]'")


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, monkeypatch):
    nb = nbformat.read(path, as_version=4)
    assert all(not cell.get("outputs") for cell in nb.cells if cell.cell_type == "code"), (
        f"{path.name}: commit notebooks without outputs"
    )
    src = str(Path(__file__).resolve().parents[1] / "src")
    # the kernel imports this checkout's stretchcap, installed or not
    monkeypatch.setenv(
        "PYTHONPATH", os.pathsep.join(filter(None, [src, os.environ.get("PYTHONPATH")]))
    )
    monkeypatch.setenv("MPLBACKEND", "Agg")
    client = nbclient.NotebookClient(
        nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}
    )
    client.execute()
