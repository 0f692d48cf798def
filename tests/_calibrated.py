"""Calibrated models the tests of calibration, the model file and export share."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stretchcap.calibration import CalibratedModel
from stretchcap.cli import main
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W, PoissonCurve

C0 = 50e-12  # the paper's standard sensor: C0 ≈ 50 pF

# the paper's ratios with a covariance as a fit over 6 samples might give (ours, for the band)
NU_W = PoissonCurve(
    PAPER_NU_W.coefficients, covariance=np.diag([1e-4, 4e-5]), strain_range=(0, 1.5)
)
NU_T = PoissonCurve(
    PAPER_NU_T.coefficients, covariance=np.diag([1e-4, 4e-5]), strain_range=(0, 1.5)
)


def empirical(tmp_path):
    """The standard design's empirical model, fitted from ``tmp_path/campaign.csv``."""
    data = tmp_path / "campaign.csv"
    data.write_text("strain,capacitance_pf\n0,50\n")
    return CalibratedModel.from_fit(
        "standard", "empirical", C0, {"nu_w": NU_W, "nu_t": NU_T}, (0.0, 1.5),
        geometry={"length": 0.1, "width": 0.01, "thickness": 0.6e-3, "eps_r": 3.4},
        inputs=[data], command="stretchcap analyze campaign",
    )  # fmt: skip


def exponent():
    """An effective-exponent model with bootstrap draws (n0, n1 and C0 varying)."""
    rng = np.random.default_rng(1)
    draws = [
        {"exponent": (1.32 + rng.normal(0, 0.01), -0.1 + rng.normal(0, 0.005)),
         "c0": C0 * (1 + rng.normal(0, 1e-3))}
        for _ in range(50)
    ]  # fmt: skip
    return CalibratedModel.from_fit(
        "half-length", "effective-exponent", C0, {"exponent": (1.32, -0.1)}, (0.0, 1.5), draws=draws
    )


def run(capsys, *argv):
    """``stretchcap ARGV`` through ``main``: (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_same(a, b, where="model"):
    """Equal objects, floats to the last bits (4e-16 relative), naming where they differ."""
    if isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=4e-16, abs=0), where
    else:
        assert a == b, where


def write_json(tmp_path, obj):
    """``tmp_path/bad.json`` holding ``obj`` (text as given, else as JSON)."""
    path = tmp_path / "bad.json"
    path.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return path
