"""Finite-element validation of the laminate model with FElupe (the optional extra ``fem``).

:func:`fem_strip` models a strip of a thickness-symmetric stack in 3D: one eighth of it
(symmetry planes x = 0 at mid-length, y = 0 at mid-width, z = 0 at the dielectric's
mid-plane), trilinear hexahedra on a grid graded toward the free side face and the grip,
the end x = L/2 held by a grip (axial displacement prescribed, lateral displacements zero).
The dielectric uses FElupe's three-field nearly-incompressible solid
(``SolidBodyNearlyIncompressible``, which does not lock); electrodes are displacement-based.
Materials map one to one: :class:`~stretchcap.materials.CompressibleNeoHooke` →
``felupe.NeoHooke(mu, bulk)``; :class:`~stretchcap.materials.Hyperfoam` → FElupe's
``storakers`` (needs the optional ``tensortrax`` package); :class:`~stretchcap.materials.NeoHooke` → nearly incompressible
with κ = 5000 μ.

Measured at mid-length (x = 0): the strip's width (side-face displacement averaged through
the thickness), the width at the top surface (what a top-view camera sees), the dielectric's
thickness averaged over the width (what sets the capacitance) and at the free side face
(what a side-view camera sees). FElupe is GPL-3.0 and is imported inside the functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from stretchcap.errors import ConvergenceError, StretchcapError
from stretchcap.laminate import Stack
from stretchcap.materials import CompressibleNeoHooke, Hyperfoam, Material, NeoHooke

__all__ = ["FemStripResult", "fem_strip", "free_edge_difference"]


@dataclass(frozen=True)
class FemStripResult:
    """Hencky ratios at mid-length of a strip; all arrays over ``strain``.

    Attributes
    ----------
    strain : ndarray
        Applied engineering strain of the strip's length (grip to grip) [-].
    local_strain : ndarray
        Axial engineering strain at mid-length (above ``strain``: the grips hold the ends'
        lateral contraction, so the middle strains more); the ratios use this one [-].
    nu_w : ndarray
        From the strip's width (side face, averaged through the thickness) [-].
    nu_w_top : ndarray
        From the width of the top surface [-].
    nu_w_centre : ndarray
        From the local width strain at the centre line (y = 0) [-].
    nu_t : ndarray
        Dielectric, from its thickness averaged over the width [-].
    nu_t_face : ndarray
        Dielectric, from its thickness at the free side face [-].
    nu_t_centre : ndarray
        Dielectric, at the centre line [-].
    n_cells : int
    """

    strain: np.ndarray
    local_strain: np.ndarray
    nu_w: np.ndarray
    nu_w_top: np.ndarray
    nu_w_centre: np.ndarray
    nu_t: np.ndarray
    nu_t_face: np.ndarray
    nu_t_centre: np.ndarray
    n_cells: int


def _umat(material: Material, fem: Any, dielectric: bool):
    """FElupe material and the bulk modulus for the nearly-incompressible body (or None)."""
    if isinstance(material, CompressibleNeoHooke):
        if dielectric:
            return fem.NeoHooke(mu=material.mu), material.bulk
        return fem.NeoHooke(mu=material.mu, bulk=material.bulk), None
    if isinstance(material, NeoHooke):
        return fem.NeoHooke(mu=material.mu), 5000 * material.mu
    if isinstance(material, Hyperfoam):
        try:
            import felupe.constitution.tensortrax as mat

            hyperelastic = mat.Hyperelastic
        except (ImportError, AttributeError):
            raise StretchcapError(
                "fem_strip: a hyperfoam layer needs FElupe's tensortrax backend "
                "(pip install tensortrax)"
            ) from None
        beta = [nu / (1 - 2 * nu) for nu in material.poisson_p]
        return hyperelastic(
            mat.models.hyperelastic.storakers,
            mu=list(material.mu),
            alpha=list(material.alpha),
            beta=beta,
        ), None
    raise StretchcapError(f"fem_strip: no FElupe counterpart for material {material.name!r}")


def _graded(length: float, n: int, ratio: float) -> np.ndarray:
    """n cells on [0, length], sizes growing geometrically by ``ratio`` toward ``length``."""
    sizes = ratio ** (np.arange(n) / max(n - 1, 1) * -1.0)
    return np.concatenate([[0.0], np.cumsum(sizes) / sizes.sum() * length])


def _solve_step(fem: Any, field: Any, items: list, bounds: dict, move: float, strain: float):
    """One load step: prescribe the grip's displacement, Newton-Raphson, keep the result."""
    bounds["move"].update(move)
    dof0, dof1 = fem.dof.partition(field, bounds)
    ext0 = fem.dof.apply(field, bounds, dof0)
    try:
        res = fem.newtonraphson(
            field, items=items, dof1=dof1, dof0=dof0, ext0=ext0, verbose=0, maxiter=30
        )
    except Exception as exc:  # FElupe raises its own error class when Newton fails
        raise ConvergenceError(
            f"fem_strip: FElupe did not converge at strain {strain:.4g}: {exc}"
        ) from exc
    if not res.success:
        raise ConvergenceError(f"fem_strip: FElupe did not converge at strain {strain:.4g}")
    field.link(res.x)


