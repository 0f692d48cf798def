"""The model file: JSON round trip in field units, atomic writes, the schema refused by key."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from _calibrated import NU_T, NU_W, assert_same, empirical, exponent, write_json
from stretchcap import capacitance as cap
from stretchcap.calibration import CalibratedModel
from stretchcap.errors import InputFileError
from stretchcap.io import model_file


@pytest.fixture
def empirical_model(tmp_path):
    return empirical(tmp_path)


@pytest.fixture
def exponent_model():
    return exponent()


@pytest.mark.parametrize("fixture", ["empirical_model", "exponent_model"])
def test_json_round_trip(fixture, request, tmp_path):
    model = request.getfixturevalue(fixture)
    path = model.to_json(tmp_path / "model.json")
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp left
    back = CalibratedModel.from_json(path)
    eps = np.linspace(0, 1.5, 7)
    assert_allclose(back.predict(eps), model.predict(eps), rtol=1e-14)  # JSON keeps 17 digits
    assert_same(back.to_dict(), model.to_dict())  # pF ↔ F scaling: equal to the last bits
    assert back.geometry == model.geometry and back.strain_range == model.strain_range


def test_file_speaks_field_units(empirical_model, tmp_path):
    obj = json.loads(empirical_model.to_json(tmp_path / "m.json").read_text())
    assert obj["c0_pf"] == pytest.approx(50.0)
    assert obj["geometry"] == pytest.approx(
        {"length_mm": 100, "width_mm": 10, "thickness_mm": 0.6, "eps_r": 3.4}
    )
    assert obj["parameters"]["nu_w"]["coefficients"] == pytest.approx([0.30, 0.06])
    assert obj["valid_strain_range"] == {"min": 0.0, "max": 1.5}


def test_transition_parameters_round_trip(tmp_path):
    params = {"nu_w": NU_W, "nu_t": NU_T, "length": 0.025, "transition_length": 0.005}
    model = CalibratedModel.from_fit("quarter", "empirical", 10e-12, params, (0.0, 1.5))
    obj = model.to_dict()
    assert obj["parameters"]["length_mm"] == pytest.approx(25.0)
    back = CalibratedModel.from_json(model.to_json(tmp_path / "q.json"))
    expected = cap.transition_area(1.5, 10e-12, 0.025, 0.005, nu_w=NU_W, nu_t=NU_T)
    assert back.predict(1.5) == pytest.approx(expected, rel=1e-12)


def test_to_json_replaces_existing(exponent_model, tmp_path):
    path = tmp_path / "m.json"
    path.write_text("old")
    exponent_model.to_json(path)
    assert json.loads(path.read_text())["design"] == "half-length"


TRIALS = {"space": "ln_c", "sigma_within": 0.0024, "sigma_between": 0.0019, "dof": 35.7,
          "trials": 10, "drift": {"per_trial": -5.3e-4, "stderr": 1.5e-4, "p_value": 0.0074},
          "random_walk": None}  # fmt: skip


def test_trial_scatter_round_trips_and_an_older_file_reads_without_it(exponent_model, tmp_path):
    """The optional key of schema 2: written, read back; a schema-2 file without it (an
    older stretchcap's) reads with trial_scatter None and the interval of residual_scatter."""
    import dataclasses

    ts = {k: v for k, v in TRIALS.items() if k != "space"}
    scatter = {"sigma": 0.003, "dof": 77}
    model = dataclasses.replace(exponent_model, residual_scatter=scatter, trial_scatter=ts)
    obj = json.loads(model.to_json(tmp_path / "m.json").read_text())
    assert obj["schema_version"] == 5 and obj["trial_scatter"] == TRIALS
    back = CalibratedModel.from_json(tmp_path / "m.json")
    assert back.trial_scatter == ts and back.scatter_of_a_reading[1] == pytest.approx(35.7)
    no_drift = dataclasses.replace(model, trial_scatter={**ts, "drift": None})
    assert CalibratedModel.from_dict(no_drift.to_dict()).trial_scatter["drift"] is None
    del obj["trial_scatter"]
    older = CalibratedModel.from_json(write_json(tmp_path, obj))
    assert older.trial_scatter is None and older.scatter_of_a_reading == (0.003, 77.0)
    plain = dataclasses.replace(model, trial_scatter=None)
    c = np.array([70e-12, 90e-12])
    assert_allclose(older.prediction_interval(c), plain.prediction_interval(c), rtol=1e-15)
    # the drift a reading at a trial needs is in the key: (K + 1)/2 = 5.5 the mean trial
    shift, v = back.trial_drift(20)
    assert shift == pytest.approx(-5.3e-4 * 14.5) and v == pytest.approx((1.5e-4 * 14.5) ** 2)
    for m in (older, CalibratedModel.from_dict(no_drift.to_dict())):  # no drift: no change
        at, base = m.strain(c, trial=20), m.strain(c)
        assert_allclose(at.prediction_upper, base.prediction_upper, rtol=1e-15)
        assert list(at.flags) == list(base.flags)


@pytest.mark.parametrize(
    "change, key",
    [
        ({"schema_version": 6}, "schema_version"),
        ({"c0_pf": -1}, "c0"),
        ({"c0_pf": "50"}, "c0_pf"),
        ({"model": "magic"}, "magic"),
        ({"valid_strain_range": [0, 1]}, "valid_strain_range"),
        ({"valid_strain_range": {"min": 1, "max": 0}}, "strain_range"),
        ({"parameters": {"nu_w": {"coefficients": ["x"]}}}, "parameters.nu_w"),
        ({"parameters": {"nu_w": [0.3]}}, "parameters.nu_w"),
        ({"geometry": {"width": 0.01}}, "geometry.width"),
        ({"draws": [{"exponent": ["a"]}]}, "draws[0].exponent"),
    ],
)
def test_from_json_refuses_bad_values(exponent_model, tmp_path, change, key):
    obj = {**exponent_model.to_dict(), **change}
    path = write_json(tmp_path, obj)
    with pytest.raises(InputFileError, match=re.escape(key)) as info:
        CalibratedModel.from_json(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    "key", ["schema_version", "c0_pf", "model", "parameters", "valid_strain_range"]
)
def test_from_json_names_a_missing_key(exponent_model, tmp_path, key):
    obj = exponent_model.to_dict()
    del obj[key]
    with pytest.raises(InputFileError, match=f"key '{key}': missing"):
        CalibratedModel.from_json(write_json(tmp_path, obj))


def test_from_json_not_json(tmp_path):
    with pytest.raises(InputFileError, match=r"bad.json, line 2: not JSON"):
        CalibratedModel.from_json(write_json(tmp_path, '{\n "a": }'))
    with pytest.raises(InputFileError, match="expected a JSON object"):
        CalibratedModel.from_json(write_json(tmp_path, "[1, 2]"))


def test_plain_data_round_trip(exponent_model):
    """The schema alone: a file's object → SI record → the same object (no CalibratedModel)."""
    obj = exponent_model.to_dict()
    record = model_file.from_file_dict(obj, "m.json")
    assert record["c0"] == pytest.approx(exponent_model.c0, rel=4e-16)  # pF → F: last bits
    assert len(record["draws"]) == len(exponent_model.draws) == 50
    assert_same(model_file.to_file_dict(record), obj)


def test_model_file_does_not_import_calibration():
    code = "import sys, stretchcap.io.model_file; print('stretchcap.calibration' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_scatter_and_branches_round_trip(exponent_model, tmp_path):
    """Schema 2's keys: residual_scatter, branch, branches (each a model) survive the file."""
    subs = [
        CalibratedModel(f"{exponent_model.design}-{b}", exponent_model.model, c0,
                        exponent_model.parameters, (0.0, 1.5),
                        residual_scatter={"sigma": 0.004, "dof": 20})
        for b, c0 in (("loading", 50e-12), ("unloading", 49e-12))
    ]  # fmt: skip
    import dataclasses

    model = dataclasses.replace(
        exponent_model, residual_scatter={"sigma": 0.005, "dof": 40}, branch="both"
    ).with_branches(*subs)
    back = CalibratedModel.from_json(model.to_json(tmp_path / "m.json"))
    obj = json.loads((tmp_path / "m.json").read_text())
    assert obj["schema_version"] == 5 and obj["residual_scatter"]["space"] == "ln_c"
    assert back.residual_scatter == {"sigma": 0.005, "dof": 40} and back.branch == "both"
    assert back.for_branch("unloading").c0 == pytest.approx(49e-12, rel=1e-15)
    assert back.for_branch("loading").branch == "loading"
    assert_same(back.to_dict(), model.to_dict())


@pytest.mark.parametrize(
    "change, key",
    [
        (
            {"residual_scatter": {"space": "strain", "sigma": 0.1, "dof": 3}},
            "residual_scatter.space",
        ),
        ({"residual_scatter": {"space": "ln_c", "sigma": -1, "dof": 3}}, "residual_scatter.sigma"),
        ({"residual_scatter": {"space": "ln_c", "sigma": 0.1, "dof": 0}}, "residual_scatter.dof"),
        ({"residual_scatter": {"sigma": 0.1, "dof": 3}}, "residual_scatter.space"),
        ({"trial_scatter": {"space": "ln_c"}}, "trial_scatter.sigma_within"),
        ({"trial_scatter": {**TRIALS, "dof": 0.5}}, "trial_scatter.dof"),
        ({"trial_scatter": {**TRIALS, "trials": 2.5}}, "trial_scatter.trials"),
        ({"trial_scatter": {**TRIALS, "sigma_between": "x"}}, "trial_scatter.sigma_between"),
        ({"trial_scatter": {**TRIALS, "drift": {"per_trial": 1.0}}}, "trial_scatter.drift.stderr"),
        ({"trial_scatter": {**TRIALS, "space": "strain"}}, "trial_scatter.space"),
        ({"branch": "sideways"}, "branch"),
        ({"branches": {"loading": {}}}, "branches"),
        ({"branches": {"loading": {}, "unloading": {}}}, "branches.loading.design"),
    ],
)
def test_schema_2_keys_refused_by_key(exponent_model, tmp_path, change, key):
    path = write_json(tmp_path, {**exponent_model.to_dict(), **change})
    with pytest.raises(InputFileError, match=re.escape(key)):
        CalibratedModel.from_json(path)


def test_version_1_file_reads(exponent_model, tmp_path):
    obj = exponent_model.to_dict()
    for key in ("residual_scatter", "branch", "branches"):
        del obj[key]
    back = CalibratedModel.from_json(write_json(tmp_path, {**obj, "schema_version": 1}))
    assert back.schema_version == 5 and back.residual_scatter is None and back.branches is None


# ---------------------------------------------------------------------------------------------
# bands that say what they rest on (issue "honest uncertainty", item 3)


def test_band_from_one_sample_is_flagged_and_never_a_band_of_zero_width(empirical_model, tmp_path):
    import dataclasses

    from stretchcap.calibration import FLAG_BAND_ONE_SAMPLE

    c = np.array([60e-12, 80e-12])
    one = dataclasses.replace(empirical_model, draws=None, band_flags=(FLAG_BAND_ONE_SAMPLE,))
    r = one.strain(c)
    assert np.all(np.isnan(r.lower)) and np.all(np.isnan(r.upper))  # no band, not lower = upper
    assert np.all(np.isfinite(r.strain)) and list(r.flags) == [FLAG_BAND_ONE_SAMPLE] * 2
    # the unflagged model without draws reads the covariance band: finite and wider than 0
    plain = dataclasses.replace(empirical_model, draws=None).strain(c)
    assert np.all(plain.upper > plain.lower)
    # a flag joins the others, and a reading outside the range keeps its own flag
    hi = one.strain(np.array([1e-9]))
    assert hi.flags[0].endswith(";" + FLAG_BAND_ONE_SAMPLE)
    # the model file: written, read back; an older file (version 2) reads with no flag
    obj = json.loads(one.to_json(tmp_path / "m.json").read_text())
    assert obj["schema_version"] == 5 and obj["band_flags"] == [FLAG_BAND_ONE_SAMPLE]
    back = CalibratedModel.from_json(tmp_path / "m.json")
    assert back.band_flags == (FLAG_BAND_ONE_SAMPLE,)
    del obj["band_flags"]
    obj["schema_version"] = 2
    assert CalibratedModel.from_json(write_json(tmp_path, obj)).band_flags == ()
    obj["band_flags"] = ["band-from-no-sample"]
    with pytest.raises(InputFileError, match="band_flags"):
        CalibratedModel.from_json(write_json(tmp_path, obj))


# --- trust round two (issue 24): a model file's values held to what a calibration can be ---


def _strain_cli(capsys, path):
    """``strain --model-file path --capacitance-pf 60``: (exit code, stderr)."""
    from stretchcap.cli import main

    code = main(["strain", "--model-file", str(path), "--capacitance-pf", "60"])
    return code, capsys.readouterr().err


def _with_nu_w(model, tmp_path, **fields):
    obj = model.to_dict()
    obj["parameters"]["nu_w"] = {**obj["parameters"]["nu_w"], **fields}
    return write_json(tmp_path, obj)


@pytest.mark.parametrize(
    "fields, key, words",
    [
        ({"coefficients": ["0.3", "x"]}, "parameters.nu_w.coefficients[0]", "'0.3' is not a"),
        ({"coefficients": [0.1] * 5000}, "parameters.nu_w.coefficients", "5000 coefficients"),
        ({"coefficients": []}, "parameters.nu_w.coefficients", "0 coefficients"),
        ({"definition": "foo"}, "parameters.nu_w.definition", "'foo': expected hencky or cauchy"),
        ({"n": -1}, "parameters.nu_w.n", "-1: expected a whole number >= 0"),
        ({"n": 2.5}, "parameters.nu_w.n", "2.5: expected a whole number"),
        ({"strain_range": [0, "x"]}, "parameters.nu_w.strain_range[1]", "'x' is not a"),
        ({"coefficients": [1e308, 0.06]}, "parameters.nu_w", "ν_w = 1e+308 at strain = 0"),
        (
            {"coefficients": [-50.0], "covariance": None, "stderr": None},
            "parameters.nu_w",
            "-10 <= ν_w <= 10",
        ),
        ({"strain_range": [1.5, 0]}, "parameters.nu_w.strain_range", "min 1.5 is above max 0"),
        ({"stderr": ["0.01", 0.006]}, "parameters.nu_w.stderr[0]", "'0.01' is not a finite"),
        ({"stderr": "0.01"}, "parameters.nu_w.stderr", "'0.01': expected null or a list of 2"),
        ({"stderr": [0.01]}, "parameters.nu_w.stderr", "1 numbers: expected null or a list"),
        ({"stderr": [0.01, -0.006]}, "parameters.nu_w.stderr[1]", "-0.006: a standard error"),
    ],
)
def test_a_bad_curve_is_refused_naming_its_field(
    capsys, empirical_model, tmp_path, fields, key, words
):
    code, err = _strain_cli(capsys, _with_nu_w(empirical_model, tmp_path, **fields))
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"stretchcap: error: {tmp_path / 'bad.json'}: key '{key}': "), err
    assert words in err and "{" not in err  # the field named, no dict dumped


