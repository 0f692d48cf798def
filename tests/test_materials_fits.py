"""Tests of the multi-start, joint and flagged fits of stretchcap.materials (issue 12)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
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
    stability_by_mode,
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
    # each mode is checked to its own data's largest stretch
    assert result.stability_by_mode == stability_by_mode(material, result.stability_range)
    assert result.stability_range["equibiaxial"] == pytest.approx(4.44)
    assert check_stability(material, result.stability_checked_to)[0]  # stable to 7.61 too


@pytest.mark.slow
def test_uniaxial_fit_alone_does_not_predict_equibiaxial():
    # the finding: a uniaxial-only Ogden-3 misses Treloar's equibiaxial curve by far
    data = _treloar()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # ill-determined: asserted below
        material, result = fit_modes("ogden3", {"uniaxial": data["uniaxial"]})
    assert isinstance(result.median_relative_error, float)
    assert list(result.median_relative_error_by_mode) == ["uniaxial"]
    # ... and now says so: both other modes extrapolated, the parameters not identified
    assert {"extrapolated:equibiaxial", "extrapolated:pure-shear", "ill-determined"} <= set(
        result.flags
    )
    lam_eq, p_eq = data["equibiaxial"]
    at_end = loading_mode(material, "equibiaxial", lam_eq[-1:])[1][0]
    assert at_end / p_eq[-1] > 1e9  # the issue: 10^12 times too high at 4.44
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


# ---------------------------------------------------------------------------------------------
# fits that say where they hold (issue "honest uncertainty", item 4)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _tensile():
    data = pd.read_csv(EXAMPLES / "tensile.csv")
    return data["strain"].to_numpy(), data["stress_mpa"].to_numpy() * 1e6


def test_ogden3_on_the_example_is_ill_determined_and_suggests_ogden2():
    # the issue: Ogden-3 on examples/tensile.csv reports success with α3 = −4.9 ± 58.9
    eps, stress = _tensile()
    with pytest.warns(UserWarning, match="ill-determined.*simpler 'ogden2'"):
        _, result = fit("ogden3", eps, stress, starts=1)
    ratio = {k: abs(result.stderr[k] / v) for k, v in result.parameters.items()}
    assert max(ratio.values()) > 1  # the property the flag names
    assert "ill-determined" in result.flags and result.simpler_model == "ogden2"
    assert result.success  # the optimiser's verdict stays; the flag says the rest
    # a well-determined fit of the same data carries no such flag
    neo = fit("neo-hookean", eps, stress)[1]
    assert "ill-determined" not in neo.flags and neo.simpler_model is None
    assert abs(neo.stderr["mu"] / neo.parameters["mu"]) < 1


def test_stability_is_stated_in_every_mode_over_the_data_range():
    # Mooney-Rivlin fitted to Treloar's uniaxial curve alone: stable in uniaxial tension,
    # unstable in equibiaxial tension inside the same range of principal stretch
    lam, p = _treloar(["uniaxial"])["uniaxial"]
    material, result = fit_modes("mooney-rivlin", {"uniaxial": (lam, p)})
    top = float(lam.max())
    assert result.stability_range == dict.fromkeys([*ALL_MODES, "uniaxial-compression"], top)
    assert result.stability_by_mode["uniaxial"] == top
    grid = np.linspace(1, top, 400)
    eq = loading_mode(material, "equibiaxial", grid)[1]
    assert np.any(np.diff(eq) <= 0)  # Drucker-unstable in equibiaxial within the range ...
    assert result.stable is False  # ... so not "stable"
    assert result.stability_by_mode["equibiaxial"] < top
    # every mode not in the data is flagged, with the stress predicted at the range's end
    assert {f"extrapolated:{m}" for m in ("equibiaxial", "pure-shear")} <= set(result.flags)
    for mode, end in result.extrapolated.items():
        assert end["stretch"] == top
        assert end["nominal_stress"] == pytest.approx(
            loading_mode(material, mode, [top])[1][0], rel=1e-9
        )


def test_joint_fit_states_each_mode_to_its_own_range_and_extrapolates_none():
    data = _treloar()
    _, joint = fit_modes("mooney-rivlin", data)
    assert joint.extrapolated == {} and not any(f.startswith("extrapolated") for f in joint.flags)
    for mode in ALL_MODES:
        assert joint.stability_range[mode] == pytest.approx(float(data[mode][0].max()))
    assert joint.stability_checked_to == pytest.approx(float(data["uniaxial"][0].max()))
    # a stated range replaces the data's in every mode
    _, wide = fit_modes("mooney-rivlin", data, stretch_range=9.0)
    assert set(wide.stability_range.values()) == {9.0}
    with pytest.raises(StretchcapError, match="stretch range must be a stretch"):
        fit_modes("mooney-rivlin", data, stretch_range=1.0)


def test_cli_fit_material_says_where_the_fit_holds(capsys):
    path = str(EXAMPLES / "tensile.csv")
    args = ["fit-material", path, "--model", "ogden3", "--starts", "1", "--format", "json"]
    assert main(args) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["flags"][0] == "ill-determined" and out["simpler_model"] == "ogden2"
    assert set(out["extrapolated"]) == {"equibiaxial", "pure-shear"}
    assert all(set(v) == {"stretch", "nominal_stress_mpa"} for v in out["extrapolated"].values())
    assert out["success"] is True
    notes = [line for line in captured.err.splitlines() if line.startswith("stretchcap: note:")]
    assert len(notes) == 2  # one line for one mode, one for the ill-determined fit
    assert "only uniaxial data" in notes[0] and "try --model ogden2" in notes[1]
    # two parameters on one mode: no warning of the one-mode kind
    two = ["fit-material", path, "--model", "mooney-rivlin", "--format", "json"]
    assert main(two) == 0
    assert "only uniaxial data" not in capsys.readouterr().err
    assert main([*args, "--stretch-range", "0.5"]) == 2
    assert "stretchcap: error:" in capsys.readouterr().err
