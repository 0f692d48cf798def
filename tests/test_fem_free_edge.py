"""The free edge's Δν_t (stretchcap.fem.free_edge): the correction of side-view ν_t."""

from __future__ import annotations

import numpy as np
import pytest

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.laminate import Layer, Stack, standard_stack
from stretchcap.materials import CompressibleNeoHooke

pytest.importorskip("felupe", reason="felupe (extra stretchcap[fem]) not installed")

from stretchcap.fem import FreeEdgeCorrection, free_edge_nu_t  # noqa: E402
from stretchcap.fem.free_edge import free_edge_grid, free_edge_meshes  # noqa: E402

COARSE = {"n_width": 8, "n_layer": 4}  # meshes 2×1, 4×2, 8×4
WIDTH = 10e-3


def _hand_made(strain, difference) -> FreeEdgeCorrection:
    strain, difference = np.asarray(strain, float), np.asarray(difference, float)
    nan = np.full(strain.shape, np.nan)
    return FreeEdgeCorrection(strain, difference, nan, nan, nan, nan, nan, WIDTH, ())


def test_grid_reaches_the_largest_strain():
    np.testing.assert_allclose(free_edge_grid(1.5), [0.1, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5])
    np.testing.assert_allclose(free_edge_grid(1.51)[-1], 1.75)
    np.testing.assert_allclose(free_edge_grid(0.05), [0.1, 0.25])
    with pytest.raises(StretchcapError, match="max_strain"):
        free_edge_grid(0.0)


def test_correction_is_exact_on_the_log_stretch():
    """Eq free-edge-corrected: a camera that sees λ_face(ε_g) and divides by ln(1 + ε_n)
    is brought to λ_mean(ε_g) over ln(1 + ε_n), for any gauge-per-nominal g."""
    eps_g = np.array([0.25, 0.5, 1.0, 1.5])
    nu_mean = np.array([0.57, 0.555, 0.53, 0.505])
    nu_face = nu_mean + np.array([0.05, 0.058, 0.062, 0.059])
    corr = _hand_made(eps_g, nu_mean - nu_face)
    for g in (1.0, 1.07):
        eps_n = eps_g / g
        measured = nu_face * np.log1p(eps_g) / np.log1p(eps_n)  # -ln λ_face / ln(1 + ε_n)
        want = nu_mean * np.log1p(eps_g) / np.log1p(eps_n)
        np.testing.assert_allclose(corr.corrected(measured, eps_n, g), want, rtol=1e-12)
    # g = 1: ν_t + Δν_t; a scalar in, an array of its shape out
    assert float(corr.corrected(0.6, 1.0)) == pytest.approx(0.6 + (0.53 - 0.592))
    with pytest.raises(StretchcapError, match="gauge_per_nominal"):
        corr.corrected(0.6, 1.0, 0.0)


def test_difference_is_held_beyond_the_solved_strains():
    corr = _hand_made([0.1, 0.5, 1.0], [-0.04, -0.06, -0.05])
    np.testing.assert_allclose(corr([0.0, 0.1, 0.5, 1.0, 2.0]), [-0.04, -0.04, -0.06, -0.05, -0.05])
    assert -0.06 <= float(corr(0.75)) <= -0.05  # monotone cubic: no overshoot


def test_homogeneous_strip_has_no_free_edge():
    """Every layer the same isotropic material: the strip thins uniformly, the free face's
    ν_t is the mean's (a limit that needs no solver of ours; measured ≤ 2e-11, the Newton
    tolerance)."""
    m = CompressibleNeoHooke.from_poisson(0.1e6, 0.45)
    stack = Stack(
        (Layer("b", 0.2e-3, m), Layer("d", 0.6e-3, m, dielectric=True), Layer("t", 0.2e-3, m))
    )
    corr = free_edge_nu_t(stack, WIDTH, 0.5, mesh=COARSE)
    np.testing.assert_allclose(corr.strain, [0.1, 0.25, 0.5])
    np.testing.assert_allclose(corr.difference, 0.0, atol=1e-8)
    assert [m["n_width"] for m in corr.meshes] == [2, 4, 8]


def test_standard_section_face_over_reads_nu_t():
    """The standard stack (docs/mechanics.md): the free face's ν_t lies above the mean, so
    the correction is negative; it is the finest mesh's mean minus face."""
    corr = free_edge_nu_t(standard_stack(), WIDTH, 0.5, mesh=COARSE)
    assert np.all(corr.difference < 0)
    np.testing.assert_allclose(corr.difference, corr.nu_t_mean - corr.nu_t_face, rtol=1e-12)
    assert np.all(np.isfinite(corr.error))
    d = corr.to_dict()
    assert d["width_m"] == WIDTH and len(d["difference"]) == 3 and len(d["meshes"]) == 3


def test_too_coarse_mesh_is_refused():
    with pytest.raises(StretchcapError, match=r"free edge: mesh: n_width = 2 must be a multiple"):
        free_edge_nu_t(standard_stack(), WIDTH, 0.5, mesh={"n_width": 2, "n_layer": 2})


def test_meshes_halve_the_finest_twice():
    assert free_edge_meshes(None) == ({"n_width": 8, "n_layer": 2}, {"n_width": 16, "n_layer": 4},
                                      {"n_width": 32, "n_layer": 8})  # fmt: skip
    assert free_edge_meshes({"n_width": 12, "n_layer": 4})[0] == {"n_width": 3, "n_layer": 1}
    top = paper.FREE_EDGE_MAX_MESH
    assert free_edge_meshes(top)[-1] == top


@pytest.mark.parametrize(
    ("mesh", "why"),
    [
        ({"n_width": 30, "n_layer": 8}, r"n_width = 30 must be a multiple of 4 from 4 to 128"),
        ({"n_width": 32, "n_layer": 6}, r"n_layer = 6 must be a multiple of 4"),
        ({"n_width": 0, "n_layer": 8}, r"n_width = 0 must"),
        ({"n_width": -8, "n_layer": 8}, r"n_width = -8 must"),
        ({"n_width": 132, "n_layer": 8}, r"n_width = 132 must .* to 128"),
        ({"n_width": 32, "n_layer": 36}, r"n_layer = 36 must .* to 32"),
        ({"n_width": 32.0, "n_layer": 8}, r"n_width = 32\.0 must"),
        ({"n_width": True, "n_layer": 8}, r"n_width = True must"),
        ({"n_width": 32}, r"needs n_width and n_layer only \(got \['n_width'\]\)"),
        ({"n_width": 32, "n_layer": 8, "n_air": 4}, r"needs n_width and n_layer only"),
    ],
)
def test_a_mesh_that_cannot_be_halved_twice_is_refused_naming_it(mesh, why):
    with pytest.raises(StretchcapError, match=r"^--free-edge-mesh X: " + why):
        free_edge_meshes(mesh, "--free-edge-mesh X")
