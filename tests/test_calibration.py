"""The calibrated model: construction, readings with a band, strain --model-file; calibrate()."""

import hashlib
import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from _calibrated import NU_T, NU_W, empirical, exponent, run
from _shared import shared_data
from stretchcap import capacitance as cap
from stretchcap.calibration import (
    FLAG_OUT_OF_RANGE,
    FLAG_OUTSIDE,
    SCHEMA_VERSION,
    CalibratedModel,
    branch_labels,
    calibrate,
    read_calibration_data,
    strain_from_model_file,
)
from stretchcap.calibration.deployment import walk_forecast
from stretchcap.errors import InputFileError, StretchcapError

C0 = 50e-12
N_TRUE = (1.32, -0.06)  # n(ε) = 1 − ν_w + ν_t of the paper's ratios: 1.32 − 0.10 ε (ours: −0.06)


@pytest.fixture
def empirical_model(tmp_path):
    return empirical(tmp_path)


@pytest.fixture
def exponent_model():
    return exponent()


# --- the model ------------------------------------------------------------------------------


def test_from_fit_fills_provenance(empirical_model, tmp_path):
    prov = empirical_model.provenance
    expected = hashlib.sha256((tmp_path / "campaign.csv").read_bytes()).hexdigest()
    assert prov["inputs"] == [{"path": str(tmp_path / "campaign.csv"), "sha256": expected}]
    assert prov["stretchcap_version"] and prov["created"].endswith("+00:00")
    assert prov["command"] == "stretchcap analyze campaign"
    assert empirical_model.schema_version == SCHEMA_VERSION == 5


def test_constructor_refuses_parameters_the_model_lacks():
    with pytest.raises(StretchcapError, match="exponent"):
        CalibratedModel.from_fit("x", "isotropic", C0, {"exponent": (1.0,)}, (0, 1))
    with pytest.raises(StretchcapError, match="c0"):
        CalibratedModel.from_fit("x", "isotropic", 0.0, {}, (0, 1))


# --- readings ----------------------------------------------------------------------------


@pytest.mark.parametrize("kind", [float, np.array, pd.Series])
def test_strain_returns_the_kind_given(exponent_model, kind):
    eps = [0.1, 0.7, 1.4]
    c = exponent_model.predict(np.array(eps))
    given = float(c[1]) if kind is float else kind(c)
    r = exponent_model.strain(given)
    assert type(r.strain) is type(given) and type(r.lower) is type(given)
    # strain_from_capacitance is exact to 1e-10 in strain (its docstring; tested there)
    assert_allclose(np.asarray(r.strain), eps[1] if kind is float else eps, atol=1e-10)
    assert np.all(np.asarray(r.lower) < np.asarray(r.strain))
    assert np.all(np.asarray(r.strain) < np.asarray(r.upper))


def test_flags(exponent_model):
    c = np.array([exponent_model.predict(0.5), exponent_model.predict(1.6), 1e-15, np.nan])
    r = exponent_model.strain(c)
    assert list(r.flags) == ["", FLAG_OUTSIDE, FLAG_OUT_OF_RANGE, FLAG_OUT_OF_RANGE]
    assert np.isnan(r.strain[2]) and np.isnan(r.upper[3])
    assert exponent_model.strain(float(c[0])).flags == ""


