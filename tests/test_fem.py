"""Section mechanics (stretchcap.fem.mechanics, FElupe, the optional extra ``fem``)."""

from __future__ import annotations

import numpy as np
import pytest

from stretchcap.errors import StretchcapError
from stretchcap.laminate import Layer, Stack, solve, standard_stack
from stretchcap.materials import (
    BlatzKo,
    CompressibleNeoHooke,
    Hyperfoam,
    MooneyRivlin,
    NeoHooke,
    Ogden,
    Yeoh,
)

pytest.importorskip("felupe", reason="felupe (extra stretchcap[fem]) not installed")

from stretchcap.fem import (  # noqa: E402
    edge_layer_width,
    felupe_material,
    fem_strip,
    free_edge_difference,
    richardson,
)

STRAINS = [0.5, 1.0, 1.5]
# a moderate cross-section; along the length the default (24 cells, short at the grip)
COARSE = {"n_width": 8, "n_layer": 2}


def _nh_stack():
    """Standard stack with compressible neo-Hookean electrodes (nu = 0.25), FElupe-native."""
    e = CompressibleNeoHooke.from_poisson(0.3e6, 0.25)
    return standard_stack().with_layer_material(0, e).with_layer_material(2, e)


@pytest.fixture(scope="module")
def long_strip():
    return fem_strip(standard_stack(), 100e-3, 10e-3, STRAINS, **COARSE)


@pytest.mark.parametrize("stack", [standard_stack, _nh_stack], ids=["hyperfoam", "neo-Hooke"])
def test_long_strip_centre_matches_laminate(stack, long_strip):
    r = (
        long_strip
        if stack is standard_stack
        else fem_strip(stack(), 100e-3, 10e-3, STRAINS, **COARSE)
    )
    lam = solve(stack(), r.local_strain)
    # issue 6: agreement within 0.002 up to 150 % for L/w >= 10 (measured: <= 7e-4)
    np.testing.assert_allclose(r.nu_w_centre, lam.nu_w, atol=2e-3)
    np.testing.assert_allclose(r.nu_t_centre, lam.nu_t, atol=2e-3)


def test_long_strip_mid_length_is_the_slice(long_strip):
    # L/w = 10: the grips' effect has decayed at mid-length, so the 3D strip gives the
    # generalized-plane-strain slice's free-edge differences (measured: <= 1.3e-4)
    s = fem_strip(standard_stack(), None, 10e-3, STRAINS, **COARSE)
    r = long_strip
    np.testing.assert_allclose(r.nu_t - r.nu_t_face, s.nu_t - s.nu_t_face, atol=5e-4)
    np.testing.assert_allclose(r.nu_w - r.nu_w_top, s.nu_w - s.nu_w_top, atol=5e-4)
    np.testing.assert_allclose(s.local_strain, STRAINS, rtol=1e-9)


def test_short_strip_departs(long_strip):
    stack = standard_stack()
    short = fem_strip(stack, 20e-3, 10e-3, STRAINS, n_length=12, **COARSE)
    # grips hold the lateral contraction: a short strip (L/w = 2) strains more in the
    # middle, and even at that strain its centre-line ν_t leaves the laminate's by more than
    # the 0.002 a long strip keeps (measured: 0.0035-0.0039 at 50-150 %)
    assert np.all(short.local_strain > long_strip.local_strain)
    lam = solve(stack, short.local_strain)
    assert np.all(np.abs(short.nu_t_centre - lam.nu_t) > 2e-3)


# Converged values and error estimates from convergence_study (docs/mechanics.md, FE
# section: standard stack, slice, meshes (16, 4), (32, 8), (64, 16), at 150 %).
CONVERGED = {
    10e-3: {"nu_t": (-0.03933, 0.00107), "nu_w": (0.009401, 0.000041)},
    5e-3: {"nu_t": (-0.04787, 0.00049), "nu_w": (0.018794, 0.000057)},
}


@pytest.mark.slow  # a convergence study: two solves on a refined mesh per width
@pytest.mark.parametrize("width", [10e-3, 5e-3])
def test_free_edge_difference_default_is_converged(width):
    diff = free_edge_difference(standard_stack(), None, width, [1.5])
    for key, (value, err) in CONVERGED[width].items():
        assert diff[key][0] == pytest.approx(value, abs=err)


def test_richardson_recovers_order_and_limit():
    h = np.array([1.0, 0.5, 0.25])
    f = 2.0 + 0.3 * h**1.5
    ext, err, order = richardson(*f)
    assert order == pytest.approx(1.5, rel=1e-9)
    assert ext == pytest.approx(2.0, abs=1e-12)
    assert err == pytest.approx(1.25 * abs(f[2] - 2.0), rel=1e-9)
    # oscillating: no order, the fine value and the larger step as the error
    ext, err, order = richardson(1.0, 1.1, 1.05)
    assert np.isnan(order) and ext == 1.05 and err == pytest.approx(0.1)


def test_edge_layer_width(long_strip):
    edge = edge_layer_width(long_strip)
    # the edge layer is about a millimetre (docs: 0.90-0.96 mm converged), within the strip
    assert np.all((edge > 0.3e-3) & (edge < 2e-3))


def test_fem_refuses_bad_strain():
    with pytest.raises(StretchcapError, match="increase"):
        fem_strip(standard_stack(), None, 10e-3, [1.0, 0.5])


