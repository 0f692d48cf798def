"""Tests of the virtual lab's physics, :mod:`stretchcap.virtual_lab.physics`."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from stretchcap import capacitance
from stretchcap.geometry import SensorGeometry
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W
from stretchcap.virtual_lab import (
    DESIGNS,
    active_capacitance,
    campaign_eps_r,
    cp_d_reading,
    gauge_strain,
    paper_ratios,
)


def test_standard_c0_is_50_pf() -> None:
    geometry = DESIGNS["standard"].geometry(campaign_eps_r())
    assert geometry.c0 == pytest.approx(
        50e-12, rel=1e-12
    )  # DESIGN.md: C0 ≈ 50 pF, by choice of ε_r
    nu_w, nu_t = paper_ratios("standard")
    assert active_capacitance(geometry, nu_w, nu_t, 0.0) == pytest.approx(geometry.c0, rel=1e-12)


def test_cp_d_is_the_series_circuit_seen_in_parallel() -> None:
    cs = np.array([50e-12, 150e-12])
    cp, d = cp_d_reading(cs, np.array([1e3, 5e5]), tan_delta=0.002, frequency=400.0)
    assert_allclose(cp * (1 + d**2), cs, rtol=1e-14)  # C_s = C_p (1 + D²), exact
    assert_allclose(d, 0.002 + 2 * np.pi * 400.0 * np.array([1e3, 5e5]) * cs)


def test_truth_generator_agrees_with_the_transition_model():
    # two independent implementations of the same physics: the virtual lab's segment sum
    # from stretched dimensions (Eq 1 per segment) and capacitance.transition_area (Eq 5 per
    # segment) at the nominal strain that conserves the extension; to rounding
    geo = SensorGeometry(0.025, 0.005, 0.0006, 3.08)
    extension = np.linspace(0.0, 1.5 * geo.stretchable_length, 16)
    eg = gauge_strain(extension, geo)
    truth = active_capacitance(geo, PAPER_NU_W, PAPER_NU_T, eg)
    nominal = extension / geo.stretchable_length
    model = capacitance.transition_area(
        nominal,
        geo.c0,
        geo.length,
        geo.transition_length,
        "empirical",
        nu_w=PAPER_NU_W,
        nu_t=PAPER_NU_T,
    )
    np.testing.assert_allclose(model, truth, rtol=1e-12)
