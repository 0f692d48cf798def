"""Finite-element validation of the laminate model (FElupe, the optional extra ``fem``)."""

from __future__ import annotations

import numpy as np
import pytest

from stretchcap.errors import StretchcapError
from stretchcap.laminate import solve, standard_stack
from stretchcap.materials import CompressibleNeoHooke

pytest.importorskip("felupe", reason="felupe (extra stretchcap[fem]) not installed")

from stretchcap.fem import fem_strip  # noqa: E402


def _nh_stack():
    """Standard stack with compressible neo-Hookean electrodes (nu = 0.25), FElupe-native."""
    e = CompressibleNeoHooke.from_poisson(0.3e6, 0.25)
    return standard_stack().with_layer_material(0, e).with_layer_material(2, e)


@pytest.fixture(scope="module")
def long_strip():
    return fem_strip(
        _nh_stack(), 100e-3, 10e-3, [0.5, 1.0, 1.5], n_length=16, n_width=12, n_layer=2
    )


def test_long_strip_centre_matches_laminate(long_strip):
    r = long_strip
    lam = solve(_nh_stack(), r.local_strain)
    # issue 6: agreement within 0.002 up to 150 % for L/w >= 10 (measured here: ~1e-4)
    np.testing.assert_allclose(r.nu_w_centre, lam.nu_w, atol=2e-3)
    np.testing.assert_allclose(r.nu_t_centre, lam.nu_t, atol=2e-3)


def test_free_edge_effect(long_strip):
    r = long_strip
    # the side face thins less than the width average; the top surface narrows less
    assert np.all(r.nu_t_face[1:] < r.nu_t[1:])
    assert np.all(r.nu_w_top < r.nu_w)


def test_short_strip_departs(long_strip):
    short = fem_strip(_nh_stack(), 20e-3, 10e-3, [1.5], n_length=8, n_width=12, n_layer=2)
    # grips hold the lateral contraction: a short strip strains more in the middle
    assert short.local_strain[0] > long_strip.local_strain[-1]


def test_fem_refuses_asymmetric_stack():
    st = standard_stack()
    st = st.with_layer_material(0, CompressibleNeoHooke.from_poisson(0.3e6, 0.25))
    with pytest.raises(StretchcapError, match="symmetric"):
        fem_strip(st, 100e-3, 10e-3, [0.5])
