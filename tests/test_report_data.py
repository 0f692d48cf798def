"""What the report's figures draw, typed (:mod:`stretchcap.report.data`)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from stretchcap.errors import StretchcapError
from stretchcap.io.results_file import RESULTS_SCHEMA_VERSION
from stretchcap.poisson import PoissonCurve
from stretchcap.report.data import TABLES, DesignData, FigureData

FIT = PoissonCurve((0.45, -0.02)).to_dict()
RESULTS = {
    "campaign": "c",
    "designs": {
        "a": {"n_samples": 3, "c0_pf": 12.5,
              "poisson": {"nu_w": {"hencky": FIT, "n_samples": 2}, "nu_t": {"n_samples": 1}}},
        "b": {"n_samples": 1, "measure_poisson": False, "poisson": {"source": "from:a"},
              "truth_curve": {"strain": [0.0, 0.1]}},
    },
}  # fmt: skip


def _table(**extra):
    return pd.DataFrame({"design": ["a", "b", "a", "b"], "strain": [0.1, 0.1, 0.2, 0.2], **extra})


def test_a_design_entry_becomes_typed_fields():
    a, b = (DesignData.from_entry(n, RESULTS["designs"][n]) for n in "ab")
    assert (a.n_samples, a.measure_poisson, a.c0_pf) == (3, True, 12.5)
    assert set(a.nu_fits) == {"w"} and a.nu_fits["w"].coefficients == (0.45, -0.02)
    assert a.nu_samples == {"w": 2, "t": 1} and a.truth_curve is None
    assert (b.measure_poisson, b.c0_pf, dict(b.nu_fits)) == (False, None, {})
    assert b.truth_curve == {"strain": [0.0, 0.1]}
    bad = {"poisson": {"nu_w": {"hencky": {"coefficients": ["x"]}}}}  # not a fit: none
    assert DesignData.from_entry("c", bad).nu_fits == {}


def test_a_subset_holds_only_its_designs_rows_of_its_tables():
    data = FigureData.from_files(RESULTS, _table(nu=[1, 2, 3, 4]), None, _table(c=[5, 6, 7, 8]))
    part = data.subset(["a"], ("capacitance", "models"))
    assert list(part.designs) == ["a"] and part.campaign == "c"
    assert part.poisson is None and part.models is None  # not asked for / not given
    assert part.capacitance["c"].tolist() == [5, 7]
    assert part.capacitance.index.tolist() == [0, 2]  # rows as the table held them
    whole = data.subset(None, ("poisson",))
    assert whole.poisson is data.poisson and list(whole.designs) == ["a", "b"]
    assert whole.key() != part.key() and part.key()["designs"][0]["nu_fits"]["w"] == FIT


def test_read_takes_an_output_folder(tmp_path):
    written = {"schema_version": RESULTS_SCHEMA_VERSION, **RESULTS}  # as analyze writes it
    (tmp_path / "results.json").write_text(json.dumps(written), encoding="utf-8")
    _table(mean=[1, 2, 3, 4]).to_csv(tmp_path / "poisson_mean.csv", index=False)
    data = FigureData.read(tmp_path)
    assert data.campaign == "c" and list(data.designs) == ["a", "b"]
    assert data.poisson_mean["mean"].tolist() == [1, 2, 3, 4]
    assert [t is None for t in data.tables()] == [True, False, True, True]
    assert TABLES == ("poisson", "poisson_mean", "capacitance", "models")


def test_read_of_a_folder_without_results_fails_naming_it(tmp_path):
    with pytest.raises(StretchcapError, match=r"results\.json: cannot read it"):
        FigureData.read(tmp_path)


def test_read_checks_the_results_file(tmp_path):
    """The results file is read with its checks (read_results): one without a schema version
    is not taken for ours."""
    (tmp_path / "results.json").write_text(json.dumps(RESULTS), encoding="utf-8")
    with pytest.raises(StretchcapError, match="no schema_version"):
        FigureData.read(tmp_path)