def test_an_unusual_ratio_is_noted_naming_the_key(capsys, empirical_model, tmp_path):
    code, err = _strain_cli(
        capsys,
        _with_nu_w(empirical_model, tmp_path, coefficients=[-5.0], covariance=None, stderr=None),
    )
    assert code == 0, err
    assert "stretchcap: note: " in err and "key 'parameters.nu_w': ν_w = -5 at strain = 0" in err


@pytest.mark.parametrize(
    "change, key, words",
    [
        ({"c0_pf": -50}, "c0_pf", "-50 pF: the capacitance at rest must be > 0"),
        ({"c0_pf": 5e-11}, "c0_pf", "5e-11 pF: below 0.001 pF"),
        ({"valid_strain_range": {"min": 0, "max": 1e308}}, "valid_strain_range.max", "1e+308"),
        ({"valid_strain_range": {"min": -5, "max": 1}}, "valid_strain_range.min", "-5: a strain"),
    ],
)
def test_implausible_values_are_refused_as_written(
    capsys, empirical_model, tmp_path, change, key, words
):
    code, err = _strain_cli(capsys, write_json(tmp_path, {**empirical_model.to_dict(), **change}))
    assert code == 2 and err.count("\n") == 1, err
    assert f"bad.json: key '{key}': {words}" in err


