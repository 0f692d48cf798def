"""Electrostatics of the section (stretchcap.fem.field, scikit-fem) against limits that need
no solver of ours: the parallel plate, Palmer's bound, the homogeneous strip."""

from __future__ import annotations

import numpy as np
import pytest

from stretchcap.errors import StretchcapError
from stretchcap.geometry import EPSILON_0
from stretchcap.laminate import Layer, Stack, standard_stack
from stretchcap.materials import CompressibleNeoHooke, NeoHooke

pytest.importorskip("skfem", reason="scikit-fem (extra stretchcap[fem]) not installed")

from stretchcap.fem import (  # noqa: E402
    field_grid,
    fringe_factor,
    reference_section,
    section_capacitance,
)

EPS_R = 3.08  # the lumped lab's, paper.DIELECTRIC_EPS_R
T = 0.6e-3  # the standard dielectric


def palmer_width_factor(width: float, thickness: float) -> float:
    """Palmer's factor of an infinitely long plate pair (its length term → 1), an upper bound
    for a homogeneous medium (geometry.palmer_fringe_factor's width term)."""
    return 1 + thickness / (np.pi * width) * (1 + np.log(2 * np.pi * width / thickness))


def test_parallel_plate_limit():
    """Issue item 5: thin and wide, w/t = 200, the fringe factor is < 1.01 (and > 1: the
    field outside only adds). Measured: 1.0055 on this mesh, 1.0047 on 64 × 16."""
    s = reference_section(standard_stack(), 200 * T)
    f = fringe_factor(s, EPS_R)
    assert 1.0 < f < 1.01


def test_fringe_between_one_and_palmer():
    """Issue item 5: at w/t ≈ 17 (the standard sensor) the fringe factor lies between 1 and
    Palmer's factor (1.108 here): the air outside has ε_r = 1, not the dielectric's.
    Measured: 1.0426 on this mesh, 1.0408 on 64 × 16 cells."""
    w = 10e-3
    f = fringe_factor(reference_section(standard_stack(), w), EPS_R)
    assert 1.0 < f < palmer_width_factor(w, T)


def test_fringe_grows_as_the_strip_narrows():
    fs = [fringe_factor(reference_section(standard_stack(), w), EPS_R) for w in (5e-3, 10e-3)]
    assert fs[0] > fs[1] > 1


def test_air_outside_lowers_the_fringe():
    """The same section with ε_r = 1 everywhere (a homogeneous medium, Palmer's case) has the
    larger fringe factor: outside, the field runs through air, not the dielectric. (With
    0.2 mm electrodes it is even above Palmer's 1.108, 1.130: their side faces add a
    fringe that Palmer's thin plates lack; an ordering, no tolerance.)"""
    s = reference_section(standard_stack(), 10e-3)
    assert 1 < fringe_factor(s, EPS_R) < fringe_factor(s, 1.0)


@pytest.mark.slow
def test_thin_plates_in_vacuum_approach_palmer():
    """Thin electrodes (t/60) in a homogeneous medium: Palmer's formula, the leading terms of
    the conformal map of two thin strips, within 1 % (its own next order in t/w at w/t ≈ 17,
    the electrodes' thickness and the mesh; measured +0.4 % on 64 × 16 cells, 48 in the air)."""
    st = standard_stack()
    thin = Stack(
        (
            Layer("bottom", 1e-5, st.layers[0].material),
            st.layers[1],
            Layer("top", 1e-5, st.layers[2].material),
        )
    )
    f = fringe_factor(reference_section(thin, 10e-3, 64, 16), 1.0, 48)
    assert f == pytest.approx(palmer_width_factor(10e-3, T), rel=0.01)


def test_capacitance_per_length_is_eps_scaled():
    # C' of the parallel-plate part scales with ε_r; the whole C' lies between ε0 εr w/t
    # and ε0 εr w/t × Palmer (the ordering above)
    s = reference_section(standard_stack(), 10e-3)
    c = section_capacitance(s, EPS_R)
    assert EPSILON_0 * EPS_R * 10e-3 / T < c


def test_field_refuses_a_stack_without_two_electrodes():
    st = standard_stack()
    bare = Stack((st.layers[1], st.layers[2]))
    with pytest.raises(StretchcapError, match="electrode on each side"):
        section_capacitance(reference_section(bare, 10e-3), EPS_R)


def _homogeneous(material):
    return Stack(
        tuple(Layer(u.name, u.thickness, material, u.dielectric) for u in standard_stack().layers)
    )


@pytest.mark.parametrize(
    "material",
    [CompressibleNeoHooke.from_poisson(0.1e6, 0.3), NeoHooke(0.1e6)],
    ids=["nu=0.3", "incompressible"],
)
def test_homogeneous_strip_keeps_its_section_capacitance(material):
    """Issue item 5: a homogeneous strip (every layer the same isotropic material) contracts
    its section uniformly, ν_w = ν_t, and a 2-D capacitance does not change under a uniform
    scaling: C′(ε) = C′(0), so C/C0 = 1 + ε fringe and all. FE within 0.5 % (the issue's
    tolerance; measured ≤ 0.32 % at 150 %, from the air box that stays while the section
    shrinks), ν_w = ν_t within 0.5 % (measured 1e-7)."""
    pytest.importorskip("felupe")
    from stretchcap.fem import fem_strip

    r = fem_strip(_homogeneous(material), None, 10e-3, [0.5, 1.5], n_width=8, n_layer=2)
    grid = field_grid(r.section, 6)
    c0 = section_capacitance(r.section, EPS_R, None, grid=grid)
    c = np.array([section_capacitance(r.section, EPS_R, k, grid=grid) for k in range(2)])
    np.testing.assert_allclose(c / c0, 1.0, rtol=5e-3)
    np.testing.assert_allclose(r.nu_w, r.nu_t, rtol=5e-3)
    np.testing.assert_allclose(r.nu_w_edge, r.nu_t_face, rtol=5e-3)


@pytest.mark.slow
def test_fringe_factor_converges():
    """Mesh convergence of the standard section's fringe factor: four meshes, each twice as
    fine, monotone; Richardson's estimate on the last three below 1e-3 (measured: 1.0461,
    1.0421, 1.0411, 1.0408)."""
    from stretchcap.fem import richardson

    f = [
        fringe_factor(
            reference_section(standard_stack(), 10e-3, 8 * 2**k, 2 * 2**k), EPS_R, 6 * 2**k
        )
        for k in range(4)
    ]
    assert np.all(np.diff(f) < 0)
    _, err, order = richardson(*f[1:])
    assert err < 1e-3 and order > 0.5