def test_out_of_range_readings_are_flagged_with_a_prediction_interval(tmp_path, capsys):
    """A model with draws and a residual scatter (a prediction interval) reads a reading
    beyond its curve, a zero and a NaN as out-of-range rows with NaN bounds, and the
    others as they read alone; the command exits 0 (it once stopped at the first such
    reading with "strain[1] = nan is not a finite number", and live at the first reading
    of an open sensor)."""
    from stretchcap.cli import main

    rng = np.random.default_rng(3)
    eps = np.linspace(0, 1.5, 31)
    truth = cap.predict(eps, "effective-exponent", c0=C0, exponent=N_TRUE)
    model = calibrate(eps, truth * np.exp(rng.normal(0, 0.01, eps.size)), n_boot=50, seed=1)
    assert model.residual_scatter is not None and model.draws
    c = np.array([model.predict(0.5), 1e-15, np.nan, 1e-6, model.predict(1.0)])
    r = model.strain(c)
    assert list(r.flags) == ["", FLAG_OUT_OF_RANGE, FLAG_OUT_OF_RANGE, FLAG_OUT_OF_RANGE, ""]
    for bound in (r.lower, r.upper, r.prediction_lower, r.prediction_upper):
        assert np.isnan(bound[1:4]).all() and np.isfinite(bound[[0, 4]]).all()
    alone = model.strain(c[[0, 4]])
    assert_allclose(r.prediction_upper[[0, 4]], alone.prediction_upper, rtol=1e-14)
    from stretchcap.calibration import ReadingTable  # live's reader: the same for one reading

    assert ReadingTable(model).read(1e-15).flags == FLAG_OUT_OF_RANGE
    path = model.to_json(tmp_path / "m.json")
    code = main(["strain", "--model-file", str(path), "--format", "json", "80", "1e-6"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)["flags"] == ["", FLAG_OUT_OF_RANGE]


def test_band_from_draws_matches_their_spread(exponent_model):
    c = exponent_model.predict(1.0)
    r = exponent_model.strain(c)
    strains = [
        cap.strain_from_capacitance(c, "effective-exponent", c0=d["c0"], exponent=d["exponent"])
        for d in exponent_model.draws
    ]
    assert (r.lower, r.upper) == pytest.approx(
        tuple(np.percentile(strains, [2.5, 97.5])), rel=1e-12
    )


def test_band_from_covariance_is_seeded(empirical_model):
    c = empirical_model.predict(1.5)
    a, b = empirical_model.strain(c), CalibratedModel.from_dict(empirical_model.to_dict()).strain(c)
    assert (a.lower, a.upper) == (b.lower, b.upper)
    assert a.lower < 1.5 < a.upper
    # the strain error a ν error gives (Eq 5): δε ≈ (1+ε) ln(1+ε) δn / n_eff;
    # δn from the stated covariance at 150 % is sqrt(2·(1e-4 + 4e-5·1.5²)) ≈ 0.019
    dn = np.sqrt(2 * (1e-4 + 4e-5 * 1.5**2))
    n_eff = (
        cap.local_gauge_factor(1.5, "empirical", nu_w=NU_W, nu_t=NU_T)
        * 2.5
        / cap.predict(1.5, "empirical", c0=1.0, nu_w=NU_W, nu_t=NU_T)
    )
    expected = 1.96 * 2.5 * np.log(2.5) * dn / n_eff
    assert (a.upper - a.lower) / 2 == pytest.approx(expected, rel=0.25)  # 200 draws: ~10 % noise


def test_band_is_the_percentiles_of_the_draws(exponent_model):
    """The band's 2.5th and 97.5th percentiles (stretchcap._arrays.nan_percentiles, which
    keeps numpy.ma off the reading path) are numpy's nanpercentile of the draws' strains,
    to rounding; NaN draws (a reading outside a draw's branch) are left out as numpy does."""
    from stretchcap._arrays import nan_percentiles

    c = cap.predict(
        np.array([0.0, 0.3, 1.0, 1.5]),
        exponent_model.model,
        c0=exponent_model.c0,
        **exponent_model.parameters,
    )
    sets = [{"c0": c0, **p} for c0, p in exponent_model._band_parameters]
    stack = cap.strains_of_parameter_sets(c, exponent_model.model, sets)
    reading = exponent_model.strain(c)
    expected = np.nanpercentile(stack, [2.5, 97.5], axis=0)
    assert_allclose([reading.lower, reading.upper], expected, rtol=1e-14, atol=1e-16)
    rng = np.random.default_rng(0)
    values = rng.normal(size=(37, 6))
    values[rng.random(values.shape) < 0.3] = np.nan
    values[:, 0] = np.nan  # a column without values
    values[1:, 1] = np.nan  # one value
    q = [0, 2.5, 50, 97.5, 100]
    with pytest.warns(RuntimeWarning):  # numpy warns of the all-NaN column
        expected = np.nanpercentile(values, q, axis=0)
    assert_allclose(nan_percentiles(values, q), expected, rtol=1e-14, atol=1e-15)


def test_band_is_zero_without_uncertainty():
    model = CalibratedModel.from_fit("x", "isotropic", C0, {}, (0, 1))
    r = model.strain(np.array([60e-12]))
    assert r.lower == r.strain == r.upper == pytest.approx(0.2)


# --- strain --model-file --------------------------------------------------------------------


@pytest.fixture
def model_file(exponent_model, tmp_path):
    return exponent_model.to_json(tmp_path / "model-half-length.json")


@pytest.mark.parametrize(
    "text, factor",
    [
        ("time_s,capacitance_pf\n{0},{p0}\n{1},{p1}\n", 1.0),
        ("time_s,capacitance_f\n{0},{f0}\n{1},{f1}\n", 1.0),
        ("time_s,reading\n{0},{p0}\n{1},{p1}\n", 1.0),
    ],
)
def test_strain_from_model_file_columns(exponent_model, model_file, tmp_path, text, factor):
    c = exponent_model.predict(np.array([0.2, 0.9]))
    readings = tmp_path / "r.csv"
    readings.write_text(text.format(0.0, 0.5, p0=c[0] * 1e12, p1=c[1] * 1e12, f0=c[0], f1=c[1]))
    columns, extra = strain_from_model_file(model_file, readings)
    assert list(columns) == [
        "time_s",
        "capacitance_pf",
        "strain",
        "strain_lower",
        "strain_upper",
        "prediction_lower",
        "prediction_upper",
        "flags",
    ]
    assert_allclose(columns["time_s"], [0.0, 0.5])
    assert_allclose(columns["strain"], [0.2, 0.9], atol=1e-10)  # exact inverse (see above)
    assert extra["design"] == "half-length" and extra["valid_strain_range"] == [0.0, 1.5]


def test_strain_from_model_file_headerless_and_values(exponent_model, model_file, tmp_path):
    readings = tmp_path / "r.csv"
    readings.write_text("50\n75\n")
    columns, _ = strain_from_model_file(model_file, readings)
    assert list(columns) == [
        "capacitance_pf",
        "strain",
        "strain_lower",
        "strain_upper",
        "prediction_lower",
        "prediction_upper",
        "flags",
    ]
    assert_allclose(columns["capacitance_pf"], [50, 75])
    columns2, _ = strain_from_model_file(model_file, values_pf=(50.0, 75.0))
    assert_allclose(columns2["strain"], columns["strain"])


@pytest.mark.parametrize(
    "text, match",
    [
        ("capacitance_pf\n50\nabc\n", r"r.csv, line 3: column 'capacitance_pf': 'abc'"),
        ("time_s,capacitance_pf\n0,50\n1,\n", r"r.csv, line 3: .*empty or 'nan' cell"),
        ("time_s,a,b\n0,50,1\n", r"r.csv, line 1: needs a column capacitance_pf"),
        ("capacitance_pf\n", r"r.csv, line 2: no data rows"),
        ("", r"r.csv: not a CSV table"),
    ],
)
def test_strain_from_model_file_bad_readings(model_file, tmp_path, text, match):
    readings = tmp_path / "r.csv"
    readings.write_text(text)
    with pytest.raises(InputFileError, match=match):
        strain_from_model_file(model_file, readings)


def test_cli_strain_model_file(capsys, exponent_model, model_file, tmp_path):
    readings = tmp_path / "r.csv"
    c = exponent_model.predict(np.array([0.5, 2.0])) * 1e12
    readings.write_text(f"capacitance_pf\n{c[0]}\n{c[1]}\n")
    code, out, err = run(capsys, "strain", "--model-file", model_file, readings, "--format", "json")
    assert code == 0, err
    obj = json.loads(out)
    assert_allclose(obj["strain"], [0.5, 2.0], atol=1e-10)
    assert obj["flags"] == ["", FLAG_OUTSIDE]
    assert obj["strain_lower"][0] < 0.5 < obj["strain_upper"][0]
    code, out, err = run(capsys, "strain", "--model-file", tmp_path / "r.csv")
    assert code == 2 and err.startswith("stretchcap: error: ") and err.count("\n") == 1


# --- calibrate() ----------------------------------------------------------------------------


def synthetic(noise=0.0, trials=4, seed=3):
    """Readings of an effective-exponent sensor at 0…150 %, ``trials`` passes, relative noise."""
    rng = np.random.default_rng(seed)
    eps = np.tile(np.linspace(0, 1.5, 16), trials)
    c = cap.predict(eps, "effective-exponent", c0=C0, exponent=N_TRUE)
    c = c * np.exp(rng.normal(0, noise, eps.size))
    return eps, c, np.repeat(np.arange(trials), 16)


def test_exact_data_recovers_the_exponent():
    eps, c, _ = synthetic()
    model = calibrate(eps, c, n_boot=0)
    assert model.model == "effective-exponent" and model.draws is None
    assert model.c0 == pytest.approx(C0, rel=1e-12)  # noise-free: least squares is exact
    assert_allclose(model.parameters["exponent"].coefficients, N_TRUE, atol=1e-12)
    assert model.strain_range == (0.0, 1.5)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-0.5, 0.5), min_size=1, max_size=3),
    st.floats(0.5, 2.0),
    st.floats(1e-12, 1e-9),
)
def test_noise_free_fit_is_exact(tail, n0, c0):
    coefs = (n0, *(0.2 * t for t in tail))
    eps = np.linspace(0, 1.0, 12)
    c = cap.predict(eps, "effective-exponent", c0=c0, exponent=coefs)
    grid = np.linspace(0, 1.0, 64)
    if not np.all(np.diff(np.polyval(coefs[::-1], grid) * np.log1p(grid)) > 0):
        # a capacitance that falls somewhere: no strain could be read back, so it is refused
        with pytest.raises(StretchcapError, match="does not rise with strain"):
            calibrate(eps, c, degree=len(coefs) - 1, n_boot=0)
        return
    model = calibrate(eps, c, degree=len(coefs) - 1, n_boot=0)
    # least squares on noise-free data: exact to rounding (condition number of the design)
    assert_allclose(model.parameters["exponent"].coefficients, coefs, atol=1e-8)
    assert model.c0 == pytest.approx(c0, rel=1e-9)


