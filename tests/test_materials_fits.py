"""Tests of the multi-start, joint and flagged fits of stretchcap.materials (issue 12)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from _shared import shared_data
from stretchcap.cli import main
from stretchcap.errors import ConvergenceError, StretchcapError
from stretchcap.io import read_fit_data, read_srmd
from stretchcap.materials import (
    MODELS,
    Ogden,
    check_stability,
    fit,
    fit_modes,
    loading_mode,
    uniaxial,
)

ALL_MODES = ["uniaxial", "equibiaxial", "pure-shear"]


def _treloar(modes=ALL_MODES):
    data, _ = read_fit_data(shared_data("treloar1944", "Treloar.txt"), modes)
    return data


@pytest.mark.slow
def test_treloar_joint_ogden3_within_4_percent_in_every_mode():
    material, result = fit_modes("ogden3", _treloar())
    # issue 12 goal: <= 4 % median relative error in each of Treloar's three modes
    assert set(result.median_relative_error_by_mode) == set(ALL_MODES)
    for mode, err in result.median_relative_error_by_mode.items():
        assert err <= 0.04, mode
    assert result.median_relative_error == result.median_relative_error_by_mode
    assert result.stable and result.flags == []
    assert set(result.stability_by_mode) == {*ALL_MODES, "uniaxial-compression"}
    assert (result.stable, result.stability_limit) == check_stability(
        material, result.stability_checked_to
    )


@pytest.mark.slow
def test_uniaxial_fit_alone_does_not_predict_equibiaxial():
    # the finding: a uniaxial-only Ogden-3 misses Treloar's equibiaxial curve by far
    data = _treloar()
    material, result = fit_modes("ogden3", {"uniaxial": data["uniaxial"]})
    assert isinstance(result.median_relative_error, float)
    assert list(result.median_relative_error_by_mode) == ["uniaxial"]
    _, joint = fit_modes(
        "ogden3", {"uniaxial": data["uniaxial"], "equibiaxial": data["equibiaxial"]}
    )
    lam, stress = data["equibiaxial"]
    predicted = loading_mode(material, "equibiaxial", lam)[1]
    nz = stress > 0
    uni_only = np.median(np.abs(predicted[nz] - stress[nz]) / stress[nz])
    # the issue measured 7071 %; the joint fit reaches <= 4 % (the test above)
    assert uni_only > 1.0


def test_weights_shift_the_compromise():
    data = _treloar()
    _, heavy = fit_modes("mooney-rivlin", data, weights={"equibiaxial": 20.0})
    _, even = fit_modes("mooney-rivlin", data)
    eq = "equibiaxial"
    assert heavy.median_relative_error_by_mode[eq] < even.median_relative_error_by_mode[eq]


def test_multistart_is_reproducible_from_the_seed():
    truth = Ogden([0.3e6, -0.01e6], [1.5, -2.0])
    eps = np.linspace(0.05, 3.0, 20)
    stress = uniaxial(truth, eps).nominal_stress
    a = fit("ogden2", eps, stress, starts=3, seed=3)[1]
    b = fit("ogden2", eps, stress, starts=3, seed=3)[1]
    assert a.parameters == b.parameters and a.starts == 3 and a.seed == 3
    assert a.median_relative_error < 1e-3  # noise-free data of the model itself


def test_parameter_on_a_bound_is_flagged_and_warned():
    # α = 40 lies outside the fitted range (−30, 30): the fit must end on the bound
    truth = Ogden([0.05e6], [40.0])
    eps = np.linspace(0.01, 0.3, 30)
    with pytest.warns(UserWarning, match="alpha_1 ended on a bound"):
        _, result = fit("ogden1", eps, uniaxial(truth, eps).nominal_stress)
    assert "parameter-at-bound" in result.flags
    assert result.parameters["alpha_1"] == pytest.approx(MODELS["ogden1"].upper[1])


def test_too_few_points_and_bad_modes_are_refused():
    eps = np.array([0.1, 0.2, 0.3])
    with pytest.raises(StretchcapError, match="too few to fit 6 parameters"):
        fit("ogden3", eps, eps * 1e5)
    with pytest.raises(StretchcapError, match="invalid loading mode 'shear'"):
        fit_modes("neo-hookean", {"shear": (1 + eps, eps * 1e5)})
    with pytest.raises(StretchcapError, match="starts must be >= 1"):
        fit("neo-hookean", eps, eps * 1e5, starts=0)


def _srmd(name):
    data, _ = read_srmd(shared_data("srmd", name))
    return data["strain"].to_numpy(), data["stress_pa"].to_numpy()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "model", "single", "limit"),
    [
        # the reproductions: one start 0.58 %, multi-start about 0.07 % (ours: <= 0.1 %)
        ("Ecoflex 00-30.csv", "ogden3", 0.0058, 0.001),
        # one start 1.21 %, multi-start about 0.53 % (ours: <= 0.6 %)
        ("Dragon Skin 10 MEDIUM.csv", "ogden2", 0.0121, 0.006),
    ],
)
def test_multistart_escapes_the_local_minimum_on_srmd(name, model, single, limit):
    eps, stress = _srmd(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a single start may stop early
        one = fit(model, eps, stress, starts=1)[1]
    assert one.median_relative_error == pytest.approx(single, abs=0.0005)
    many = fit(model, eps, stress)[1]
    assert many.median_relative_error <= limit


@pytest.mark.slow
def test_srmd_ogden3_within_1_1_of_the_best_of_50_random_starts():
    # issue 12: 50 random starts from μ_i ∈ [−5, 5] MPa, α_i ∈ [−10, 10] (seed 12)
    eps, stress = _srmd("Ecoflex 00-30.csv")
    rng = np.random.default_rng(12)
    costs = []
    while len(costs) < 50:
        x0 = np.r_[rng.uniform(-5e6, 5e6, 3), rng.uniform(-10, 10, 3)]
        if 0.5 * np.dot(x0[:3], x0[3:]) <= 0:  # not a valid Ogden solid (μ0 <= 0)
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # random starts may stop early
            try:
                costs.append(fit("ogden3", eps, stress, p0=x0, starts=1)[1].cost)
            except ConvergenceError:  # this start left the model's domain
                costs.append(np.inf)
    assert np.isfinite(min(costs))
    ours = fit("ogden3", eps, stress)[1]
    assert ours.cost <= 1.1 * min(costs)


def test_cli_joint_fit_json_contract(capsys):
    path = str(shared_data("treloar1944", "Treloar.txt"))
    args = ["fit-material", path, "--model", "mooney-rivlin", "--format", "json"]
    assert main([*args, "--modes", "uniaxial,equibiaxial,pure-shear"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["median_relative_error"]) == set(ALL_MODES)
    assert out["median_relative_error_by_mode"] == out["median_relative_error"]
    assert isinstance(out["stable"], bool) and isinstance(out["flags"], list)
    assert main(args) == 0
    one = json.loads(capsys.readouterr().out)
    assert isinstance(one["median_relative_error"], float)
    assert list(one["median_relative_error_by_mode"]) == ["uniaxial"]


def test_cli_bluehill_log_and_a_missing_mode(capsys):
    log = str(shared_data("bluehill", "en-pymechtest-tens-yield-3.csv"))
    code = main(["fit-material", log, "--model", "neo-hookean", "--format", "json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["n_points"] > 10
    srmd = str(shared_data("srmd", "Ecoflex 00-30.csv"))
    assert main(["fit-material", srmd, "--model", "ogden3", "--modes", "uniaxial,pure-shear"]) == 2
    assert "no pure-shear data" in capsys.readouterr().err
