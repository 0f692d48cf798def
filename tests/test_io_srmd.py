"""Tests of the SRMD and Treloar readers against the real files in ../shared/data."""

from __future__ import annotations

import io

import numpy as np
import pytest

from _shared import shared_data
from stretchcap.errors import InputFileError
from stretchcap.io import parse_srmd, parse_treloar, read_srmd, read_treloar


@pytest.mark.parametrize(
    ("name", "rows", "material", "max_strain"),
    [  # row counts and maxima: shared/data/srmd/SOURCE.md
        ("Dragon Skin 10 MEDIUM.csv", 457, "DragonSkin10", 10.41),
        ("Dragon Skin 20.csv", 404, "Dragon Skin 20", 9.20),
        ("Ecoflex 00-30.csv", 705, "EcoFlex30", 16.07),
    ],
)
def test_read_srmd(name, rows, material, max_strain):
    data, meta = read_srmd(shared_data("srmd", name))
    assert len(data) == rows
    assert meta["material"] == material
    assert meta["Specimen Width (mm)"] == "6"
    assert data["strain"].max() == pytest.approx(max_strain, abs=0.01)
    # SOURCE.md: true strain = ln(1 + e) and true stress = s (1 + e) to the file's rounding
    np.testing.assert_allclose(data["true_strain"], np.log1p(data["strain"]), atol=2e-3)
    np.testing.assert_allclose(
        data["true_stress_pa"], data["stress_pa"] * (1 + data["strain"]), rtol=1e-2, atol=50
    )


def test_srmd_broken_time_column_flagged():
    _, meta = read_srmd(shared_data("srmd", "Ecoflex 00-30.csv"))
    assert meta["time_monotonic"] is False  # SOURCE.md quirk: time jumps back after 40.9 s
    _, meta = read_srmd(shared_data("srmd", "Dragon Skin 10 MEDIUM.csv"))
    assert meta["time_monotonic"] is True


def test_read_treloar():
    data, meta = read_treloar(shared_data("treloar1944", "Treloar.txt"))
    # SOURCE.md: 25 uniaxial, 14 pure-shear, 17 equibiaxial rows; first row (1, 0)
    assert meta["n_points"] == {"uniaxial": 25, "pure-shear": 14, "equibiaxial": 17}
    uni = data[data["mode"] == "uniaxial"]
    assert uni["stretch"].iloc[0] == 1.0 and uni["stress_pa"].iloc[0] == 0.0
    assert uni["stretch"].max() == pytest.approx(7.61)
    assert uni["stress_pa"].max() == pytest.approx(6.30e6)


def test_parse_treloar_crlf_without_final_newline():
    text = "lambda_1\tP1_MPa\tlambda_2\tP2_MPa\tlambda_3\tP3_MPa\r\n1.0\t0.0\t1.0\t0.0\t1.0\t0.0\r\n2.0\t0.5\tNaN\tNaN\tNaN\tNaN"
    data, meta = parse_treloar(io.StringIO(text))
    assert meta["n_points"] == {"uniaxial": 2, "pure-shear": 1, "equibiaxial": 1}
    assert data["stress_pa"].max() == 0.5e6


def test_parse_srmd_rejects_other_files():
    with pytest.raises(InputFileError, match="line 1"):
        parse_srmd(io.StringIO("strain,stress_mpa\n0,0\n"))