def _ratio(lam: np.ndarray, ll: np.ndarray) -> np.ndarray:
    return -np.log(lam) / np.log(ll)


def fem_strip(
    stack: Stack,
    length: float,
    width: float,
    strain: Any,
    n_length: int = 12,
    n_width: int = 8,
    n_layer: int = 2,
    max_step: float = 0.5,
) -> FemStripResult:
    """Stretch a strip of ``stack`` in 3D with FElupe; ratios at mid-length.

    Parameters
    ----------
    stack : Stack
        Must be symmetric about the dielectric's mid-plane (e.g. electrode, dielectric,
        electrode with equal electrodes).
    length, width : float
        Grip-to-grip length L and width w [m].
    strain : array_like
        Increasing engineering strains > 0 at which results are taken [-]; each is a load
        step continued from the previous one.
    n_length, n_width : int
        Cells along the half length and the half width.
    n_layer : int
        Cells through each half-layer.
    max_step : float
        Largest strain increment of a load step [-].

    Returns
    -------
    FemStripResult
    """
    import felupe as fem

    eps = np.asarray(strain, dtype=float).ravel()
    if eps.size == 0 or np.any(eps <= 0) or np.any(np.diff(eps) <= 0):
        raise StretchcapError(f"fem_strip: strain must increase and be > 0 (got {eps})")
    layers = stack.layers
    d = stack.dielectric_index
    upper = layers[d + 1 :]
    if [(u.thickness, u.material) for u in upper] != [
        (b.thickness, b.material) for b in reversed(layers[:d])
    ]:
        raise StretchcapError("fem_strip: the stack must be symmetric about the dielectric")
    # z: half the dielectric, then the layers above it
    bounds_z = np.cumsum([0.0, layers[d].thickness / 2] + [u.thickness for u in upper])
    z = np.unique(
        np.concatenate(
            [
                np.linspace(a, b, n_layer + 1)
                for a, b in zip(bounds_z[:-1], bounds_z[1:], strict=True)
            ]
        )
    )
    x = length / 2 - _graded(length / 2, n_length, 6.0)[::-1]  # fine toward the grip
    y = _graded(width / 2, n_width, 1 / 5.0)  # fine toward the free side face
    mesh = fem.Grid(np.sort(x), y, z)
    cz = mesh.points[mesh.cells].mean(axis=1)[:, 2]
    layer_of_cell = np.searchsorted(bounds_z, cz) - 1  # 0 = dielectric half, 1.. upward
    region = fem.RegionHexahedron(mesh)
    field = fem.FieldContainer([fem.Field(region, dim=3)])
    items = []
    for k, layer in enumerate([layers[d], *upper]):
        sub = fem.Mesh(mesh.points, mesh.cells[layer_of_cell == k], mesh.cell_type)
        sub_field = fem.FieldContainer([fem.Field(fem.RegionHexahedron(sub), dim=3)])
        umat, bulk = _umat(layer.material, fem, dielectric=k == 0)
        if bulk is None:
            items.append(fem.SolidBody(umat, sub_field))
        else:
            items.append(fem.SolidBodyNearlyIncompressible(umat, sub_field, bulk=bulk))
    f = field[0]
    half = length / 2
    bounds = {
        "sym-x": fem.Boundary(f, fx=0.0, skip=(0, 1, 1)),
        "sym-y": fem.Boundary(f, fy=0.0, skip=(1, 0, 1)),
        "sym-z": fem.Boundary(f, fz=0.0, skip=(1, 1, 0)),
        "grip": fem.Boundary(f, fx=half, skip=(1, 0, 0)),
        "move": fem.Boundary(f, fx=half, skip=(0, 1, 1)),
    }
    pts = mesh.points
    mid = np.isclose(pts[:, 0], 0.0)
    face = mid & np.isclose(pts[:, 1], width / 2)
    top = mid & np.isclose(pts[:, 2], z[-1])
    interface = mid & np.isclose(pts[:, 2], bounds_z[1])
    centre = mid & np.isclose(pts[:, 1], 0.0)
    xs = np.sort(x)
    next_x = np.isclose(pts[:, 0], xs[1])
    out = {k: [] for k in ("l", "w", "w_top", "w_c", "t", "t_face", "t_c")}
    previous = 0.0
    for e in eps:
        for sub in np.linspace(previous, e, int(np.ceil((e - previous) / max_step)) + 1)[1:]:
            _solve_step(fem, field, items, bounds, sub * half, sub)
        previous = e
        u = field[0].values
        out["l"].append(1 + u[next_x, 0].mean() / xs[1])
        fz = np.argsort(pts[face, 2])
        out["w"].append(1 + np.trapezoid(u[face, 1][fz], pts[face, 2][fz]) / (z[-1] * width / 2))
        out["w_top"].append(1 + u[top & np.isclose(pts[:, 1], width / 2), 1][0] / (width / 2))
        cy = centre & np.isclose(pts[:, 2], 0.0)
        y1 = mid & np.isclose(pts[:, 1], y[1]) & np.isclose(pts[:, 2], 0.0)
        out["w_c"].append(1 + u[y1, 1][0] / y[1] - u[cy, 1][0] / y[1])
        iy = np.argsort(pts[interface, 1])
        lt = 1 + u[interface, 2][iy] / bounds_z[1]
        out["t"].append(np.trapezoid(lt, pts[interface, 1][iy]) / (width / 2))
        out["t_face"].append(lt[-1])
        out["t_c"].append(lt[0])
    ll = np.array(out["l"])
    return FemStripResult(
        strain=eps,
        local_strain=ll - 1,
        nu_w=_ratio(np.array(out["w"]), ll),
        nu_w_top=_ratio(np.array(out["w_top"]), ll),
        nu_w_centre=_ratio(np.array(out["w_c"]), ll),
        nu_t=_ratio(np.array(out["t"]), ll),
        nu_t_face=_ratio(np.array(out["t_face"]), ll),
        nu_t_centre=_ratio(np.array(out["t_c"]), ll),
        n_cells=int(mesh.ncells),
    )


def free_edge_difference(
    stack: Stack, length: float, width: float, strain: Any, **mesh: int
) -> dict[str, np.ndarray]:
    """Width-averaged minus free-face ratios of a strip, the correction to side-view data.

    Returns
    -------
    dict
        ``nu_t`` = ν_t(average) − ν_t(side face) and ``nu_w`` = ν_w(through-thickness
        average) − ν_w(top surface) [-], over ``strain``; add to a measured ratio with
        :func:`stretchcap.laminate.free_edge_correction`.
    """
    r = fem_strip(stack, length, width, strain, **mesh)
    return {"strain": r.strain, "nu_t": r.nu_t - r.nu_t_face, "nu_w": r.nu_w - r.nu_w_top}
