"""The calibrated model: its file, readings with a band, strain --model-file, the C header, export."""

import hashlib
import json
import re
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from stretchcap import capacitance as cap
from stretchcap.cli import main
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.export import (
    FLAG_OUT_OF_RANGE,
    FLAG_OUTSIDE,
    SCHEMA_VERSION,
    CalibratedModel,
    export_c_header,
    lookup_table,
    strain_from_model_file,
)
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W, PoissonCurve

C0 = 50e-12  # the paper's standard sensor: C0 ≈ 50 pF

# the paper's ratios with a covariance as a fit over 6 samples might give (ours, for the band)
NU_W = PoissonCurve(
    PAPER_NU_W.coefficients, covariance=np.diag([1e-4, 4e-5]), strain_range=(0, 1.5)
)
NU_T = PoissonCurve(
    PAPER_NU_T.coefficients, covariance=np.diag([1e-4, 4e-5]), strain_range=(0, 1.5)
)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def empirical_model(tmp_path):
    data = tmp_path / "campaign.csv"
    data.write_text("strain,capacitance_pf\n0,50\n")
    return CalibratedModel.from_fit(
        "standard", "empirical", C0, {"nu_w": NU_W, "nu_t": NU_T}, (0.0, 1.5),
        geometry={"length": 0.1, "width": 0.01, "thickness": 0.6e-3, "eps_r": 3.4},
        inputs=[data], command="stretchcap analyze campaign",
    )  # fmt: skip


@pytest.fixture
def exponent_model():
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


# --- construction and the file -------------------------------------------------------------


def test_from_fit_fills_provenance(empirical_model, tmp_path):
    prov = empirical_model.provenance
    expected = hashlib.sha256((tmp_path / "campaign.csv").read_bytes()).hexdigest()
    assert prov["inputs"] == [{"path": str(tmp_path / "campaign.csv"), "sha256": expected}]
    assert prov["stretchcap_version"] and prov["created"].endswith("+00:00")
    assert prov["command"] == "stretchcap analyze campaign"
    assert empirical_model.schema_version == SCHEMA_VERSION == 1


@pytest.mark.parametrize("fixture", ["empirical_model", "exponent_model"])
def test_json_round_trip(fixture, request, tmp_path):
    model = request.getfixturevalue(fixture)
    path = model.to_json(tmp_path / "model.json")
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp left
    back = CalibratedModel.from_json(path)
    eps = np.linspace(0, 1.5, 7)
    assert_allclose(back.predict(eps), model.predict(eps), rtol=1e-14)  # JSON keeps 17 digits
    _assert_same(back.to_dict(), model.to_dict())  # pF ↔ F scaling: equal to the last bits
    assert back.geometry == model.geometry and back.strain_range == model.strain_range


def _assert_same(a, b, where="model"):
    if isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            _assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=4e-16, abs=0), where
    else:
        assert a == b, where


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


def _write(tmp_path, obj):
    path = tmp_path / "bad.json"
    path.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return path


