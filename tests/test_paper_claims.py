"""The paper's quantitative claims, one test per line of docs/paper-claims.md.

The measured Poisson's ratios are the paper's published end points (stretchcap.paper:
ν_w 0.30 → 0.39, ν_t 0.62 → 0.56 over 0–150 %), joined linearly; "truth" at 150 % is the
empirical model of those curves, as in the paper's Figure 2a.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stretchcap import paper
from stretchcap.capacitance import predict, strain_from_capacitance
from stretchcap.capacitance.comparison import paper_model_set
from stretchcap.poisson import PoissonCurve

C0 = paper.STANDARD_C0
EPS = paper.MAX_STRAIN


def _curves():
    """The published end points joined linearly (three points: the fit needs a residual)."""
    e = np.array([0.0, EPS / 2, EPS])
    (_, w0), (_, w1) = paper.NU_W_POINTS
    (_, t0), (_, t1) = paper.NU_T_POINTS
    w = PoissonCurve.fit(e, np.interp(e, [0, EPS], [w0, w1]), degree=1)
    t = PoissonCurve.fit(e, np.interp(e, [0, EPS], [t0, t1]), degree=1)
    return w, t


def _models():
    return paper_model_set(*_curves(), incompressible_sum=paper.INCOMPRESSIBLE_SUM)


def _measured_c():
    return float(predict(EPS, "empirical", c0=C0, **_models()["empirical"]))


def _strain_read_by(model):
    return float(strain_from_capacitance(_measured_c(), model, c0=C0, **_models()[model]))


def test_claim_isotropic_underestimates_capacitance_by_almost_15_percent():
    c_iso = float(predict(EPS, "isotropic", c0=C0))
    err = c_iso / _measured_c() - 1
    # paper, Figure 2a text: "underestimates the capacitance by almost 15 %" (ours: 13–15 %)
    assert -0.15 <= err <= -0.13


def test_claim_isotropic_overestimates_strain_by_about_30_percent():
    err = _strain_read_by("isotropic") / EPS - 1
    # paper: "overestimating the strain by about 30 %" (ours: within 25–32 %; gives 28 %)
    assert 0.25 <= err <= 0.32


def test_claim_incompressible_constant_nu_underestimates_strain_does_not_reproduce():
    err = _strain_read_by("hyperelastic-incompressible") / EPS - 1
    # paper: "underestimates the strain by about 30 %"; the published ratios give 20–23 %
    assert -0.23 <= err <= -0.20


def test_claim_linear_elastic_overestimates_capacitance_at_large_strain():
    c_lin = float(predict(EPS, "linear-elastic", c0=C0, **_models()["linear-elastic"]))
    # paper: the linear elastic model "overestimates the capacitance at large strains"
    assert c_lin > _measured_c()


def test_claim_linear_elastic_close_to_the_others_up_to_30_percent():
    m = _models()
    lin = float(predict(0.3, "linear-elastic", c0=C0, **m["linear-elastic"]))
    emp = float(predict(0.3, "empirical", c0=C0, **m["empirical"]))
    iso = float(predict(0.3, "isotropic", c0=C0))
    # paper: it "performs similarly to the other models up to about 30 % strain"; ours: it
    # is +3.4 % off the empirical model there, closer than the isotropic model (−7 %)
    assert lin / emp - 1 == pytest.approx(0.034, abs=0.005)
    assert abs(lin - emp) < abs(iso - emp)


def test_claim_sum_of_ratios_is_about_0_94():
    w, t = _curves()
    total = np.asarray(w(np.array([0.0, EPS]))) + np.asarray(t(np.array([0.0, EPS])))
    # paper: "ν_w + ν_t ≈ 0.94"; the published end points give 0.92 and 0.95 (±0.02)
    np.testing.assert_allclose(total, paper.INCOMPRESSIBLE_SUM, atol=0.02)


def test_ledger_reference_curve_is_the_empirical_model_with_the_published_ratios():
    """Not a claim check: the ledger's reference capacitance (the other claims are errors
    against it) is Eq 5 with the published end-point ratios. That the empirical model matches
    a measured capacitance is checked against a measured (virtual) campaign in
    tests/test_demo.py (within 2 % at 150 %)."""
    lam = 1 + EPS
    expected = lam ** (1 - 0.39 + 0.56)
    assert _measured_c() / C0 == pytest.approx(expected, rel=1e-9)


def test_ledger_numbers_of_the_incompressible_claim():
    # docs/paper-claims.md: the −22.8 % is computed with ν_w(5 %) = 0.303 (not 0.306), and
    # a 30 % underestimate would need ν_w = 0.253 (not 0.26)
    from scipy.optimize import brentq

    nu = _models()["hyperelastic-incompressible"]["nu_w"]
    assert nu == pytest.approx(0.303, abs=5e-4)
    assert _strain_read_by("hyperelastic-incompressible") / EPS - 1 == pytest.approx(
        -0.228, abs=5e-4
    )
    c = _measured_c()

    def err(nu_w):
        read = strain_from_capacitance(c, "hyperelastic-incompressible", c0=C0, nu_w=nu_w)
        return float(read) / EPS - 1 + 0.30

    assert brentq(err, 0.1, 0.3) == pytest.approx(0.253, abs=5e-4)
    text = (Path(__file__).resolve().parents[1] / "docs" / "paper-claims.md").read_text()
    assert "ν_w = 0.303 at 5 %" in text and "ν_w ≈ 0.253 at 5 %" in text and "0.306" not in text


@pytest.mark.slow
def test_ledger_solved_sensor_column():
    """docs/paper-claims.md's "solved sensor" column, recomputed by the script that printed
    it (docs/physical_truth_tables.py claims): the finite-element sensor at the default mesh.
    The ledger rounds to 0.1 % (0.01 for the sums); the tolerances are that rounding."""
    pytest.importorskip("felupe", reason="felupe (extra stretchcap[fem]) not installed")
    pytest.importorskip("skfem", reason="scikit-fem (extra stretchcap[fem]) not installed")
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "docs" / "physical_truth_tables.py"
    spec = importlib.util.spec_from_file_location("physical_truth_tables", path)
    assert spec is not None and spec.loader is not None
    tables = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tables)
    v = tables.claims_on_the_solved_sensor()
    edge, mean = v["edge"], v["mean"]
    assert edge["c_over_c0_fe"] == pytest.approx(2.79, abs=0.005)
    assert edge["isotropic_capacitance"] == pytest.approx(-0.105, abs=5e-4)
    assert edge["isotropic_strain"] == pytest.approx(0.195, abs=5e-4)
    assert edge["incompressible_strain"] == pytest.approx(-0.228, abs=5e-4)
    assert mean["incompressible_strain"] == pytest.approx(-0.209, abs=5e-4)
    assert edge["nu_w_at_5"] == pytest.approx(0.333, abs=5e-4)
    assert mean["nu_w_at_5"] == pytest.approx(0.344, abs=5e-4)
    assert edge["linear_elastic_capacitance"] == pytest.approx(7.30, abs=0.05)
    assert mean["linear_elastic_capacitance"] == pytest.approx(2.33, abs=0.005)
    assert edge["linear_elastic_30"] == pytest.approx(0.051, abs=5e-4)
    assert edge["isotropic_30"] == pytest.approx(-0.054, abs=5e-4)
    assert abs(edge["linear_elastic_30"]) < abs(edge["isotropic_30"])
    assert [round(edge["sum_at_0"], 2), round(edge["sum_at_150"], 2)] == [0.96, 0.94]
    assert [round(mean["sum_at_0"], 2), round(mean["sum_at_150"], 2)] == [0.92, 0.89]
    assert edge["empirical_capacitance"] == pytest.approx(0.067, abs=5e-4)
    assert mean["empirical_capacitance"] == pytest.approx(-0.004, abs=5e-4)
    text = (Path(__file__).resolve().parents[1] / "docs" / "paper-claims.md").read_text()
    for quoted in ("−10.5 %", "+19.5 %", "ν_w(5 %) = 0.333", "+6.7 %", "−0.4 %", "+5.1 % at 30 %"):
        assert quoted in text, quoted
