"""The docs' table of the models' parameters is the capacitance registry's own: a row per
parameter of every registered model, a toy model's too."""

from __future__ import annotations

from pathlib import Path

import pytest

from stretchcap import capacitance as cap
from stretchcap.capacitance.registry import parameters_table

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _rows(table: str) -> list[list[str]]:
    return [[c.strip() for c in r.strip("|").split(" | ")] for r in table.splitlines()[2:]]


@pytest.mark.parametrize("model", list(cap.MODELS))
def test_every_parameter_of_every_model_has_its_row(model):
    spec = cap.MODELS[model]
    rows = _rows(parameters_table())
    start = next(i for i, r in enumerate(rows) if r[0] == f"`{model}`")
    assert rows[start][1] == spec.equation
    mine = rows[start : start + max(1, len(spec.parameters))]
    assert all(r[0] == "" for r in mine[1:])
    if not spec.parameters:
        assert mine[0][2:] == ["—", "", "", "", "", "C0 only"]
        return
    for row, p in zip(mine, spec.parameters, strict=True):
        assert f"`{p.name}`" in row[2] and p.symbol in row[2]
        assert row[3:5] == [p.kind, p.unit] and row[7] == p.description
        assert row[5] == ("required" if p.required else f"`{p.default!r}`")
        assert row[6] == ("" if p.bounds is None else f"({p.bounds[0]:g}, {p.bounds[1]:g}]")


def test_a_registered_model_is_in_the_table_and_the_page_is_filled_in():
    row = cap.ModelParameter("n", "-", "exponent | of (1 + ε)", default=1.0, bounds=(0.0, 5.0))
    cap.register_model("test-table", lambda strain, c0, n=1.0: c0 * (1 + strain) ** n, [row])
    try:
        last = parameters_table().splitlines()[-1]
    finally:
        cap.MODELS.pop("test-table")
    assert (
        last
        == "| `test-table` |  | `n` | constant | - | `1.0` | (0, 5] | exponent \\| of (1 + ε) |"
    )
    page = (DOCS / "models.md").read_text(encoding="utf-8")
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    assert page.count("<!-- model parameters -->") == 1
    assert 'PARAMETERS_MARKER = "<!-- model parameters -->"' in conf
    assert "parameters_table()" in conf
