"""The notebooks in examples/ run from top to bottom and show their figures as images.

Each runs in its own kernel (nbclient, the engine nbmake uses) with examples/ as the working
folder, so a notebook reads the example files beside it; what it writes goes to a temporary
folder of its own. Every notebook that draws a figure must show it as an ``image/png``
output, not as the text ``<Figure size … with 2 Axes>``. The executed notebooks are stored
in build/notebooks/ with their fingerprint (``docs/notebook_outputs.py``), where the docs site
takes its outputs from. ``pytest --nbmake examples/`` runs them the same way.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

nbformat = pytest.importorskip(
    "nbformat", reason="notebooks need the test extra: pip install -e '.[test]'"
)
pytest.importorskip("nbclient", reason="notebooks need the test extra: pip install -e '.[test]'")
pytest.importorskip("ipykernel", reason="notebooks need the test extra: pip install -e '.[test]'")

_spec = importlib.util.spec_from_file_location(
    "notebook_outputs", Path(__file__).resolve().parents[1] / "docs" / "notebook_outputs.py"
)
outputs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(outputs)

NOTEBOOKS = outputs.notebooks()
# the figures each notebook draws: (code that draws it, in the cell's source)
FIGURES = {
    "lab-files-to-model": ["report.figure_2a("],
    "laminate-design": ["fig = Figure("],
}


def _images(nb) -> dict[int, int]:
    """Cell index → number of ``image/png`` outputs, for the cells that have any."""
    counts = {}
    for i, cell in enumerate(nb.cells):
        n = sum("image/png" in out.get("data", {}) for out in cell.get("outputs", []))
        if n:
            counts[i] = n
    return counts


def test_there_are_notebooks_and_each_figure_is_listed():
    assert len(NOTEBOOKS) >= 2
    assert set(FIGURES) == {p.stem for p in NOTEBOOKS}
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
        assert all(marker in code for marker in FIGURES[path.stem]), path.name
        # without it a Figure not made by pyplot shows as text
        first = next(c for c in nb.cells if c.cell_type == "code")
        assert first.source.startswith("%matplotlib inline"), path.name
        assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), (
            f"{path.name}: commit notebooks without outputs"
        )


def test_stored_outputs_are_used_only_for_the_same_notebook_and_files(tmp_path):
    """The site shows a stored notebook only while its fingerprint matches (a stale one,
    of an edited notebook, is refused)."""
    folder = tmp_path / "examples"
    folder.mkdir()
    path = folder / "toy.ipynb"
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1")]), path)
    (folder / "data.toml").write_text("a = 1\n", encoding="utf-8")
    store = tmp_path / "store"
    assert outputs.stored(path, store) is None
    executed = nbformat.read(path, as_version=4)
    executed.cells[0].outputs = [nbformat.v4.new_output("execute_result", {"text/plain": "2"})]
    written = outputs.store(path, executed, store)
    assert outputs.stored(path, store) == written
    (folder / "data.toml").write_text("a = 2\n", encoding="utf-8")  # what it reads changed
    assert outputs.stored(path, store) is None


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_and_shows_its_figures(path):
    nb = outputs.execute(path)
    images = _images(nb)
    for marker in FIGURES[path.stem]:
        (cell,) = [i for i, c in enumerate(nb.cells) if marker in c.source]
        # an image, not only the text "<Figure size 640x621 with 2 Axes>"
        assert images.get(cell) == 1, f"{path.name}: cell {cell} ({marker}) shows no image"
    assert sum(images.values()) == len(FIGURES[path.stem])  # no figure shown twice
    outputs.store(path, nb)  # for the docs site (docs/conf.py)
