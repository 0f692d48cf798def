r"""Electrostatics of the deformed cross-section with the air around it (scikit-fem).

The capacitance per unit length of a long strip is that of its cross-section, a 2-D
problem: the potential φ solves

.. math:: \nabla\cdot(\varepsilon_r \nabla\varphi) = 0
   :label: field-laplace

in the dielectric (and any insulating layer) and the air (ε_r = 1), with φ = 1 on the top
electrode and φ = 0 on the bottom one (each electrode a conductor: every node inside it
holds its potential) and no flux through the symmetry line y = 0 and the outer box. The
energy gives the capacitance per unit length of the whole section,

.. math:: C' = \frac{2W'}{V^2} = 2\,\varepsilon_0\, \varphi^\mathsf{T} K \varphi
   :label: field-capacitance

(K the stiffness matrix of Eq :eq:`field-laplace` on the half section y ≥ 0; the energy of
the whole section is twice the half's). Linear triangles (``ElementTriP1``) of scikit-fem on
a tensor grid: the section's own nodes (those of the FElupe slice,
:class:`~stretchcap.fem.Section`) and, beyond its faces, :data:`stretchcap.paper.FIELD_AIR_EXTENT`
widths of air in cells growing geometrically from the size of the section's outer cell.

The air moves with the section: its nodes take the harmonic extension of the section's
displacement (a Laplace solve per component, in the reference grid, with the section's
nodes and u = 0 on the outer box prescribed, and u_y = 0 on y = 0), so no cell is remeshed
and the same grid serves every strain; a cell turned inside out raises
:class:`~stretchcap.errors.ConvergenceError`. The fringe factor is C′ over the parallel
plate's ε0 εr w/t (w the width, t the dielectric's thickness; at rest, :func:`fringe_factor`).
scikit-fem (BSD-3) is imported inside the functions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap.errors import ConvergenceError, StretchcapError
from stretchcap.fem.mechanics import Section
from stretchcap.geometry import EPSILON_0

__all__ = ["FieldGrid", "field_grid", "section_capacitance", "fringe_factor"]


def _growing(first: float, extent: float, n: int) -> np.ndarray:
    """n cell sizes growing geometrically from ``first`` that sum to ``extent``."""
    from scipy.optimize import brentq

    if first * n >= extent:
        return np.full(n, extent / n)
    q = brentq(lambda q: first * (q**n - 1) / (q - 1) - extent, 1 + 1e-12, 1e3)
    return first * q ** np.arange(n)


@dataclass(frozen=True)
class FieldGrid:
    """The tensor grid of the electrostatic solve: the section's nodes and the air's.

    Attributes
    ----------
    y, z : ndarray
        Reference grid lines [m]; the section's are ``y[:ny]`` and ``z[j0:j0 + nz]``.
    ny, nz, j0 : int
    mesh : skfem.MeshTri
        The reference mesh (node k at ``(y[i[k]], z[j[k]])``).
    i, j : ndarray
        Grid indices of the mesh's nodes.
    """

    y: np.ndarray
    z: np.ndarray
    ny: int
    nz: int
    j0: int
    mesh: Any
    i: np.ndarray
    j: np.ndarray


def field_grid(section: Section, n_air: int, air_extent: float = paper.FIELD_AIR_EXTENT):
    """The reference grid of :func:`section_capacitance`: the section's nodes and
    ``n_air`` cells of air beyond each face, ``air_extent`` widths deep."""
    from skfem import MeshTri  # type: ignore[import-untyped]

    if n_air < 1:
        raise StretchcapError(f"field: n_air must be >= 1 (got {n_air})")
    extent = air_extent * section.width
    ys, zs = section.y, section.z
    y_air = ys[-1] + np.cumsum(_growing(ys[-1] - ys[-2], extent, n_air))
    z_top = zs[-1] + np.cumsum(_growing(zs[-1] - zs[-2], extent, n_air))
    z_bottom = zs[0] - np.cumsum(_growing(zs[1] - zs[0], extent, n_air))[::-1]
    y = np.concatenate([ys, y_air])
    z = np.concatenate([z_bottom, zs, z_top])
    mesh = MeshTri.init_tensor(y, z)
    i = np.searchsorted(y, mesh.p[0])
    j = np.searchsorted(z, mesh.p[1])
    if not (np.array_equal(y[i], mesh.p[0]) and np.array_equal(z[j], mesh.p[1])):
        raise StretchcapError("field: the mesh's nodes are not the grid's")  # pragma: no cover
    return FieldGrid(y, z, len(ys), len(zs), n_air, mesh, i, j)


def _moved_nodes(grid: FieldGrid, displacement: np.ndarray) -> np.ndarray:
    """Node positions with the section's displacement and its harmonic extension to the air."""
    from skfem import Basis, ElementTriP1, asm, condense, solve
    from skfem.models.poisson import laplace  # type: ignore[import-untyped]

    mesh = grid.mesh
    inside = (grid.i < grid.ny) & (grid.j >= grid.j0) & (grid.j < grid.j0 + grid.nz)
    outer = (grid.i == len(grid.y) - 1) | (grid.j == 0) | (grid.j == len(grid.z) - 1)
    known = np.zeros((mesh.nvertices, 2))
    known[inside] = displacement[grid.i[inside], grid.j[inside] - grid.j0]
    basis = Basis(mesh, ElementTriP1())
    a = asm(laplace, basis)
    moved = mesh.p.T.copy()
    for c in (0, 1):
        fixed = inside | outer | ((grid.i == 0) if c == 0 else False)
        if not np.any(known[:, c]):
            continue
        x = np.where(fixed, known[:, c], 0.0)
        moved[:, c] += solve(*condense(a, x=x, D=np.flatnonzero(fixed)))
    return moved


