"""Export of a calibrated model: the lookup table, the C header, ``stretchcap export``."""

import json
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

from _calibrated import assert_same, empirical, exponent, run, write_json
from stretchcap.errors import StretchcapError
from stretchcap.export import export_c_header, lookup_table


@pytest.fixture
def empirical_model(tmp_path):
    return empirical(tmp_path)


@pytest.fixture
def exponent_model():
    return exponent()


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
    assert_same(json.loads(out), empirical_model.to_dict())
    code, out, err = run(capsys, "export", path, "--format", "csv", "--points", "9")
    table = pd.read_csv(pd.io.common.StringIO(out))
    assert list(table.columns) == ["capacitance_pf", "strain", "slope_per_pf"] and len(table) == 9
    target = tmp_path / "model.h"
    assert run(capsys, "export", path, "--out", target)[0] == 0
    assert target.read_text().startswith("/* Strain from capacitance")
    code, out, err = run(capsys, "export", path, "--out", target)
    assert code == 2 and "--force" in err
    assert run(capsys, "export", path, "--out", target, "--force")[0] == 0
    code, out, err = run(capsys, "export", write_json(tmp_path, "{}"))
    assert code == 2 and "bad.json" in err and "missing" in err


def test_header_says_which_branch(exponent_model):
    assert " * Branch: not recorded" in export_c_header(exponent_model)
    import dataclasses

    loading = dataclasses.replace(exponent_model, branch="loading")
    assert " * Branch: the loading branch (strain rising) only." in export_c_header(loading)