def test_a_key_given_twice_is_refused(capsys, empirical_model, tmp_path):
    text = json.dumps(empirical_model.to_dict()).replace('"c0_pf": ', '"c0_pf": 1e9, "c0_pf": ', 1)
    code, err = _strain_cli(capsys, write_json(tmp_path, text))
    assert code == 2 and "bad.json: key 'c0_pf' appears twice in one object" in err, err


WALK = {"increment_variance": 1e-6, "mean_variance": 2e-6, "offset_variance": 1.5e-6,
        "offsets": [1e-3, -1e-3, 0.0, 2e-3, -2e-3]}  # fmt: skip


@pytest.mark.parametrize(
    "walk, words",
    [
        ({"offset_variance": 2.5e-6}, "2.5e-06 is above mean_variance 2e-06"),
        ({"mean_variance": "2e-6"}, None),
    ],
)
def test_a_trial_walk_that_contradicts_itself_is_refused(
    capsys, empirical_model, tmp_path, walk, words
):
    """τ_u² = w less the readings' own part (>= 0), so τ_u² > w is a negative white part;
    a variance written as text is no number. The walk as calibrate writes it reads."""
    import dataclasses

    ts = {k: v for k, v in TRIALS.items() if k != "space"}
    good = dataclasses.replace(
        empirical_model, trial_scatter={**ts, "trials": 5, "random_walk": WALK}
    )
    obj = good.to_dict()
    assert _strain_cli(capsys, write_json(tmp_path, obj))[0] == 0
    obj["trial_scatter"]["random_walk"].update(walk)
    code, err = _strain_cli(capsys, write_json(tmp_path, obj))
    key = f"trial_scatter.random_walk.{next(iter(walk))}"
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"stretchcap: error: {tmp_path / 'bad.json'}: key '{key}': "), err
    assert (words or "'2e-6' is not a finite number") in err