def _areas(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    a, b, c = (p[t[k]] for k in range(3))
    return 0.5 * (
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    )


def section_capacitance(
    section: Section,
    eps_r: float | Sequence[float],
    k: int | None = None,
    n_air: int = paper.SOLVE_MESH["n_air"],
    air_extent: float = paper.FIELD_AIR_EXTENT,
    grid: FieldGrid | None = None,
) -> float:
    """Capacitance per unit length of the (deformed) section, Eq :eq:`field-capacitance` [F/m].

    Parameters
    ----------
    section : Section
        The cross-section (from :func:`~stretchcap.fem.fem_strip`); the layers next to the
        dielectric are the electrodes.
    eps_r : float or sequence of float
        Relative permittivity of the dielectric, or one per layer (the electrodes' entries
        are not used) [-].
    k : int or None
        Index into ``section.strain``; None for the reference (undeformed) section.
    n_air : int
        Cells of air beyond each face.
    air_extent : float
        Depth of the air beyond each face, in widths of the strip [-].
    grid : FieldGrid, optional
        The grid from :func:`field_grid` (to reuse it over strains).

    Returns
    -------
    float
        C' [F/m] of the whole section (both halves).
    """
    from skfem import Basis, ElementTriP1, MeshTri, asm, condense, solve
    from skfem.models.poisson import laplace

    d = section.dielectric_index
    n_layers = len(section.bounds) - 1
    if not 0 < d < n_layers - 1:
        raise StretchcapError("field: the dielectric needs an electrode on each side")
    eps = (
        np.broadcast_to(np.asarray(eps_r, dtype=float), (n_layers,)).copy()
        if np.ndim(eps_r) == 0
        else np.asarray(eps_r, dtype=float)
    )
    if eps.shape != (n_layers,) or not np.all(eps > 0):
        raise StretchcapError(f"field: eps_r must be > 0, one or one per layer (got {eps_r})")
    grid = grid or field_grid(section, n_air, air_extent)
    ref = grid.mesh
    if k is None:
        p = ref.p.T
    else:
        p = _moved_nodes(grid, section.displacement[k])
        ref_area = _areas(ref.p.T, ref.t)
        if np.any(_areas(p, ref.t) * np.sign(ref_area) <= 0):
            raise ConvergenceError(
                f"field: a cell of the moved mesh turned over at strain {section.strain[k]:.4g}"
            )
    mesh = MeshTri(np.ascontiguousarray(p.T), ref.t)
    # each cell's material, from its centroid in the reference section
    yc, zc = ref.p[:, ref.t].mean(axis=1)
    layer = np.searchsorted(section.bounds, zc) - 1
    in_section = (yc < section.y[-1]) & (layer >= 0) & (layer < n_layers)
    cell_eps = np.where(in_section, eps[np.clip(layer, 0, n_layers - 1)], 1.0)
    element = ElementTriP1()
    stiffness = sum(
        value * asm(laplace, Basis(mesh, element, elements=np.flatnonzero(cell_eps == value)))
        for value in np.unique(cell_eps)
    )
    # the electrodes: every node inside them (faces included) holds its potential
    zn = grid.z[grid.j]
    b = section.bounds
    tol = 1e-9 * (b[-1] - b[0])
    in_width = grid.i < grid.ny
    bottom = in_width & (zn >= b[d - 1] - tol) & (zn <= b[d] + tol)
    top = in_width & (zn >= b[d + 1] - tol) & (zn <= b[d + 2] + tol)
    phi = top.astype(float)
    fixed = np.flatnonzero(top | bottom)
    phi = solve(*condense(stiffness, x=phi, D=fixed))
    return float(2.0 * EPSILON_0 * phi @ (stiffness @ phi))


def fringe_factor(
    section: Section,
    eps_r: float | Sequence[float],
    n_air: int = paper.SOLVE_MESH["n_air"],
    air_extent: float = paper.FIELD_AIR_EXTENT,
) -> float:
    """C′ of the section at rest over the parallel plate's ε0 εr w/t [-] (εr of the
    dielectric, w the width, t the dielectric's thickness)."""
    d = section.dielectric_index
    eps_d = float(np.asarray(eps_r, dtype=float).ravel()[d if np.ndim(eps_r) else 0])
    t = section.bounds[d + 1] - section.bounds[d]
    c = section_capacitance(section, eps_r, None, n_air, air_extent)
    return c / (EPSILON_0 * eps_d * section.width / t)
