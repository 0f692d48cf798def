r"""Section mechanics with FElupe: the strip of a layer stack stretched (extra ``fem``).

:func:`fem_strip` models a strip of a stack in 3D: one eighth of it for a stack symmetric
about the dielectric's mid-plane (symmetry planes x = 0 at mid-length, y = 0 at mid-width,
z = 0 at the dielectric's mid-plane), one quarter of it for any other stack (the whole
thickness; u_z = 0 on the line y = 0, z = 0 holds it in place, and the section is free to
curl), trilinear hexahedra, the end x = L/2 held by a grip (axial displacement
prescribed, lateral displacements zero). With ``length=None`` the strip is infinitely long
and only its mid-length cross-section is modelled: a slice one cell long in generalized
plane strain (uniform axial stretch, cross-section free), the limit of a long strip far from
its grips. FElupe 11.3 has no generalized-plane-strain field; the slice is that field
(within 1.3e-4 of the 3-D strip at mid-length, tests/test_fem.py).

The result holds the mid-length cross-section as it deformed (:class:`Section`: the
reference node grid of the half width and the whole thickness, and the displacements of its
nodes), which :mod:`stretchcap.fem.field` solves the electrostatics on.

Mesh (graded, so that refining by 2 keeps the grading; :func:`_graded`):

- across the half width, ``n_width`` cells in geometric progression, the one at the free
  side face ``width_grading`` times narrower than the one at the centre line;
- through the thickness, ``n_layer`` cells in each half-dielectric and each electrode,
  graded by ``layer_grading`` toward every dielectric–electrode interface (where the free
  face meets the interface the stress is singular);
- along the half length, ``n_length`` cells, the one at mid-length ``length_grading`` times
  longer than the one at the grip. The field is uniform along a long strip's middle, but
  the grip, which holds the ends' lateral contraction, needs short cells: coarse cells there
  (long, thin hexahedra) stiffen the end region and change the mid-length strain by ~1 %.

The dielectric uses FElupe's three-field nearly-incompressible solid
(``SolidBodyNearlyIncompressible``, which does not lock), and so does every incompressible
material; compressible electrodes are displacement-based. Every material of the registry
maps one to one (:func:`felupe_material`; all but the neo-Hookean ones need the optional
``tensortrax`` package): :class:`~stretchcap.materials.CompressibleNeoHooke` →
``felupe.NeoHooke(mu, bulk)``; :class:`~stretchcap.materials.Hyperfoam` → FElupe's
``storakers`` (Eq :eq:`hyperfoam`); :class:`~stretchcap.materials.BlatzKo` → ``blatz_ko``
with FElupe's μ = μ/2 (FElupe writes ψ = μ (I2/I3 + 2√I3 − 5)); the incompressible
:class:`~stretchcap.materials.NeoHooke`, :class:`~stretchcap.materials.MooneyRivlin`,
:class:`~stretchcap.materials.Yeoh` and :class:`~stretchcap.materials.Ogden` → FElupe's
isochoric ``neo_hooke``, ``mooney_rivlin``, ``yeoh`` and ``ogden`` (FElupe's Ogden
μ_p = our μ_p α_p / 2, Eq :eq:`ogden`), nearly incompressible with κ = 5000 μ0
(:data:`stretchcap.paper.FEM_BULK_RATIO`).

Measured at mid-length (x = 0), from nodal displacements (exact integrals of the trilinear
field), with the axial stretch λ_L there (:eq:`fem-local-stretch`):

.. math:: \lambda_w = \frac{1}{H}\int_0^H \Big(1 + \frac{u_y(W/2, z)}{W/2}\Big)\,dz,\qquad
   \lambda_{w,\mathrm{top}} = 1 + \frac{u_y(W/2, H)}{W/2}
   :label: fem-width

.. math:: \lambda_t(y) = 1 + \frac{u_z(y, H_d/2)}{H_d/2},\qquad
   \bar\lambda_t = \frac{2}{W}\int_0^{W/2}\lambda_t(y)\,dy,\qquad
   \lambda_{t,\mathrm{face}} = \lambda_t(W/2)
   :label: fem-thickness

.. math:: \lambda_L = 1 + \frac{\langle u_x(x_1)\rangle}{x_1}
   :label: fem-local-stretch

where x_1 is the first node plane beyond mid-length and ⟨·⟩ the mean over its nodes
(u_x = 0 at x = 0 by symmetry);

with H the half-stack thickness, H_d the dielectric's thickness and W the width (reference
coordinates; for a stack that is not symmetric H is the whole stack and u_z(y, H_d/2) is
half the change of the distance between the dielectric's two interfaces): the strip's width
averaged through the thickness (the cross-section's area over its thickness), the top
surface's width, the widest point of the deformed outline (the silhouette a top-view camera
sees, ``nu_w_edge``), the dielectric's thickness averaged over the width (what sets the
capacitance) and at the free side face (the distance between the two interfaces there: what
a side-view camera sees). The centre values use the cell at y = 0. FElupe is GPL-3.0 and is
imported inside the functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.errors import ConvergenceError, StretchcapError
from stretchcap.laminate import Stack
from stretchcap.materials import (
    BlatzKo,
    CompressibleNeoHooke,
    Hyperfoam,
    Material,
    MooneyRivlin,
    NeoHooke,
    Ogden,
    Yeoh,
)

__all__ = [
    "FemStripResult",
    "Section",
    "fem_strip",
    "reference_section",
    "felupe_material",
    "edge_layer_width",
    "richardson",
    "convergence_study",
    "DEFAULT_MESH",
]

#: Mesh of :func:`~stretchcap.fem.free_edge.free_edge_difference`: the finest mesh of the convergence study in
#: docs/mechanics.md, within ≈ 1e-3 of the extrapolated free-edge differences.
DEFAULT_MESH: dict[str, int] = {"n_width": 64, "n_layer": 16}


@dataclass(frozen=True)
class Section:
    """The mid-length cross-section of a strip: a node grid and its displacements.

    The grid covers the half width y ∈ [0, W/2] (the section is symmetric about y = 0) and
    the whole thickness, z = 0 at the dielectric's mid-plane (for a symmetric stack the
    half model is mirrored about it). Node (i, j) sits at (``y[i]``, ``z[j]``) in the
    reference section and at that plus ``displacement[k, i, j]`` at ``strain[k]``.

    Attributes
    ----------
    y : ndarray
        Reference y of the grid lines, 0 to W/2 [m].
    z : ndarray
        Reference z of the grid lines, bottom to top of the stack [m].
    bounds : ndarray
        Reference z of the layers' faces, bottom to top (len(layers) + 1 values) [m].
    dielectric_index : int
        The dielectric's layer index (between ``bounds[d]`` and ``bounds[d + 1]``).
    strain : ndarray
        Applied strains [-].
    local_strain : ndarray
        Axial strain of the section [-].
    displacement : ndarray
        (u_y, u_z) of every node, shape (len(strain), len(y), len(z), 2) [m].
    """

    y: np.ndarray
    z: np.ndarray
    bounds: np.ndarray
    dielectric_index: int
    strain: np.ndarray
    local_strain: np.ndarray
    displacement: np.ndarray

    @property
    def width(self) -> float:
        """Reference width W [m]."""
        return 2.0 * float(self.y[-1])

    def nodes(self, k: int | None = None) -> np.ndarray:
        """Node positions, shape (len(y), len(z), 2): the reference ones for ``k=None``,
        else the deformed ones at ``strain[k]`` [m]."""
        ref = np.stack(np.meshgrid(self.y, self.z, indexing="ij"), axis=-1)
        return ref if k is None else ref + self.displacement[k]

    def outline(self, k: int | None = None) -> np.ndarray:
        """The deformed outline of the whole section (both halves), a closed polygon of
        shape (n, 2): the free face y = W/2 bottom to top, the top face, the mirrored
        free face and the bottom face [m]."""
        p = self.nodes(k)
        right = p[-1, :, :]  # free face, bottom to top
        top = p[::-1, -1, :]  # top face, free face to centre
        half = np.concatenate([p[:, 0, :], right, top])  # bottom face, centre to free face
        mirrored = half[::-1] * np.array([-1.0, 1.0])
        return np.concatenate([half, mirrored])


@dataclass(frozen=True)
class FemStripResult:
    """Hencky ratios −ln λ / ln λ_L at mid-length of a strip; arrays over ``strain``.

    Attributes
    ----------
    strain : ndarray
        Applied engineering strain of the strip's length (grip to grip) [-].
    local_strain : ndarray
        Axial engineering strain at mid-length (above ``strain`` for a finite strip: the
        grips hold the ends' lateral contraction, so the middle strains more); the ratios
        use this one [-].
    nu_w : ndarray
        From the strip's width averaged through the thickness, Eq :eq:`fem-width` [-].
    nu_w_top : ndarray
        From the width of the top surface [-].
    nu_w_centre : ndarray
        From the local width strain at the centre line (y = 0, z = 0) [-].
    nu_t : ndarray
        Dielectric, from its thickness averaged over the width, Eq :eq:`fem-thickness` [-].
    nu_t_face : ndarray
        Dielectric, from its thickness at the free side face [-].
    nu_t_centre : ndarray
        Dielectric, at the centre line [-].
    y : ndarray
        Reference distance of the interface nodes from the centre line [m].
    nu_t_profile : ndarray
        Dielectric's ν_t(y), shape (len(strain), len(y)) [-].
    n_cells : int
    nu_w_edge : ndarray
        From the widest point of the deformed outline (the largest half-width over the
        thickness: the silhouette of a top view) [-].
    section : Section
        The mid-length cross-section and its nodes' displacements.
    """

    strain: np.ndarray
    local_strain: np.ndarray
    nu_w: np.ndarray
    nu_w_top: np.ndarray
    nu_w_centre: np.ndarray
    nu_t: np.ndarray
    nu_t_face: np.ndarray
    nu_t_centre: np.ndarray
    y: np.ndarray
    nu_t_profile: np.ndarray
    n_cells: int
    nu_w_edge: np.ndarray
    section: Section


def _tensortrax(material: Material) -> Any:
    try:
        import felupe.constitution.tensortrax as mat

        return mat
    except (ImportError, AttributeError):
        raise StretchcapError(
            f"fem_strip: a {material.name} layer needs FElupe's tensortrax backend "
            "(pip install tensortrax)"
        ) from None


def felupe_material(material: Material, dielectric: bool = False) -> tuple[Any, float | None]:
    """FElupe's counterpart of ``material`` and the bulk modulus of the nearly-incompressible
    body it needs (None for a displacement-based body); see the module docstring.

    Parameters
    ----------
    material : Material
        Any material of :data:`stretchcap.materials.MATERIALS`.
    dielectric : bool
        True for the dielectric: a compressible neo-Hookean dielectric goes into the
        three-field body too (nearly incompressible, ν ≈ 0.47: displacement-based
        hexahedra would lock).
    """
    import felupe as fem

    if isinstance(material, CompressibleNeoHooke):
        if dielectric:
            return fem.NeoHooke(mu=material.mu), material.bulk
        return fem.NeoHooke(mu=material.mu, bulk=material.bulk), None
    bulk = paper.FEM_BULK_RATIO * material.shear_modulus
    if isinstance(material, NeoHooke):
        return fem.NeoHooke(mu=material.mu), bulk
    mat = _tensortrax(material)
    models = mat.models.hyperelastic
    if isinstance(material, Hyperfoam):
        beta = [nu / (1 - 2 * nu) for nu in material.poisson_p]
        umat = mat.Hyperelastic(
            models.storakers, mu=list(material.mu), alpha=list(material.alpha), beta=beta
        )
        return umat, None
    if isinstance(material, BlatzKo):
        return mat.Hyperelastic(models.blatz_ko, mu=material.mu / 2), None
    if isinstance(material, MooneyRivlin):
        return mat.Hyperelastic(models.mooney_rivlin, C10=material.C10, C01=material.C01), bulk
    if isinstance(material, Yeoh):
        return mat.Hyperelastic(
            models.yeoh, C10=material.C10, C20=material.C20, C30=material.C30
        ), bulk
    if isinstance(material, Ogden):
        mu = [m * a / 2 for m, a in zip(material.mu, material.alpha, strict=True)]
        return mat.Hyperelastic(models.ogden, mu=mu, alpha=list(material.alpha)), bulk
    raise StretchcapError(f"fem_strip: no FElupe counterpart for material {material.name!r}")


def _graded(length: float, n: int, ratio: float) -> np.ndarray:
    """n + 1 nodes on [0, length]; cell sizes geometric, the last ``ratio`` × the first."""
    sizes = ratio ** (np.arange(n) / max(n - 1, 1))
    return np.concatenate([[0.0], np.cumsum(sizes) / sizes.sum() * length])


def _is_symmetric(stack: Stack) -> bool:
    layers, d = stack.layers, stack.dielectric_index
    return [(u.thickness, u.material) for u in layers[d + 1 :]] == [
        (b.thickness, b.material) for b in reversed(layers[:d])
    ]


def _thickness_nodes(stack: Stack, n_layer: int, grading: float) -> tuple[np.ndarray, np.ndarray]:
    """z nodes of the whole stack (fine at each dielectric interface; z = 0 at the
    dielectric's mid-plane, a node) and the layers' faces, bottom to top."""
    d = stack.dielectric_index
    th = [u.thickness for u in stack.layers]
    bounds = np.cumsum([0.0, *th]) - (sum(th[:d]) + th[d] / 2)
    last = len(th) - 1
    parts = []
    for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        if i == d:  # two halves, fine at the interfaces
            parts += [a + _graded(-a, n_layer, grading), b - _graded(b, n_layer, grading)[::-1]]
        elif i > d:  # above: the outer layer fine at its inner face only
            parts.append(a + _graded(b - a, n_layer, grading if i == last else 1.0))
        else:
            parts.append(b - _graded(b - a, n_layer, grading if i == 0 else 1.0)[::-1])
    z = np.concatenate(parts)
    near = np.abs(z[:, None] - bounds[None, :]) < 1e-9 * (bounds[-1] - bounds[0])
    z = np.where(near.any(axis=1), bounds[near.argmax(axis=1)], z)  # faces exactly on nodes
    z = np.unique(np.round(z, 15))
    return z, bounds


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


def _ratio(lam: Any, ll: Any) -> np.ndarray:
    return -np.log(np.asarray(lam)) / np.log(np.asarray(ll))


def _bodies(fem: Any, stack: Stack, mesh: Any, bounds_z: np.ndarray, first: int) -> list:
    """One FElupe solid per layer in the mesh (layers ``first``, ``first + 1``, …, between
    the faces ``bounds_z``), on the shared mesh points."""
    d = stack.dielectric_index
    cz = mesh.points[mesh.cells].mean(axis=1)[:, 2]
    layer_of_cell = np.searchsorted(bounds_z, cz) - 1
    items = []
    for k in range(len(bounds_z) - 1):
        layer = stack.layers[first + k]
        sub = fem.Mesh(mesh.points, mesh.cells[layer_of_cell == k], mesh.cell_type)
        sub_field = fem.FieldContainer([fem.Field(fem.RegionHexahedron(sub), dim=3)])
        umat, bulk = felupe_material(layer.material, dielectric=first + k == d)
        if bulk is None:
            items.append(fem.SolidBody(umat, sub_field))
        else:
            items.append(fem.SolidBodyNearlyIncompressible(umat, sub_field, bulk=bulk))
    return items


def _strip_model(fem: Any, stack: Stack, mesh: Any, bounds_z: np.ndarray, gripped: bool):
    """Field, solid bodies and boundaries of the strip (grip held when ``gripped``): the
    eighth of a symmetric stack, else the quarter (whole thickness)."""
    half = bounds_z[0] == 0.0
    first = stack.dielectric_index if half else 0
    field = fem.FieldContainer([fem.Field(fem.RegionHexahedron(mesh), dim=3)])
    items = _bodies(fem, stack, mesh, bounds_z, first)
    f = field[0]
    end = mesh.points[:, 0].max()
    pts = mesh.points
    if half:
        hold = fem.Boundary(f, fz=0.0, skip=(1, 1, 0))
    else:  # u_z = 0 on the line y = 0, z = 0: no rigid motion, the section free to curl
        line = (np.abs(pts[:, 1]) < 1e-12) & (np.abs(pts[:, 2]) < 1e-12)
        hold = fem.Boundary(f, mask=line, skip=(1, 1, 0))
    bounds = {
        "sym-x": fem.Boundary(f, fx=0.0, skip=(0, 1, 1)),
        "sym-y": fem.Boundary(f, fy=0.0, skip=(1, 0, 1)),
        "hold-z": hold,
        "move": fem.Boundary(f, fx=end, skip=(0, 1, 1)),
    }
    if gripped:
        bounds["grip"] = fem.Boundary(f, fx=end, skip=(1, 0, 0))
    return field, items, bounds


def fem_strip(
    stack: Stack,
    length: float | None,
    width: float,
    strain: Any,
    n_length: int = 24,
    n_width: int = 16,
    n_layer: int = 4,
    width_grading: float = 20.0,
    layer_grading: float = 3.0,
    length_grading: float = 4.0,
    max_step: float = 0.5,
    whole_thickness: bool = False,
) -> FemStripResult:
    """Stretch a strip of ``stack`` in 3D with FElupe; ratios at mid-length.

    Parameters
    ----------
    stack : Stack
        Any stack of the materials FElupe has (every one of the registry). A stack
        symmetric about the dielectric's mid-plane is modelled as its upper half.
    length : float or None
        Grip-to-grip length L [m]; None for an infinitely long strip (the mid-length
        cross-section as a generalized-plane-strain slice, no grips).
    width : float
        Width W [m].
    strain : array_like
        Increasing engineering strains > 0 at which results are taken [-]; each is a load
        step continued from the previous one.
    n_length, n_width : int
        Cells along the half length (ignored for ``length=None``) and the half width.
    n_layer : int
        Cells through each half-dielectric and each other layer.
    width_grading, layer_grading, length_grading : float
        Size ratios of the largest to the smallest cell across the width (smallest at the
        free face), through each layer (smallest at the interfaces) and along the length
        (smallest at the grip) [-].
    max_step : float
        Largest strain increment of a load step [-].
    whole_thickness : bool
        Model the whole thickness even for a symmetric stack (a check of the symmetry).

    Returns
    -------
    FemStripResult
    """
    import felupe as fem

    eps = np.asarray(strain, dtype=float).ravel()
    if eps.size == 0 or np.any(eps <= 0) or np.any(np.diff(eps) <= 0):
        raise StretchcapError(f"fem_strip: strain must increase and be > 0 (got {eps})")
    if length is not None and not length > 0 or not width > 0:
        raise StretchcapError(f"fem_strip: length and width must be > 0 (got {length}, {width})")
    half = _is_symmetric(stack) and not whole_thickness
    x, y, z, faces, bounds_z = _grid_lines(
        stack, length, width, half, n_length, n_width, n_layer,
        width_grading, layer_grading, length_grading,
    )  # fmt: skip
    d = stack.dielectric_index
    mesh = fem.Grid(x, y, z)
    field, items, bounds = _strip_model(fem, stack, mesh, bounds_z, gripped=length is not None)
    end = x[-1]
    pts = mesh.points
    probe = _probes(pts, x, y, z, faces[d], faces[d + 1])
    out: dict[str, list] = {k: [] for k in ("l", "w", "w_top", "w_edge", "w_c", "t", "u")}
    previous = 0.0
    for e in eps:
        for sub in np.linspace(previous, e, int(np.ceil((e - previous) / max_step)) + 1)[1:]:
            _solve_step(fem, field, items, bounds, sub * end, sub)
        previous = e
        _read(field[0].values, pts, probe, x, y, z, faces[d + 1] - faces[d], half, out)
    section_u = np.array(out.pop("u"))
    if half:  # mirror about the dielectric's mid-plane: u_y even, u_z odd in z
        below = section_u[:, :, :0:-1] * np.array([1.0, -1.0])
        section_u = np.concatenate([below, section_u], axis=2)
    z_section = np.concatenate([-z[:0:-1], z]) if half else z
    return _strip_result(
        eps, out, pts[probe["top"], 1][probe["top_y"]], y[-1], int(mesh.ncells), section_u,
        Section(y, z_section, faces, d, eps, np.zeros(0), np.zeros(0)),
    )  # fmt: skip


def _grid_lines(
    stack: Stack, length, width, half: bool, n_length, n_width, n_layer,
    width_grading, layer_grading, length_grading,
):  # fmt: skip
    """x, y, z node lines of the strip's mesh, the layers' faces and the faces in the mesh."""
    z_all, faces = _thickness_nodes(stack, n_layer, layer_grading)
    d = stack.dielectric_index
    z, bounds_z = (z_all[z_all >= 0], faces[d + 1 :]) if half else (z_all, faces)
    if half:
        bounds_z = np.concatenate([[0.0], bounds_z])
    y = width / 2 - _graded(width / 2, n_width, width_grading)[::-1]  # fine at the free face
    if length is None:
        x = np.array([0.0, max(faces[-1], -faces[0])])
    else:
        x = length / 2 - _graded(length / 2, n_length, length_grading)[::-1]  # fine at the grip
    return x, y, z, faces, bounds_z


def reference_section(
    stack: Stack,
    width: float,
    n_width: int = 16,
    n_layer: int = 4,
    width_grading: float = 20.0,
    layer_grading: float = 3.0,
) -> Section:
    """The undeformed cross-section on the grid :func:`fem_strip` would use (no solve, no
    FElupe): for the electrostatics at rest."""
    if not width > 0:
        raise StretchcapError(f"section: width must be > 0 (got {width})")
    z, faces = _thickness_nodes(stack, n_layer, layer_grading)
    y = width / 2 - _graded(width / 2, n_width, width_grading)[::-1]
    none = np.zeros(0)
    return Section(
        y, z, faces, stack.dielectric_index, none, none, np.zeros((0, len(y), len(z), 2))
    )


def _probes(pts, x, y, z, z_bottom: float, z_top: float) -> dict[str, np.ndarray]:
    """Node masks (and orders) at mid-length where Eqs :eq:`fem-width`, :eq:`fem-thickness`
    and :eq:`fem-local-stretch` read the displacements."""
    tol = 1e-3 * min(np.diff(x).min(), np.diff(y).min(), np.diff(z).min())

    def at(axis: int, value: float) -> np.ndarray:
        return np.abs(pts[:, axis] - value) < tol

    mid = at(0, 0.0)
    face = mid & at(1, y[-1])
    top = mid & at(2, z_top)
    bottom = mid & at(2, z_bottom)
    plane = np.flatnonzero(mid)
    order = np.lexsort((pts[plane, 2], pts[plane, 1]))  # y major, z minor: the grid
    return {
        "face": face,
        "face_z": np.argsort(pts[face, 2]),
        "top_corner": face & at(2, z[-1]),
        "top": top,
        "top_y": np.argsort(pts[top, 1]),
        "bottom": bottom,
        "bottom_y": np.argsort(pts[bottom, 1]),
        "next_x": at(0, x[1]),
        "centre": mid & at(1, 0.0) & at(2, 0.0),
        "centre_next": mid & at(1, y[1]) & at(2, 0.0),
        "plane": plane[order],
    }


def _read(u, pts, p, x, y, z, h_d: float, half: bool, out: dict[str, list]) -> None:
    """The stretches of Eqs :eq:`fem-width` to :eq:`fem-local-stretch` from one state."""
    height = z[-1] - z[0]
    out["l"].append(1 + u[p["next_x"], 0].mean() / x[1])
    face_uy = u[p["face"], 1][p["face_z"]]
    out["w"].append(1 + np.trapezoid(face_uy, pts[p["face"], 2][p["face_z"]]) / (height * y[-1]))
    out["w_top"].append(1 + u[p["top_corner"], 1][0] / y[-1])
    out["w_edge"].append(1 + face_uy.max() / y[-1])
    out["w_c"].append(1 + (u[p["centre_next"], 1][0] - u[p["centre"], 1][0]) / y[1])
    top = u[p["top"], 2][p["top_y"]]
    bottom = -top if half else u[p["bottom"], 2][p["bottom_y"]]
    out["t"].append(1 + (top - bottom) / h_d)
    out["u"].append(u[p["plane"], 1:].reshape(len(y), len(z), 2))


def _strip_result(
    eps: np.ndarray,
    out: dict[str, list],
    y_nodes: np.ndarray,
    half_width: float,
    n_cells: int,
    section_u: np.ndarray,
    section: Section,
) -> FemStripResult:
    """Hencky ratios from the stretches read at each strain."""
    ll = np.array(out["l"])
    lt = np.array(out["t"])
    profile = _ratio(lt, ll[:, None])
    return FemStripResult(
        strain=eps,
        local_strain=ll - 1,
        nu_w=_ratio(out["w"], ll),
        nu_w_top=_ratio(out["w_top"], ll),
        nu_w_centre=_ratio(out["w_c"], ll),
        nu_t=_ratio(np.trapezoid(lt, y_nodes, axis=1) / half_width, ll),
        nu_t_face=profile[:, -1],
        nu_t_centre=profile[:, 0],
        y=y_nodes,
        nu_t_profile=profile,
        n_cells=n_cells,
        nu_w_edge=_ratio(out["w_edge"], ll),
        section=Section(
            section.y,
            section.z,
            section.bounds,
            section.dielectric_index,
            eps,
            ll - 1,
            section_u,
        ),  # fmt: skip
    )


def edge_layer_width(result: FemStripResult, fraction: float = 0.1) -> np.ndarray:
    """Width of the free-edge layer of the dielectric's ν_t, per strain [m].

    The largest distance from the free face at which ``|ν_t(y) − ν_t,centre|`` still exceeds
    ``fraction`` × its largest value over the width (linear interpolation between nodes).
    The largest departure, not the face's, sets the scale: ν_t(y) dips below the centre's
    a few tenths of a millimetre from the face and rises above it at the face itself.
    """
    d = np.abs(result.nu_t_profile - result.nu_t_centre[:, None])
    limit = fraction * d.max(axis=1, keepdims=True)
    dist = result.y[-1] - result.y
    out = np.empty(len(d))
    for k, (dk, lim) in enumerate(zip(d, limit[:, 0], strict=True)):
        inner = np.flatnonzero(dk > lim)[0]  # first node from the centre above the limit
        if inner == 0:
            out[k] = dist[0]
            continue
        a, b = dk[inner - 1], dk[inner]
        out[k] = np.interp(lim, [a, b], [dist[inner - 1], dist[inner]])
    return out


def richardson(
    coarse: Any, medium: Any, fine: Any, factor: float = 2.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Richardson extrapolation from three successively refined meshes.

    Observed order :math:`p = \ln(|f_1 - f_2| / |f_2 - f_3|)/\ln r` and

    .. math:: f_\infty = f_3 + \frac{f_3 - f_2}{r^p - 1},\qquad
       e = 1.25\,\frac{|f_3 - f_2|}{r^p - 1}
       :label: richardson

    (the grid convergence index of P. J. Roache, J. Fluids Eng. 116 (1994) 405,
    doi:10.1115/1.2910291). Where the three values do not converge monotonically, or
    p < 0.5, the fine value is kept and the error is ``max(|f_3 − f_2|, |f_2 − f_1|)``.

    Returns
    -------
    extrapolated, error, order : ndarray
    """
    f1, f2, f3 = (np.asarray(v, dtype=float) for v in (coarse, medium, fine))
    d12, d23 = f1 - f2, f2 - f3
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.log(np.abs(d12) / np.abs(d23)) / np.log(factor)
    ok = (d12 * d23 > 0) & (p >= 0.5) & np.isfinite(p)
    p_ok = np.where(ok, p, 1.0)
    ext = np.where(ok, f3 + (f3 - f2) / (factor**p_ok - 1), f3)
    err = np.where(ok, 1.25 * np.abs(f3 - f2) / (factor**p_ok - 1), np.maximum(abs(d23), abs(d12)))
    return ext, err, np.where(ok, p, np.nan)


def convergence_study(
    stack: Stack,
    width: float,
    strain: Any = (0.5, 1.0, 1.5),
    length: float | None = None,
    n_width: int = 8,
    n_layer: int = 2,
    levels: int = 3,
    **mesh: Any,
) -> pd.DataFrame:
    """Mesh convergence of the free-edge differences: ``levels`` meshes, each twice as fine.

    Mesh k has ``n_width`` × 2^k and ``n_layer`` × 2^k cells (and, for a finite strip,
    ``n_length`` × 2^k) with the same gradings; the last three are extrapolated with
    :func:`richardson`.

    Returns
    -------
    pandas.DataFrame
        One row per strain: for ``q`` in ``dnu_t`` (ν_t average − face), ``dnu_w`` (ν_w
        average − top) and ``edge_mm`` (:func:`edge_layer_width` [mm]) the value on every
        mesh (``q[k]``), the extrapolated value ``q``, its error estimate ``q_err`` and the
        observed order ``q_order``; also the fine mesh's centre-line ``nu_t_centre``.
    """
    eps = np.asarray(strain, dtype=float).ravel()
    base = dict(mesh)
    rows: dict[str, Any] = {"strain": eps}
    values: dict[str, list] = {"dnu_t": [], "dnu_w": [], "edge_mm": []}
    for k in range(levels):
        scale = 2**k
        m = {**base, "n_width": n_width * scale, "n_layer": n_layer * scale}
        if length is not None:
            m["n_length"] = base.get("n_length", 24) * scale
        r = fem_strip(stack, length, width, eps, **m)
        for q, v in (
            ("dnu_t", r.nu_t - r.nu_t_face),
            ("dnu_w", r.nu_w - r.nu_w_top),
            ("edge_mm", edge_layer_width(r) * 1e3),
        ):
            values[q].append(v)
            rows[f"{q}[{k}]"] = v
    rows["nu_t_centre"] = r.nu_t_centre
    for q, v in values.items():
        ext, err, order = richardson(*v[-3:])
        rows[q], rows[f"{q}_err"], rows[f"{q}_order"] = ext, err, order
    return pd.DataFrame(rows)
