"""One sample's analysis: the gauge's uncertainty carried into its per-frame ν (issue 12 item 3)."""

import json

import numpy as np
import pandas as pd
import pytest

from stretchcap import pipeline
from stretchcap.virtual_lab import render, simulate_campaign


def _analyzed(root, noise, monkeypatch, out=None):
    """A virtual standard design (one width and one thickness sample, frames at half scale)
    whose frames carry pixel noise σ = ``noise`` grey levels (the lab's default is 2)."""
    monkeypatch.setitem(render.GREY, "noise", noise)
    simulate_campaign(root, designs=["standard"], samples=2, seed=3, workers=1, frame_scale=0.5)
    return pipeline.analyze(root, out, workers=1)


@pytest.fixture(scope="module")
def quiet_and_noisy(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        quiet = _analyzed(tmp_path_factory.mktemp("quiet") / "lab", 2.0, mp,
                          tmp_path_factory.mktemp("out") / "results")  # fmt: skip
        noisy = _analyzed(tmp_path_factory.mktemp("noisy") / "lab", 8.0, mp)
    return quiet, noisy


def test_noisier_frames_give_a_larger_uncertainty_of_nu(quiet_and_noisy):
    """Four times the pixel noise: the width frames' median u(ν_w) grows (measured 0.0054 →
    0.0101), while ν itself stays where it was (the noise is not a bias)."""
    quiet, noisy = quiet_and_noisy
    u = {}
    for name, result in (("quiet", quiet), ("noisy", noisy)):
        width = result.poisson[result.poisson["direction"] == "w"]
        ok = np.isfinite(width["nu_hencky"])
        assert np.all(np.isfinite(width.loc[ok, "nu_hencky_u"]))
        assert np.all(width.loc[ok, "nu_hencky_u"] > 0)
        assert np.all(np.isnan(width.loc[~ok, "nu_hencky_u"]))  # no ν, no u(ν)
        u[name] = float(np.median(width.loc[ok, "nu_hencky_u"]))
        u[name + " nu"] = float(np.median(width.loc[ok, "nu_hencky"]))
    assert u["noisy"] > 1.5 * u["quiet"]
    assert u["noisy nu"] == pytest.approx(u["quiet nu"], abs=0.01)


def test_the_uncertainty_reaches_the_output_files(quiet_and_noisy):
    quiet, _ = quiet_and_noisy
    poisson = pd.read_csv(quiet.out / "poisson.csv")
    assert list(poisson.columns[-2:]) == ["nu_hencky_u", "nu_cauchy_u"]  # added at the end
    mean = pd.read_csv(quiet.out / "poisson_mean.csv")
    assert "gauge_u" in mean.columns
    banded = mean[(mean["direction"] == "w") & (mean["n"] == 1)]
    assert np.all(banded["gauge_u"] > 0)  # one sample: the mean's u is that sample's u
    res = json.loads((quiet.out / "results.json").read_text())
    width = res["samples"]["standard-1"]["nu_hencky_u_median"]
    assert width == pytest.approx(
        np.nanmedian(quiet.poisson.loc[quiet.poisson["sample"] == "standard-1", "nu_hencky_u"])
    )
    assert res["designs"]["standard"]["poisson"]["nu_w"]["gauge_u_median"] > 0
