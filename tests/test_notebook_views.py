"""Results show themselves in a notebook (``_repr_html_``) and convert to pandas
(``to_dataframe()``): the analysis, a material fit and a calibrated model."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from stretchcap import materials
from stretchcap.calibration import calibrate
from stretchcap.pipeline import analyze
from stretchcap.virtual_lab import simulate_campaign


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    root = tmp_path_factory.mktemp("views")
    campaign = simulate_campaign(
        root / "c", designs=["standard"], samples=2, seed=4, frame_scale=0.5, workers=1
    )
    return analyze(campaign, root / "r")


def test_analysis_table_matches_results_json(result):
    table = result.to_dataframe()
    design = result.results["designs"]["standard"]
    assert list(table.index) == ["standard"]
    assert table.loc["standard", "n"] == design["n_samples"] == 2
    assert table.loc["standard", "gauge_factor"] == design["gauge_factor"]
    iso = design["models"]["isotropic"]["capacitance_error_at_max"]
    assert table.loc["standard", "isotropic C error"] == iso
    html = result._repr_html_()
    assert "<table" in html and "standard" in html and "2 samples" in html


def test_fit_result_table_and_html():
    strain = np.linspace(0.05, 2.0, 30)
    truth = materials.NeoHooke(mu=0.1e6)
    stress = materials.uniaxial(truth, strain).nominal_stress
    _, fit = materials.fit("neo-hookean", strain, stress)
    table = fit.to_dataframe()
    assert isinstance(table, pd.DataFrame) and list(table.columns) == ["value", "stderr"]
    # the fitted shear modulus is the one the data were made with (exact data: 1e-6)
    assert table["value"].iloc[0] == pytest.approx(0.1e6, rel=1e-6)
    assert "neo-hookean" in fit._repr_html_() and "<table" in fit._repr_html_()


def test_calibrated_model_curve_and_html():
    strain = np.linspace(0, 1.0, 21)
    model = calibrate(strain, 50e-12 * (1 + strain) ** 1.3, n_boot=20, design="probe (b)")
    table = model.to_dataframe(points=5)
    assert list(table.columns) == ["strain", "capacitance_f", "strain_lower", "strain_upper"]
    assert table["capacitance_f"].iloc[0] == pytest.approx(model.c0, rel=1e-12)
    html = model._repr_html_()
    assert "calibrated model of probe (b)" in html and "<table" in html
