"""Tests of stretchcap.io.tensile: fit-material's readers of Treloar, SRMD and Bluehill logs."""

from __future__ import annotations

import numpy as np
import pytest

from _shared import shared_data
from stretchcap.errors import StretchcapError
from stretchcap.io import bluehill_uniaxial, read_fit_data

PYMECHTEST = [
    "en-pymechtest-no-ids-1.csv",
    "en-pymechtest-tens-no-yield-2.csv",
    "en-pymechtest-tens-yield-1.csv",
    "en-pymechtest-tens-yield-3.csv",
]


def test_treloar_gives_all_three_modes():
    data, meta = read_fit_data(
        shared_data("treloar1944", "Treloar.txt"), ["uniaxial", "equibiaxial", "pure-shear"]
    )
    assert meta["source"] == "treloar"
    # SOURCE.md: 25 uniaxial, 17 equibiaxial, 14 pure-shear rows
    assert {m: v[0].size for m, v in data.items()} == {
        "uniaxial": 25,
        "equibiaxial": 17,
        "pure-shear": 14,
    }


def test_srmd_is_uniaxial_only():
    path = shared_data("srmd", "Ecoflex 00-30.csv")
    data, meta = read_fit_data(path)
    assert meta["source"] == "srmd" and list(data) == ["uniaxial"]
    with pytest.raises(StretchcapError, match="no equibiaxial data"):
        read_fit_data(path, ["uniaxial", "equibiaxial"])
    with pytest.raises(StretchcapError, match="invalid loading mode 'shear'"):
        read_fit_data(path, ["shear"])


@pytest.mark.parametrize("name", PYMECHTEST)
def test_bluehill_stress_from_load_and_cross_section_matches_the_file(name):
    data, meta = bluehill_uniaxial(shared_data("bluehill", name))
    # the header gives Width × Thickness and Length = 26 mm (pymechtest's files)
    assert meta["gauge_length_m"] == pytest.approx(0.026)
    big = np.abs(data["file_stress_pa"]) > 1e6
    # the file's stress is written to 4 decimals of MPa: agreement within 1e-5 relative
    np.testing.assert_allclose(data["stress_pa"][big], data["file_stress_pa"][big], rtol=1e-5)
    assert np.all(np.diff(data["strain"]) > 0)


def test_bluehill_area_and_gauge_length_from_options():
    path = shared_data("bluehill", "pl-rychlowski.csv")
    with pytest.raises(StretchcapError, match="--area-mm2"):
        bluehill_uniaxial(path)
    data, meta = bluehill_uniaxial(path, area_mm2=20.0, gauge_length_mm=50.0)
    assert meta["area_m2"] == pytest.approx(20e-6) and meta["gauge_length_m"] == 0.05
    with pytest.raises(StretchcapError, match="must be > 0"):
        bluehill_uniaxial(path, area_mm2=-1.0, gauge_length_mm=50.0)