def test_given_c0_and_degree():
    eps, c, _ = synthetic()
    model = calibrate(eps, c, degree=2, c0=C0, n_boot=0)
    assert model.c0 == C0
    assert_allclose(model.parameters["exponent"].coefficients, (*N_TRUE, 0.0), atol=1e-12)


def test_noisy_fit_within_its_standard_errors():
    eps, c, groups = synthetic(noise=0.005)
    model = calibrate(eps, c, groups=groups, n_boot=100, seed=1)
    curve = model.parameters["exponent"]
    # a least-squares estimate lies within 4 standard errors of the truth (p ≈ 6e-5 each)
    assert np.all(np.abs(np.subtract(curve.coefficients, N_TRUE)) < 4 * np.array(curve.stderr))
    assert len(model.draws) == 100 and {"exponent", "c0"} == set(model.draws[0])
    r = model.strain(cap.predict(1.2, "effective-exponent", c0=C0, exponent=N_TRUE))
    assert r.lower < 1.2 < r.upper and r.flags == ""


def test_bootstrap_is_seeded_and_by_residuals_without_groups():
    eps, c, _ = synthetic(noise=0.005, trials=1)
    a = calibrate(eps, c, n_boot=20, seed=5)
    b = calibrate(eps, c, n_boot=20, seed=5)
    assert a.draws == b.draws and len(a.draws) == 20
    spread = np.std([d["exponent"][0] for d in a.draws])
    # the residual bootstrap's spread estimates the coefficient's standard error (20 draws: ±40 %)
    assert spread == pytest.approx(a.parameters["exponent"].stderr[0], rel=0.5)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"strain": [0, 0.5], "capacitance": [1e-11]}, "2 values but capacitance has 1"),
        (
            {"strain": [0, 0.5, 1, 1.5], "capacitance": [1e-11, -1, 2e-11, 3e-11]},
            r"capacitance\[1\]",
        ),
        ({"strain": [0, -1.5, 1, 1.5], "capacitance": [1e-11] * 4}, r"strain\[1\]"),
        ({"strain": [0, 0.5, 0.5, 0.5], "capacitance": [1e-11, 2e-11, 2e-11, 2e-11]}, "distinct"),
        ({"strain": [0, 0.5, 1, 1.5], "capacitance": [1e-11] * 4, "degree": -1}, "degree"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(StretchcapError, match=match):
        calibrate(**kwargs)


# --- files --------------------------------------------------------------------------------


def test_read_strain_and_length_csv(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("trial,strain,capacitance_pf\nA,0,50\nA,0.5,80\nB,0,51\n")
    d = read_calibration_data(f)
    assert_allclose(d.strain, [0, 0.5, 0]) and d.length0 is None
    assert_allclose(d.capacitance, [50e-12, 80e-12, 51e-12])
    assert list(d.groups) == ["A", "A", "B"]
    f.write_text("length_mm,capacitance_pf\n20,50\n30,80\n")
    assert_allclose(read_calibration_data(f).strain, [0, 0.5])  # L0: the smallest length
    d = read_calibration_data(f, length0=0.025)
    assert_allclose(d.strain, [-0.2, 0.2]) and d.length0 == 0.025 and d.groups is None


@pytest.mark.parametrize(
    "text, match",
    [
        ("strain,c\n0,1\n", r"line 1: needs a column capacitance_pf"),
        ("length,capacitance_pf\n0,1\n", r"line 1: needs a column strain or length_mm"),
        ("strain,capacitance_pf\n0,1\nx,2\n", r"line 3: column 'strain': 'x'"),
        ("length_mm,capacitance_pf\n0,1\n1,2\n", "must be > 0"),
    ],
)
def test_read_bad_csv(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(InputFileError, match=match):
        read_calibration_data(f)


def test_cli_calibrate(capsys, tmp_path):
    eps, c, groups = synthetic(noise=0.002)
    data = tmp_path / "sensor.csv"
    data.write_text(
        "trial,strain,capacitance_pf\n"
        + "".join(
            f"{g},{float(e)!r},{float(v) * 1e12!r}\n"
            for g, e, v in zip(groups, eps, c, strict=True)
        )
    )
    out = tmp_path / "model.json"
    code, stdout, err = run(
        capsys, "calibrate", data, "--out", out, "--bootstrap", "30", "--format", "json"
    )
    assert code == 0, err
    obj = json.loads(stdout)
    assert (
        obj["model"] == "effective-exponent"
        and obj["design"] == "sensor"
        and obj["out"] == str(out)
    )
    model = CalibratedModel.from_json(out)
    assert model.provenance["command"].startswith("stretchcap calibrate ")
    assert model.provenance["inputs"][0]["path"] == str(data) and len(model.draws) == 30
    code, _, err = run(capsys, "calibrate", data, "--out", out)
    assert code == 2 and "--force" in err and err.count("\n") == 1
    code, stdout, err = run(capsys, "calibrate", data, "--out", out, "--force", "--format", "csv")
    assert code == 0 and stdout.startswith("parameter,value,stderr\nc0_pf,")
    bad = tmp_path / "bad.csv"
    bad.write_text("strain,capacitance_pf\n0,50\n0.1,oops\n")
    code, _, err = run(capsys, "calibrate", bad)
    assert code == 2 and "bad.csv, line 3" in err


# --- the real StretchSense log ------------------------------------------------------------------


def _strain_errors(model_name, params, c0, strain, capacitance):
    read = cap.strain_from_capacitance(capacitance, model_name, errors="nan", c0=c0, **params)
    err = read - strain
    return float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err)))