def test_symmetric_half_model_is_the_whole_thickness():
    # the eighth model mirrors a symmetric stack about the dielectric's mid-plane; the whole
    # thickness must give the same state (a symmetric problem: equal to round-off, 1e-12)
    st = standard_stack()
    half = fem_strip(st, None, 10e-3, [1.5], **COARSE)
    whole = fem_strip(st, None, 10e-3, [1.5], whole_thickness=True, **COARSE)
    for key in ("nu_w", "nu_w_top", "nu_w_edge", "nu_t", "nu_t_face", "nu_t_centre"):
        np.testing.assert_allclose(getattr(half, key), getattr(whole, key), atol=1e-12)
    np.testing.assert_allclose(half.section.displacement, whole.section.displacement, atol=1e-15)
    np.testing.assert_array_equal(half.section.z, whole.section.z)


# Every material of the registry, with parameters of a soft rubber (μ0 ≈ 0.1–0.3 MPa)
REGISTRY = [
    CompressibleNeoHooke.from_poisson(0.3e6, 0.3),
    Hyperfoam(0.3e6, 2.0, 0.25),
    BlatzKo(0.3e6),
    NeoHooke(0.1e6),
    MooneyRivlin(0.04e6, 0.01e6),
    Yeoh(0.05e6, 2e3, 1e2),
    Ogden([0.1e6, 0.01e6], [1.5, -2.0]),
]


@pytest.mark.parametrize("material", REGISTRY, ids=lambda m: m.name)
def test_felupe_material_is_ours(material):
    """FElupe's counterpart has our stress (no solver: the two constitutive functions at one
    triaxial stretch). Compressible: the nominal stresses; incompressible (FElupe's
    isochoric energy): the pressure-free Cauchy differences σ_i − σ_3 at J = 1. Tolerance
    1e-6 relative: round-off and tensortrax's eigenvalue perturbation (Ogden, ≈ 2e-8)."""
    pytest.importorskip("tensortrax")
    umat, bulk = felupe_material(material)
    lam = np.array([1.3, 0.9, 0.8])
    if material.incompressible:
        lam = lam / np.prod(lam) ** (1 / 3)
        assert bulk is not None
    p_fe = np.diag(umat.gradient([np.diag(lam).reshape(3, 3, 1, 1), None])[0][:, :, 0, 0])
    p_ours = material.gradient(*lam)
    if material.incompressible:
        p_fe, p_ours = lam * p_fe - (lam * p_fe)[2], lam * p_ours - (lam * p_ours)[2]
        p_fe, p_ours = p_fe[:2], p_ours[:2]
    np.testing.assert_allclose(p_fe, p_ours, rtol=1e-6)


def test_every_registry_material_has_a_counterpart():
    from stretchcap.materials import MATERIALS

    assert {spec.cls for spec in MATERIALS.values()} == {type(m) for m in REGISTRY}


def test_asymmetric_stack_of_other_materials():
    """An asymmetric stack (an Ogden bottom electrode, a Yeoh top one twice as thick) runs in
    the whole-thickness model; its section is whole and its mid-plane held."""
    pytest.importorskip("tensortrax")
    base = standard_stack()
    st = Stack(
        (
            Layer("bottom", 0.2e-3, Ogden([0.3e6], [2.0])),
            base.layers[1],
            Layer("top", 0.4e-3, Yeoh(0.15e6, 1e3)),
        )
    )
    r = fem_strip(st, None, 10e-3, [0.5], n_width=4, n_layer=2)
    sec = r.section
    assert sec.z[0] == pytest.approx(-0.5e-3) and sec.z[-1] == pytest.approx(0.7e-3)
    assert sec.displacement.shape == (1, len(sec.y), len(sec.z), 2)
    # incompressible layers on a ν ≈ 0.47 dielectric: the ratios lie between 0.4 and 0.55
    assert 0.4 < r.nu_w[0] < 0.55 and 0.4 < r.nu_t[0] < 0.6
    assert np.all(np.isfinite(sec.outline(0)))


def test_width_average_matches_laminate_at_ten_percent():
    """Issue item 5: the width-averaged ν_w of the standard stack at 10 % is within 0.02 of
    the laminate's (its bonded-layer value, no free edge; the free edge moves the average
    by ≈ 0.01, docs/mechanics.md)."""
    r = fem_strip(standard_stack(), None, 10e-3, [0.1], **COARSE)
    lam = solve(standard_stack(), r.local_strain)
    assert abs(r.nu_w[0] - lam.nu_w[0]) < 0.02


@pytest.mark.slow
def test_paper_identified_stack_centre_matches_laminate():
    """Issue 12 item 4: the stack identified from the paper's ν_w and ν_t (strongly stiffening
    hyperfoam electrodes, α ≈ 10) is confirmed by FE at the centre line within 0.002
    (long strip, coarse slice mesh; measured: ≤ 6.6e-4, at 50 %)."""
    from stretchcap import paper
    from stretchcap.laminate import identify_electrode
    from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W

    eps = np.linspace(0.05, 1.5, 12)
    fitted, _ = identify_electrode(
        eps,
        PAPER_NU_W(eps),
        standard_stack(),
        ("mu", "alpha", "poisson"),
        nu_t_measured=PAPER_NU_T(eps),
        dielectric_params=("bulk",),
        starts=paper.IDENTIFY_STARTS,
        seed=1,
    )
    r = fem_strip(fitted, None, 10e-3, STRAINS, **COARSE)
    lam = solve(fitted, r.local_strain)
    np.testing.assert_allclose(r.nu_w_centre, lam.nu_w, atol=2e-3)
    np.testing.assert_allclose(r.nu_t_centre, lam.nu_t, atol=2e-3)
