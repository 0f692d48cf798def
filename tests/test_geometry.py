"""Tests of stretchcap.geometry: Eq 1, the fringe factor and the tab subtraction."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from stretchcap import geometry
from stretchcap.errors import StretchcapError
from stretchcap.geometry import SensorGeometry


def test_parallel_plate_eq1():
    # Eq 1 by hand: 8.8541878128e-12 * 3 * 0.1 * 0.01 / 0.0006 = 44.27 pF
    assert_allclose(geometry.parallel_plate(3.0, 0.1, 0.01, 0.0006), 44.2709e-12, rtol=1e-5)


def test_standard_sensor_c0_about_50_pf():
    # DESIGN.md: standard sensor 100 x 10 mm, t ≈ 0.6 mm, C0 ≈ 50 pF; eps_r is ours (chosen for it)
    eps_r = SensorGeometry.eps_r_for(50e-12, 0.110, 0.010, 0.0006)
    geo = SensorGeometry.from_mm(100, 10, 0.6, eps_r)
    assert_allclose(geo.c0, 50e-12, rtol=1e-12)
    assert_allclose(geo.transition_fraction, 10 / 110)
    # tabs 2 x 15 x 10 mm^2 at the same thickness: 30/110 of the active capacitance
    assert_allclose(geo.tab_capacitance, geo.c0 * 30 / 110, rtol=1e-12)


def test_palmer_fringe_factor_size_for_the_standard_sensor():
    # Palmer (1937) for 110 x 10 mm, t = 0.6 mm: width term 1 + 0.6/(10π)(1 + ln(20π/0.6))
    f = geometry.palmer_fringe_factor(0.110, 0.010, 0.0006)
    by_hand = (1 + 0.6 / (110 * np.pi) * (1 + np.log(220 * np.pi / 0.6))) * (
        1 + 0.6 / (10 * np.pi) * (1 + np.log(20 * np.pi / 0.6))
    )
    assert_allclose(f, by_hand, rtol=1e-12)
    assert 1.10 < f < 1.14  # the size quoted in the docstring
    assert geometry.palmer_fringe_factor(1.0, 1.0, 1e-6) == pytest.approx(1.0, abs=1e-4)


def test_tab_subtraction():
    # the paper's Experimental Section: C_active = C_total - C_total(0) A_tab/(A_tab + A_active)
    c_total = np.array([60e-12, 90e-12])
    active = geometry.subtract_tab_capacitance(c_total, tab_area=3e-4, active_area=1.1e-3)
    assert_allclose(active, c_total - 60e-12 * 3 / 14)
    assert isinstance(geometry.subtract_tab_capacitance(60e-12, 3e-4, 1.1e-3, 60e-12), float)
    with pytest.raises(StretchcapError, match="c_total_at_rest"):
        geometry.subtract_tab_capacitance(60e-12, 3e-4, 1.1e-3)


@pytest.mark.parametrize("field", ["length", "width", "thickness", "eps_r"])
def test_geometry_refuses_non_positive(field):
    kwargs = dict(length=0.1, width=0.01, thickness=0.0006, eps_r=3.0)
    kwargs[field] = 0.0
    with pytest.raises(StretchcapError, match=field):
        SensorGeometry(**kwargs)


def test_epsilon_0_is_scipys_codata_value_to_the_last_digit():
    # written out (CODATA 2022) so that importing the geometry does not load SciPy
    from scipy.constants import epsilon_0

    assert geometry.EPSILON_0 == epsilon_0 == 8.8541878188e-12