def test_stretchsense_half_and_half(record_property):
    d = read_calibration_data(shared_data("stretchsense", "StretchTesting.csv"))
    trials = sorted(set(d.groups), key=lambda t: int(t[1:]))
    first = np.isin(d.groups, trials[: len(trials) // 2])  # calibrate on T1–T10, check on T11–T20
    model = calibrate(d.strain[first], d.capacitance[first], groups=d.groups[first], seed=0)
    test_eps, test_c = d.strain[~first], d.capacitance[~first]
    calibrated = _strain_errors(model.model, model.parameters, model.c0, test_eps, test_c)
    # the isotropic model (Eq 6) with its own least-squares C0 over the same calibration half
    c0_iso = float(np.exp(np.mean(np.log(d.capacitance[first]) - np.log1p(d.strain[first]))))
    isotropic = _strain_errors("isotropic", {}, c0_iso, test_eps, test_c)
    isotropic_same_c0 = _strain_errors("isotropic", {}, model.c0, test_eps, test_c)
    band = model.strain(test_c)
    covered = float(np.mean((band.lower <= test_eps) & (test_eps <= band.upper)))
    n = model.parameters["exponent"]
    # the figures this test checks, kept in the report (pytest --junitxml), never printed
    record_property("calibrated_exponent", list(n.coefficients))
    record_property("strain_error_rms_max_calibrated", calibrated)
    record_property("strain_error_rms_max_isotropic_own_c0", isotropic)
    record_property("strain_error_rms_max_isotropic_calibrated_c0", isotropic_same_c0)
    record_property("share_inside_95_band", covered)
    assert calibrated[0] < isotropic[0] and calibrated[1] < isotropic[1]
    assert calibrated[0] < isotropic_same_c0[0]


def _inside(reading, eps, prediction=True):
    lo, hi = (
        (reading.prediction_lower, reading.prediction_upper)
        if prediction
        else (reading.lower, reading.upper)
    )
    return float(np.mean((lo <= eps) & (eps <= hi)))


@pytest.fixture(scope="module")
def stretchsense_halves():
    """StretchSense calibrated on T1–T10 (both branches, one curve and one per branch)."""
    d = read_calibration_data(shared_data("stretchsense", "StretchTesting.csv"))
    number = np.array([int(t[1:]) for t in d.groups])
    first = number <= 10
    model = calibrate(
        d.strain[first],
        d.capacitance[first],
        groups=d.groups[first],
        seed=0,
        direction=d.direction[first],
    )
    return d, number, first, model


def test_stretchsense_prediction_interval(stretchsense_halves, tmp_path, record_property):
    """The prediction interval of one reading in a new trial, on T11–T20's 80 readings.

    Calibrated on T1–T10 (both branches), the model carries the scatter of the residuals of
    ln C within a trial (σ_w = 0.0024) and between trials (τ = 0.0019, the spread of the
    trials' offsets), σ = √(σ_w² + τ²) = 0.0030 with 36 degrees of freedom (Satterthwaite).
    Measured (report): 95 % prediction interval 64 % of T11–T20 (51 of 80; curve band 14 %);
    100 % of T11–T14 (32 readings), 40 % of T15–T20 (19 of 48); 94 % of the calibration
    half's own 80. The issue's goal (88–99 % of T11–T20) is NOT reached, and no interval
    estimated from T1–T10's scatter reaches it: from T15 the readings lie 0.006–0.011 below
    the T1–T10 curve on average (0.010–0.014 at 16 mm), where T1–T10's offsets spread by
    τ = 0.0019. What T1–T10 does show is a drift, −0.053 % of C per trial (± 0.015 %,
    p = 0.007): the model carries it and the model file's reading notes it.
    """
    d, number, first, model = stretchsense_halves
    test = ~first
    reading = model.strain(d.capacitance[test])
    covered = _inside(reading, d.strain[test])
    early = number[test] <= 14
    inside = (reading.prediction_lower <= d.strain[test]) & (
        d.strain[test] <= reading.prediction_upper
    )
    own = _inside(model.strain(d.capacitance[first]), d.strain[first])
    ts = model.trial_scatter
    record_property("share_of_T11_T20_inside_95_prediction", covered)
    record_property("share_of_T11_T14_inside_95_prediction", float(np.mean(inside[early])))
    record_property("share_of_T15_T20_inside_95_prediction", float(np.mean(inside[~early])))
    record_property("share_of_T1_T10_inside_95_prediction", own)
    record_property("trial_scatter", ts)
    assert test.sum() == 80 and model.residual_scatter["dof"] == 80 - 3
    assert ts["trials"] == 10 and ts["sigma_between"] > 0.5 * ts["sigma_within"]
    sigma, dof = model.scatter_of_a_reading
    assert sigma == pytest.approx(model.residual_scatter["sigma"], rel=0.02) and 20 < dof < 77
    assert ts["drift"]["per_trial"] == pytest.approx(-5.3e-4, rel=0.02)  # measured
    assert ts["drift"]["p_value"] < 0.01
    band = _inside(reading, d.strain[test], prediction=False)
    assert covered > 4 * band  # 64 % vs 14 % (measured)
    # in the calibration's own trials and before the drift, the interval holds its level:
    # 88–99 % (the binomial spread of 80 readings is 2.4 %, of 32 readings 3.9 %)
    assert 0.88 <= own <= 0.99
    assert np.mean(inside[early]) >= 0.88
    assert 0.55 <= covered <= 0.75  # measured 0.64: T15–T20 beyond T1–T10's trials (docstring)
    # the offsets of T15–T20's trials against the T1–T10 curve, beyond its trials' spread
    resid = np.log(d.capacitance) - np.log(model.predict(d.strain))
    late = [float(np.mean(resid[number == t])) for t in range(15, 21)]
    assert max(late) < -3 * ts["sigma_between"]
    _, extra = strain_from_model_file(model.to_json(tmp_path / "m.json"), values_pf=(260.0,))
    assert any(
        n.startswith("the calibration trials drift: ln C moves -0.0532 %") for n in extra["notes"]
    )


def test_prediction_interval_covers_readings_of_new_trials():
    """Trials with their own offsets (τ = 0.01 in ln C, σ_w = 0.003 within a trial): over
    20 calibrations on 8 trials each, the 95 % interval holds 95 % of the readings of 100 new
    trials each (within 0.93–0.97: the spread of the mean of 20 coverages, each of 100
    trials, is about 1 %); the residuals-only interval (t with n − p degrees of freedom)
    holds fewer, as its degrees of freedom ignore that the scatter is mostly that of 8 trials."""
    rng = np.random.default_rng(4)
    eps = np.tile(np.linspace(0, 1.5, 8), 8)
    trials = np.repeat(np.arange(8), 8)

    def readings(strain, groups, n_groups):
        offsets = rng.normal(0, 0.01, n_groups)[groups]
        c = cap.predict(strain, "effective-exponent", c0=C0, exponent=N_TRUE)
        return c * np.exp(offsets + rng.normal(0, 0.003, strain.size))

    new_eps = rng.uniform(0.05, 1.45, 1000)
    new_trials = np.repeat(np.arange(100), 10)
    shares, residual_only = [], []
    for _ in range(20):
        model = calibrate(eps, readings(eps, trials, 8), groups=trials, n_boot=50, seed=1)
        assert model.trial_scatter["trials"] == 8
        c = readings(new_eps, new_trials, 100)
        shares.append(_inside(model.strain(c), new_eps))
        import dataclasses

        plain = dataclasses.replace(model, trial_scatter=None)
        residual_only.append(_inside(plain.strain(c), new_eps))
    assert 0.93 <= np.mean(shares) <= 0.97
    assert np.mean(residual_only) < np.mean(shares)


@pytest.mark.slow  # about 25 s: 23 readings of the model file, 200 draws each
def test_stretchsense_branches_through_the_model_file(stretchsense_halves, tmp_path):
    """Loading-only vs branch-aware reading through the model file (issue 14 item 3).

    Measured on T11–T20's unloading readings: the loading model 1.49 % RMS strain error,
    the unloading model 1.26 %, as calibrate_branches measured
    (tests/test_calibration_branches.py); the top-level curve over both branches 1.37 %. Streams in time order (IN 10→16 mm then
    DE): loading only 1.34 %, --branch auto 1.22 %.
    """
    d, number, first, model = stretchsense_halves
    path = model.to_json(tmp_path / "m.json")
    test = ~first
    unload = test & (d.direction == "unloading")
    values = tuple(d.capacitance[unload] * 1e12)
    rms = {}
    for branch in ("loading", "unloading", None):
        cols, extra = strain_from_model_file(path, values_pf=values, branch=branch)
        rms[branch] = float(np.sqrt(np.mean((cols["strain"] - d.strain[unload]) ** 2)))
    assert extra["branch"] == "both" and [n[:29] for n in extra["notes"]] == [
        "the calibration trials drift:"
    ]  # T1–T10 drift (test_stretchsense_prediction_interval)
    # 1.49 % and 1.26 % (the cycles engineer's figures), to the digits they were given
    assert rms["loading"] == pytest.approx(0.0149, abs=5e-5)
    assert rms["unloading"] == pytest.approx(0.0126, abs=5e-5)
    assert rms["unloading"] < rms[None] < rms["loading"]
    errors = {"loading": [], "auto": []}
    for t in range(11, 21):
        rows = np.flatnonzero(number == t)
        up = rows[d.direction[rows] == "loading"]
        down = rows[d.direction[rows] == "unloading"][::-1]
        stream = np.r_[up, down]
        for branch in errors:
            cols, _ = strain_from_model_file(
                path, values_pf=tuple(d.capacitance[stream] * 1e12), branch=branch
            )
            errors[branch].append(cols["strain"] - d.strain[stream])
        # the 16 mm reading of DE often equals IN's: either branch (the same reading)
        assert list(cols["branch"][:4]) == ["loading"] * 4
        assert list(cols["branch"][5:]) == ["unloading"] * 3
    load, auto = (float(np.sqrt(np.mean(np.concatenate(e) ** 2))) for e in errors.values())
    assert auto == pytest.approx(0.0122, abs=5e-5) and load == pytest.approx(0.0134, abs=5e-5)


def test_prediction_interval_covers_new_readings():
    """Readings with a known scatter: the 95 % interval holds 95 % of fresh ones.

    σ = 0.01 in ln C about C0 (1+ε)^(1.32 − 0.06 ε); 2000 fresh readings, binomial spread
    0.5 %: within 0.93–0.97. The half-width in ln C is Student's t (scipy) times
    √(σ̂² + s_c²), checked at one reading to 1e-9.
    """
    import scipy.stats

    rng = np.random.default_rng(3)
    eps = np.tile(np.linspace(0, 1.5, 16), 10)
    truth = cap.predict(eps, "effective-exponent", c0=C0, exponent=N_TRUE)
    model = calibrate(eps, truth * np.exp(rng.normal(0, 0.01, eps.size)), n_boot=100, seed=1)
    assert model.residual_scatter["sigma"] == pytest.approx(0.01, rel=0.1)
    new = rng.uniform(0.05, 1.45, 2000)
    c = cap.predict(new, "effective-exponent", c0=C0, exponent=N_TRUE)
    c = c * np.exp(rng.normal(0, 0.01, new.size))
    assert 0.93 <= _inside(model.strain(c), new) <= 0.97
    one = model.strain(c[:1])
    e_hat = float(one.strain[0])
    ln_draws = [
        np.log(m)
        for m in (cap.predict(e_hat, model.model, c0=c0, **p) for c0, p in model._band_parameters)
    ]
    h = scipy.stats.t.ppf(0.975, model.residual_scatter["dof"]) * np.sqrt(
        model.residual_scatter["sigma"] ** 2 + np.var(ln_draws, ddof=1)
    )
    upper = model.exact_strain(c[:1] * np.exp(h))
    assert float(one.prediction_upper[0]) == pytest.approx(float(upper[0]), abs=1e-9)


def test_version_1_file_reads_without_prediction_interval(exponent_model, tmp_path):
    obj = exponent_model.to_dict()
    for key in ("residual_scatter", "branch", "branches"):
        obj.pop(key)
    obj["schema_version"] = 1
    path = tmp_path / "v1.json"
    path.write_text(json.dumps(obj))
    cols, extra = strain_from_model_file(path, values_pf=(60.0, 80.0))
    assert np.isnan(cols["prediction_lower"]).all() and np.isnan(cols["prediction_upper"]).all()
    assert np.isfinite(cols["strain_lower"]).all()
    assert extra["notes"] and "no prediction interval" in extra["notes"][0]
    assert extra["branch"] is None
    with pytest.raises(StretchcapError, match="has no branches"):
        strain_from_model_file(path, values_pf=(60.0,), branch="auto")


def test_calibrate_branches_and_directions():
    eps = np.r_[np.linspace(0, 1, 6), np.linspace(1, 0, 6)[1:]]
    c = cap.predict(eps, "effective-exponent", c0=C0, exponent=N_TRUE)
    c = c * np.where(np.arange(eps.size) > 5, 0.99, 1.0)  # unloading reads 1 % low
    d = np.r_[["loading"] * 6, ["unloading"] * 5]
    model = calibrate(eps, c, n_boot=0, direction=d)
    assert model.branch == "both" and model.branches["unloading"].branch == "unloading"
    assert model.for_branch("loading").exact_strain(c[3]) == pytest.approx(eps[3], abs=1e-9)
    only = calibrate(eps[:6], c[:6], n_boot=0, direction=d[:6])
    assert only.branch == "loading" and only.branches is None
    with pytest.raises(StretchcapError, match=r"direction\[0\] = 'up'"):
        calibrate(eps, c, n_boot=0, direction=["up"] * eps.size)
    with pytest.raises(StretchcapError, match="branch = 'sideways'"):
        model.for_branch("sideways")


def test_branch_labels_are_the_files_or_its_cycles(tmp_path):
    """A direction column, or cycles segmented per trial in file order (stretchcap.cycles) by
    branch_labels: the reader itself reads labels only."""
    eps = np.r_[np.linspace(0, 1, 11), np.linspace(1, 0, 11)[1:]]
    c = cap.predict(eps, "effective-exponent", c0=C0, exponent=N_TRUE) * 1e12
    rows = [f"T{t},{e:.4f},{v:.5f}" for t in (1, 2) for e, v in zip(eps, c, strict=True)]
    path = tmp_path / "cyc.csv"
    path.write_text("trial,strain,capacitance_pf\n" + "\n".join(rows) + "\n")
    d = read_calibration_data(path)
    assert d.direction is None  # no labels in the file
    labels = branch_labels(d)
    assert labels is not None
    assert set(labels[eps.argmax() + 1 : eps.size]) == {"unloading"}
    assert labels[1] == "loading"
    # the same cycles given as lengths: segmented on the lengths, the same labels
    lengths = tmp_path / "cyc-mm.csv"
    lengths.write_text(
        "trial,length_mm,capacitance_pf\n"
        + "\n".join(
            f"T{t},{20 * (1 + e):.4f},{v:.5f}" for t in (1, 2) for e, v in zip(eps, c, strict=True)
        )
        + "\n"
    )
    by_length = read_calibration_data(lengths)
    assert by_length.direction is None and by_length.length is not None
    assert list(branch_labels(by_length)) == list(labels)
    ramp = tmp_path / "ramp.csv"
    ramp.write_text("strain,capacitance_pf\n0,50\n0.5,70\n1,90\n1.5,110\n")
    assert read_calibration_data(ramp).direction is None
    assert branch_labels(read_calibration_data(ramp)) is None  # no complete cycle
    told = tmp_path / "told.csv"
    told.write_text("strain,capacitance_pf,direction\n0,50,loading\n1,90,unloading\n")
    assert list(read_calibration_data(told).direction) == ["loading", "unloading"]
    assert list(branch_labels(read_calibration_data(told))) == ["loading", "unloading"]
    told.write_text("strain,capacitance_pf,direction\n0,50,up\n")
    with pytest.raises(InputFileError, match=r"told.csv, line 2: direction 'up'"):
        read_calibration_data(told)


def test_t_quantile_matches_scipy():
    """The prediction interval's t quantile (Cornish–Fisher for ν ≥ 10, SciPy below):
    within 1e-5 relative of scipy.stats.t.ppf at p = 0.975, 3e-5 up to p = 0.995."""
    import scipy.stats

    from stretchcap.calibration.model import _t_quantile

    for dof in [2, 5, 9, 10, 12, 30, 78, 500, 10_000]:
        exact = scipy.stats.t.ppf(0.975, dof)
        assert abs(_t_quantile(dof, 0.975) / exact - 1) < 1e-5
        assert abs(_t_quantile(dof, 0.995) / scipy.stats.t.ppf(0.995, dof) - 1) < 3e-5


# --- the drift-aware prediction (issue 12 item 2, a reading's trial) ------------------------


def test_stretchsense_drift_aware_prediction_interval(stretchsense_halves, record_property):
    """Each of T11–T20's 80 readings read at its own trial (T11 is trial 11 of T1–T10's count).

    Calibrated on T1–T10 (both branches, one curve): the trials' offsets forecast by their
    line and random walk (stretchcap.calibration.deployment, Eq D1; the line −0.053 % of C
    per trial ± 0.015 %) shift the curve by −0.19 % (T11), −0.43 % (T15) and −0.73 % (T20)
    in ln C and widen the interval by the forecast's u = 0.15, 0.36 and 0.59 %. Measured
    (report): the 95 % prediction interval, at the probabilities the parametric bootstrap
    calibrates, holds 98.75 % of the 80 readings (79; every trial 8 of 8 but T16 7), the
    issue's goal ≥ 90 % (it was 76 with Satterthwaite's t and the walk's moments, 71,
    88.75 %, with the straight line alone). Without the trial it holds 64 %
    (test_stretchsense_prediction_interval). The calibration's own 80 readings at their
    own trials: 97.5 %. Each branch read by its own model at its trial: loading 40 of 40,
    unloading 40 of 40.
    """
    d, number, first, model = stretchsense_halves
    test = ~first
    reading = model.strain(d.capacitance[test], trial=number[test])
    eps = d.strain[test]
    inside = (reading.prediction_lower <= eps) & (eps <= reading.prediction_upper)
    per_trial = {t: float(np.mean(inside[number[test] == t])) for t in range(11, 21)}
    own = model.strain(d.capacitance[first], trial=number[first])
    record_property("share_of_T11_T20_inside_drift_aware_95_prediction", float(inside.mean()))
    record_property("share_per_trial_T11_T20", per_trial)
    record_property("share_of_T1_T10_inside_at_own_trials", _inside(own, d.strain[first]))
    branches = {}
    for b in ("loading", "unloading"):
        rows = test & (d.direction == b)
        r = model.for_branch(b).strain(d.capacitance[rows], trial=number[rows])
        branches[b] = int(
            np.sum((r.prediction_lower <= d.strain[rows]) & (d.strain[rows] <= r.prediction_upper))
        )
    record_property("readings_of_40_inside_per_branch_model", branches)
    assert branches == {"loading": 40, "unloading": 40}  # measured (docstring)
    assert inside.sum() == 79  # measured: 98.75 %
    assert inside.mean() >= 0.90  # the goal
    assert 0.88 <= _inside(own, d.strain[first]) <= 0.99
    assert all(f.endswith("drift-extrapolated") for f in reading.flags)
    assert not any("drift" in f for f in own.flags)  # trials 1–10 are the calibration's
    # the shift: the curve moved by the forecast offset of the trial, from the trial means
    walk = model.trial_scatter["random_walk"]
    shift, _ = walk_forecast(
        walk["offsets"], walk["mean_variance"], walk["increment_variance"], number[test]
    )
    c = d.capacitance[test]
    assert_allclose(
        model.exact_strain(c, trial=number[test]),
        model.exact_strain(c * np.exp(-shift)),
        rtol=1e-12,
    )


def _drifting_readings(rng, strain, trial, drift, tau=0.0012, sigma_w=0.0024):
    """Readings of trials 1, 2, … with a linear drift of ln C per trial, a random offset per
    trial (τ) and scatter within it (σ_w): StretchSense's sizes (test above)."""
    numbers = np.unique(trial)
    offsets = dict(zip(numbers.tolist(), rng.normal(0, tau, numbers.size), strict=True))
    u = np.array([offsets[t] for t in trial.tolist()])
    c = cap.predict(strain, "effective-exponent", c0=C0, exponent=N_TRUE)
    return c * np.exp(drift * trial + u + rng.normal(0, sigma_w, strain.size))


@pytest.mark.parametrize(("drift", "low", "high"), [(-5e-4, 0.95, 0.99), (0.0, 0.915, 0.985)])
def test_drift_aware_interval_covers_new_trials(drift, low, high):
    """A sensor whose ln C drifts linearly over its trials (−0.05 % per trial, StretchSense's
    T1–T10, or none): 20 calibrations on trials 1–10 (8 readings each), each checked on 200
    readings of trials 11–20 read at their trial.

    Measured: with the drift, 97.1 % (standard error of the mean of 20 coverages 0.6 %);
    the interval without the trial 66 %. Without a drift, 97.0 % against 93.6 % without the
    trial: above 95 % as in the Monte-Carlo gate of tests/test_deployment.py (96.4–96.6 %
    on 200 deployments), the model also carrying a random walk of the trials' offsets that
    10 trials cannot rule out (REML's estimate is positive in about 45 % of them), whose
    variance grows with the trials since the calibration.
    """
    rng = np.random.default_rng(7)
    eps, trials = np.tile(np.linspace(0, 1.5, 8), 10), np.repeat(np.arange(1, 11), 8)
    aware, plain = [], []
    for _ in range(20):
        model = calibrate(
            eps, _drifting_readings(rng, eps, trials, drift), groups=trials, n_boot=50, seed=1
        )
        new_trials = np.repeat(np.arange(11, 21), 20)
        new = rng.uniform(0.05, 1.45, new_trials.size)
        c = _drifting_readings(rng, new, new_trials, drift)
        aware.append(_inside(model.strain(c, trial=new_trials), new))
        plain.append(_inside(model.strain(c), new))
    assert low <= np.mean(aware) <= high
    if drift:
        assert np.mean(plain) < 0.8


def test_trial_without_drift_changes_only_the_trends_variance():
    """A model (as a file before schema 5 has it: no random walk) whose drift is exactly 0
    (± its standard error): the trial moves no strain; the interval's half-width in ln C is
    Student's t (scipy) with Satterthwaite's degrees of freedom times
    √(σ_w² + τ² + (N − N̄)² s_b² + s_c²), checked at one reading to 1e-9."""
    import dataclasses

    import scipy.stats

    rng = np.random.default_rng(8)
    eps, trials = np.tile(np.linspace(0, 1.5, 8), 10), np.repeat(np.arange(1, 11), 8)
    model = calibrate(
        eps, _drifting_readings(rng, eps, trials, 0.0), groups=trials, n_boot=50, seed=1
    )
    ts = dict(model.trial_scatter)
    ts["drift"], ts["random_walk"] = {**ts["drift"], "per_trial": 0.0}, None
    flat = dataclasses.replace(model, trial_scatter=ts)
    c = cap.predict(np.array([0.7]), "effective-exponent", c0=C0, exponent=N_TRUE)
    at = flat.strain(c, trial=30)
    assert_allclose(at.strain, flat.strain(c).strain, rtol=1e-15)
    assert_allclose([at.lower, at.upper], [flat.strain(c).lower, flat.strain(c).upper])
    assert at.flags[0] == "drift-extrapolated"
    s2 = ts["sigma_within"] ** 2 + ts["sigma_between"] ** 2
    v = ((30 - 5.5) * ts["drift"]["stderr"]) ** 2
    dof = (s2 + v) ** 2 / (s2**2 / ts["dof"] + v**2 / 8)
    ln_draws = [
        np.log(cap.predict(float(at.strain[0]), flat.model, c0=c0, **p))
        for c0, p in flat._band_parameters
    ]
    h = scipy.stats.t.ppf(0.975, dof) * np.sqrt(s2 + v + np.var(ln_draws, ddof=1))
    assert float(at.prediction_upper[0]) == pytest.approx(
        float(flat.exact_strain(c * np.exp(h))[0]), abs=1e-9
    )
    assert float(at.prediction_lower[0]) == pytest.approx(
        float(flat.exact_strain(c * np.exp(-h))[0]), abs=1e-9
    )
    inside = flat.strain(c, trial=5.5)  # at the calibration's mean trial: as without a trial
    assert_allclose(inside.prediction_upper, flat.strain(c).prediction_upper, rtol=1e-12)
    assert inside.flags[0] == ""


def test_cli_strain_at_a_trial(capsys, stretchsense_halves, exponent_model, tmp_path):
    """``strain --model-file M --capacitance-pf … --trial N``: the library's reading at N,
    ``trial`` echoed, the flag and the note; a model without a drift (and a version-1 file)
    reads as without the trial, with a note; --trial without a model file or not finite: exit 2."""
    d, number, first, model = stretchsense_halves
    path = model.to_json(tmp_path / "m.json")
    reading = ("strain", "--model-file", path, "--capacitance-pf", 260)
    code, out, err = run(capsys, *reading, "--trial", 15, "--format", "json")
    assert code == 0, err
    obj = json.loads(out)
    want = model.strain(np.array([260e-12]), trial=15)
    assert obj["trial"] == 15 and obj["flags"] == ["drift-extrapolated"]
    assert_allclose(obj["prediction_upper"], want.prediction_upper, rtol=1e-9)
    assert_allclose(obj["strain"], want.strain, rtol=1e-9)  # the file's offsets: JSON floats
    assert obj["notes"][0].startswith(
        "read at trial 15 of the calibration's 1 … 10: ln C shifted by -0.432 %"
    )
    old = exponent_model.to_json(tmp_path / "old.json")  # no trial_scatter
    cols, extra = strain_from_model_file(old, values_pf=(60.0, 80.0), trial=12)
    base, _ = strain_from_model_file(old, values_pf=(60.0, 80.0))
    for key in ("strain", "prediction_lower", "prediction_upper", "flags"):
        np.testing.assert_array_equal(cols[key], base[key])
    assert extra["trial"] == 12 and "carries no drift" in extra["notes"][-1]
    isotropic = ("strain", "--model", "isotropic", "--c0-pf", 50, "--capacitance-pf", 60)
    code, _, err = run(capsys, *isotropic, "--trial", 3)
    assert code == 2 and "--trial needs --model-file" in err
    code, _, err = run(capsys, *reading, "--trial", "nan")
    assert (
        code == 2
        and err.startswith("stretchcap: error: Invalid value for '--trial': nan is not a finite")
        and err.count("\n") == 1
    )


def test_strain_at_a_trial_starts_without_pandas_or_scipy(stretchsense_halves, tmp_path):
    """``strain --model-file … --trial N`` keeps the light start (issue 13): the drift's
    degrees of freedom stay above 10 at trial 20, so the t quantile is Cornish–Fisher's."""
    import os
    import subprocess
    import sys

    import stretchcap

    path = stretchsense_halves[3].to_json(tmp_path / "m.json")
    code = (
        "import contextlib, io, sys\nfrom stretchcap.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    rc = main(sys.argv[1:])\n"
        "print(rc, [m for m in ('pandas', 'scipy') if m in sys.modules])"
    )
    src = os.path.dirname(os.path.dirname(stretchcap.__file__))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    argv = ["strain", "--model-file", str(path), "--capacitance-pf", "260", "--trial", "20"]
    out = subprocess.run(
        [sys.executable, "-c", code, *argv], env=env, capture_output=True, text=True, check=True
    ).stdout
    assert out.split() == ["0", "[]"]


@pytest.mark.parametrize("trial", [None, 15.0])
def test_reading_table_reads_as_the_model(stretchsense_halves, empirical_model, trial):
    """``live``'s reading table: strain and flags from the model itself, the four bounds
    interpolated within 1e-5 strain of :meth:`CalibratedModel.strain` (StretchSense's
    bootstrap draws and trial drift; an analysis' model with covariance draws); readings
    outside the grid's span read by the model directly."""
    from stretchcap.calibration import ReadingTable

    for model in (stretchsense_halves[3], empirical_model):
        t = trial if model is stretchsense_halves[3] else None
        table = ReadingTable(model, t)
        lo, hi = model.strain_range
        span = np.asarray(model.predict(np.array([lo, hi])), float)
        if t is not None:
            span = span * np.exp(model.trial_drift(t)[0])
        c = np.random.default_rng(3).uniform(span[0], span[1], 60)
        for ci in np.concatenate([c, span * [0.97, 1.03]]):
            got, want = table.read(ci), model.strain(ci, trial=t)
            assert got.strain == pytest.approx(float(want.strain), abs=1e-12)
            assert got.flags == want.flags
            for name in ("lower", "upper", "prediction_lower", "prediction_upper"):
                a, b = float(getattr(got, name)), float(getattr(want, name))
                assert (np.isnan(a) and np.isnan(b)) or abs(a - b) < 1e-5, (name, a, b)


def test_a_blank_trial_label_is_refused_naming_the_line(tmp_path, capsys):
    """A trial cell left blank: the file and line named (was: a group_scatter error that
    named neither), exit 2; in Python, a missing label is refused too."""
    path = tmp_path / "r.csv"
    path.write_text(
        "strain,capacitance_pf,trial\n0,50,T1\n0.1,55,T1\n0.2,60,\n"
        "0,50,T2\n0.1,55.1,T2\n0.2,60.2,T2\n",
        encoding="utf-8",
    )
    code, _, err = run(capsys, "calibrate", path, "--out", tmp_path / "m.json")
    assert code == 2 and "r.csv, line 4: trial is blank" in err
    assert not (tmp_path / "m.json").exists()
    eps = np.array([0.0, 0.1, 0.2, 0.0, 0.1, 0.2])
    with pytest.raises(StretchcapError, match="reading 2 has no trial label"):
        calibrate(eps, 50e-12 * (1 + eps), groups=["T1", "T1", None, "T2", "T2", "T2"])