@pytest.mark.parametrize(
    "change, key",
    [
        ({"schema_version": 2}, "schema_version"),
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
    path = _write(tmp_path, obj)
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
        CalibratedModel.from_json(_write(tmp_path, obj))


def test_from_json_not_json(tmp_path):
    with pytest.raises(InputFileError, match=r"bad.json, line 2: not JSON"):
        CalibratedModel.from_json(_write(tmp_path, '{\n "a": }'))
    with pytest.raises(InputFileError, match="expected a JSON object"):
        CalibratedModel.from_json(_write(tmp_path, "[1, 2]"))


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
        "flags",
    ]
    assert_allclose(columns["time_s"], [0.0, 0.5])
    assert_allclose(columns["strain"], [0.2, 0.9], atol=1e-10)  # exact inverse (see above)
    assert extra["design"] == "half-length" and extra["valid_strain_range"] == [0.0, 1.5]


def test_strain_from_model_file_headerless_and_values(exponent_model, model_file, tmp_path):
    readings = tmp_path / "r.csv"
    readings.write_text("50\n75\n")
    columns, _ = strain_from_model_file(model_file, readings)
    assert list(columns) == ["capacitance_pf", "strain", "strain_lower", "strain_upper", "flags"]
    assert_allclose(columns["capacitance_pf"], [50, 75])
    columns2, _ = strain_from_model_file(model_file, values_pf=(50.0, 75.0))
    assert_allclose(columns2["strain"], columns["strain"])


@pytest.mark.parametrize(
    "text, match",
    [
        ("capacitance_pf\n50\nabc\n", r"r.csv, line 3: column 'capacitance_pf': 'abc'"),
        ("time_s,capacitance_pf\n0,50\n1,\n", r"r.csv, line 3: .*empty cell"),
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


# --- lookup table and C header ----------------------------------------------------------------


@pytest.mark.parametrize("fixture", ["empirical_model", "exponent_model"])
def test_lookup_table_meets_its_tolerance(fixture, request):
    model = request.getfixturevalue(fixture)
    t = lookup_table(model, tolerance=1e-5)
    assert np.all(np.diff(t.capacitance_pf) > 0) and np.all(np.diff(t.strain) > 0)
    assert np.all(t.slope >= 0)  # Fritsch–Carlson keeps the interpolant monotone
    assert t.max_error <= 1e-5
    assert (t.strain[0], t.strain[-1]) == model.strain_range
    coarse = lookup_table(model, n_points=5)
    assert coarse.capacitance_pf.size == 5 and coarse.max_error > t.max_error


def test_header_states_its_error(exponent_model):
    text = export_c_header(exponent_model)
    t = lookup_table(exponent_model)
    assert f"{t.max_error:.3e} strain" in text
    assert (
        "static inline double stretchcap_half_length_strain_from_capacitance(double c_pf)" in text
    )
    assert "#define STRETCHCAP_HALF_LENGTH_TABLE_SIZE" in text
    with pytest.raises(StretchcapError, match="C identifier"):
        export_c_header(exponent_model, name="1bad")


_C_MAIN = r"""
#include <stdio.h>
#include <stdlib.h>
#include "model.h"
int main(int argc, char **argv) {
    for (int i = 1; i < argc; i++) {
        int flag;
        double e = stretchcap_standard_strain_from_capacitance_flagged(strtod(argv[i], 0), &flag);
        printf("%.17g %d %.17g\n", e, flag, stretchcap_standard_strain_from_capacitance(strtod(argv[i], 0)));
    }
    return 0;
}
"""


def test_header_compiles_and_matches_python(empirical_model, tmp_path):
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler (cc or gcc) on this machine")
    (tmp_path / "model.h").write_text(export_c_header(empirical_model))
    (tmp_path / "main.c").write_text(_C_MAIN)
    exe = tmp_path / "main"
    subprocess.run(
        [compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-o", str(exe), str(tmp_path / "main.c")],
        check=True, capture_output=True,
    )  # fmt: skip
    c_lo, c_hi = empirical_model.predict(np.array([0.0, 1.5])) * 1e12
    inside = np.linspace(c_lo, c_hi, 2001)
    args = [f"{v:.17g}" for v in [*inside, c_lo - 1, c_hi + 1]]
    out = subprocess.run([str(exe), *args], check=True, capture_output=True, text=True).stdout
    rows = np.array([[float(x) for x in line.split()] for line in out.splitlines()])
    exact = empirical_model.exact_strain(inside * 1e-12)
    assert np.max(np.abs(rows[:-2, 0] - exact)) <= 1e-4  # the goal for the header
    assert np.all(rows[:-2, 1] == 0) and np.all(rows[:, 0] == rows[:, 2])
    assert rows[-2, :2].tolist() == [0.0, -1] and rows[-1, :2].tolist() == [1.5, 1]


def test_cli_export_formats(capsys, empirical_model, tmp_path):
    path = empirical_model.to_json(tmp_path / "model-standard.json")
    code, out, err = run(capsys, "export", path, "--format", "c")
    assert code == 0, err
    assert "stretchcap_standard_strain_from_capacitance" in out
    code, out, err = run(capsys, "export", path, "--format", "json")
    _assert_same(json.loads(out), empirical_model.to_dict())
    code, out, err = run(capsys, "export", path, "--format", "csv", "--points", "9")
    table = pd.read_csv(pd.io.common.StringIO(out))
    assert list(table.columns) == ["capacitance_pf", "strain", "slope_per_pf"] and len(table) == 9
    target = tmp_path / "model.h"
    assert run(capsys, "export", path, "--out", target)[0] == 0
    assert target.read_text().startswith("/* Strain from capacitance")
    code, out, err = run(capsys, "export", path, "--out", target)
    assert code == 2 and "--force" in err
    assert run(capsys, "export", path, "--out", target, "--force")[0] == 0
    code, out, err = run(capsys, "export", _write(tmp_path, "{}"))
    assert code == 2 and "bad.json" in err and "missing" in err
