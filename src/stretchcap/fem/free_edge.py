r"""The free edge: what a side camera's ν_t misses of the section's mean (extra ``fem``).

A side view sees the dielectric's thickness at the strip's free side face; the capacitance
follows the thickness averaged over the width. The two differ in a layer about a millimetre
wide at the free face, where the bonded electrodes hold the dielectric less
(docs/mechanics.md). :func:`free_edge_nu_t` solves the strip's section
(:func:`~stretchcap.fem.fem_strip`, ``length=None``: the long strip's mid-length slice) of a
given stack and width over a strain grid, on three meshes, and returns the difference

.. math:: \Delta\nu_t(\varepsilon) = \nu_{t,\mathrm{mean}}(\varepsilon)
   - \nu_{t,\mathrm{face}}(\varepsilon)
   :label: free-edge-difference

(Hencky ratios of the section's axial strain ε, Eqs :eq:`fem-thickness`), the finest mesh's
value with Richardson's error estimate (:func:`~stretchcap.fem.richardson`) and the
extrapolated value. :meth:`FreeEdgeCorrection.corrected` adds it to a measured ν_t.

A measured ratio is usually taken against the nominal strain ε_n of the whole stretchable
length, while the section seen by the camera (mid-gauge) strains by the gauge strain
ε_g = g ε_n (``gauge_per_nominal`` g = (L + 2L_t)/(L + 2kL_t), the transition model of
:func:`stretchcap.capacitance.transition_area`). The camera measures the stretch
λ_face(ε_g), so the correction is made on the logarithmic stretch, where it is exact:

.. math:: \nu_t' = \nu_t + \Delta\nu_t(\varepsilon_g)\,
   \frac{\ln(1 + \varepsilon_g)}{\ln(1 + \varepsilon_n)}
   :label: free-edge-corrected

(for g = 1 it is ν_t + Δν_t). Between the solved strains Δν_t is interpolated by a monotone
cubic; below the first and beyond the last it is held at the end value (the difference is
finite as ε → 0, the small-strain edge layer of linear elasticity).

:func:`free_edge_difference` is the one-mesh form of the same differences, both ratios.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.fem.mechanics import DEFAULT_MESH, fem_strip, richardson
from stretchcap.laminate import Stack

__all__ = [
    "FREE_EDGE_MESH",
    "FREE_EDGE_STEP",
    "FreeEdgeCorrection",
    "against_nominal",
    "free_edge_grid",
    "free_edge_meshes",
    "free_edge_nu_t",
    "free_edge_difference",
]

FREE_EDGE_MESH: Mapping[str, int] = {"n_width": 32, "n_layer": 8}
"""The finest of :func:`free_edge_nu_t`'s three meshes (ours; ``analyze --free-edge-mesh``
gives another): the others halve it twice.
On the standard section the three give Δν_t(150 %) = −0.065 ± 0.007, 0.005 from the value
extrapolated from them (−0.070; docs/physical-truth.md, "The free-edge correction in
analyze"), for ≈ 5–8 s of CPU up to 150–175 % (a quiet to a loaded machine)."""

FREE_EDGE_STEP = 0.25
"""Strain between the solved points of :func:`free_edge_nu_t` (ours); 0.1 is solved too."""


@dataclass(frozen=True)
class FreeEdgeCorrection:
    """Δν_t = ν_t,mean − ν_t,face of one section over ``strain``, Eq :eq:`free-edge-difference`.

    Attributes
    ----------
    strain : ndarray
        The section's axial strain (a sensor's gauge strain) [-].
    difference : ndarray
        Δν_t on the finest mesh: what :meth:`corrected` adds [-].
    error : ndarray
        Richardson's error estimate of ``difference`` [-].
    extrapolated : ndarray
        Δν_t extrapolated from the three meshes [-].
    order : ndarray
        The observed order behind each estimate (NaN: not monotone, or below 0.5).
    nu_t_mean, nu_t_face : ndarray
        The finest mesh's ratios [-].
    width : float
        The section's width [m].
    meshes : tuple of dict
        The three meshes, coarse to fine.
    """

    strain: np.ndarray
    difference: np.ndarray
    error: np.ndarray
    extrapolated: np.ndarray
    order: np.ndarray
    nu_t_mean: np.ndarray
    nu_t_face: np.ndarray
    width: float
    meshes: tuple[dict[str, int], ...]

    def __call__(self, strain: Any) -> np.ndarray:
        """Δν_t at the section strains ``strain`` (interpolated; held beyond the ends) [-]."""
        eps = np.clip(np.asarray(strain, dtype=float), self.strain[0], self.strain[-1])
        if self.strain.size < 2:
            return np.full(eps.shape, float(self.difference[0]))
        from scipy.interpolate import PchipInterpolator

        return np.asarray(PchipInterpolator(self.strain, self.difference)(eps))

    def corrected(self, nu_t: Any, strain: Any, gauge_per_nominal: float = 1.0) -> np.ndarray:
        """Measured Hencky ν_t at nominal ``strain`` with the free edge removed,
        Eq :eq:`free-edge-corrected`.

        Parameters
        ----------
        nu_t : array_like
            Measured ν_t (at the free face) [-].
        strain : array_like
            The nominal strain each was measured at, > 0 [-].
        gauge_per_nominal : float
            The section's strain per nominal strain, g [-].
        """
        eps = np.asarray(strain, dtype=float)
        scale = against_nominal(eps, gauge_per_nominal)
        return np.asarray(nu_t, dtype=float) + self(gauge_per_nominal * eps) * scale

    def to_dict(self) -> dict[str, Any]:
        """Plain lists and numbers (JSON), SI."""
        out: dict[str, Any] = {
            k: np.asarray(getattr(self, k), dtype=float).tolist()
            for k in (
                "strain",
                "difference",
                "error",
                "extrapolated",
                "order",
                "nu_t_mean",
                "nu_t_face",
            )  # fmt: skip
        }
        out["order"] = [None if not np.isfinite(v) else v for v in out["order"]]
        out["width_m"] = self.width
        out["meshes"] = [dict(m) for m in self.meshes]
        return out


def against_nominal(strain: Any, gauge_per_nominal: float) -> np.ndarray:
    r"""ln(1 + g ε_n)/ln(1 + ε_n): a Hencky ratio of the gauge strain g ε_n times this is the
    same stretch's ratio of the nominal strain ε_n, −ln λ/ln(1 + ε_n) [-].

    Parameters
    ----------
    strain : array_like
        The nominal strain ε_n >= 0 (at 0 the limit, g) [-].
    gauge_per_nominal : float
        The gauge's strain per nominal strain, g > 0 [-].
    """
    g = gauge_per_nominal
    if not (np.isfinite(g) and g > 0):
        raise StretchcapError(f"gauge_per_nominal must be > 0 (got {g})")
    eps = np.asarray(strain, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(eps > 0, np.log1p(g * eps) / np.log1p(eps), g)


def free_edge_grid(max_strain: float, step: float = FREE_EDGE_STEP) -> np.ndarray:
    """The solved strains: 0.1, then ``step``, 2 ``step``, … up to the first at or above
    ``max_strain`` [-]."""
    if not (np.isfinite(max_strain) and max_strain > 0):
        raise StretchcapError(f"free edge: max_strain must be > 0 (got {max_strain})")
    top = max(1, int(np.ceil(max_strain / step - 1e-9)))
    grid = np.round(step * np.arange(1, top + 1), 10)
    return np.unique(np.concatenate([[0.1], grid]))


def free_edge_meshes(
    mesh: Mapping[str, Any] | None, label: str = "free edge: mesh"
) -> tuple[dict[str, int], ...]:
    """The three meshes of :func:`free_edge_nu_t`, coarse to fine, from the finest.

    Parameters
    ----------
    mesh : mapping, optional
        The finest mesh, ``n_width`` and ``n_layer`` (None: :data:`FREE_EDGE_MESH`): whole
        numbers, multiples of 4 (halved twice exactly, the ratio 2 Richardson's estimate
        takes) and at most :data:`stretchcap.paper.FREE_EDGE_MAX_MESH`.
    label : str
        What an error message names first (``--free-edge-mesh 30,8`` on the command line).

    Raises
    ------
    StretchcapError
        A mesh that is not such, its cause named after ``label``.
    """
    fine = dict(FREE_EDGE_MESH if mesh is None else mesh)
    if set(fine) != {"n_width", "n_layer"}:
        raise StretchcapError(f"{label}: needs n_width and n_layer only (got {sorted(fine)})")
    for key, value in fine.items():
        top = paper.FREE_EDGE_MAX_MESH[key]
        whole = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
        if not whole or not 4 <= value <= top or value % 4:
            raise StretchcapError(
                f"{label}: {key} = {value!r} must be a multiple of 4 from 4 to {top} "
                "(the three meshes halve it twice)"
            )
    return tuple({k: int(v) // 2**j for k, v in fine.items()} for j in (2, 1, 0))


def free_edge_nu_t(
    stack: Stack,
    width: float,
    max_strain: float,
    mesh: Mapping[str, int] | None = None,
    step: float = FREE_EDGE_STEP,
) -> FreeEdgeCorrection:
    """Solve the section of ``stack`` and ``width`` for Δν_t (Eq :eq:`free-edge-difference`)
    up to ``max_strain``, on three meshes.

    Parameters
    ----------
    stack : Stack
        The layer stack (any of :func:`~stretchcap.fem.fem_strip`'s).
    width : float
        The strip's width at rest [m].
    max_strain : float
        The largest section strain needed [-] (the grid's last point is at or above it).
    mesh : mapping, optional
        The finest mesh, ``n_width`` and ``n_layer`` (default :data:`FREE_EDGE_MESH`); the
        other two halve it once and twice (:func:`free_edge_meshes`, which checks it).
    step : float
        Strain between solved points [-].

    Returns
    -------
    FreeEdgeCorrection
    """
    meshes = free_edge_meshes(mesh, "free edge: mesh")
    grid = free_edge_grid(max_strain, step)
    runs = [
        fem_strip(stack, None, width, grid, n_width=m["n_width"], n_layer=m["n_layer"])
        for m in meshes
    ]
    diffs = [r.nu_t - r.nu_t_face for r in runs]
    ext, err, order = richardson(*diffs)
    return FreeEdgeCorrection(
        strain=grid,
        difference=diffs[-1],
        error=err,
        extrapolated=ext,
        order=order,
        nu_t_mean=runs[-1].nu_t,
        nu_t_face=runs[-1].nu_t_face,
        width=float(width),
        meshes=meshes,
    )


def free_edge_difference(
    stack: Stack, length: float | None, width: float, strain: Any, **mesh: Any
) -> dict[str, np.ndarray]:
    """Width-averaged minus free-face ratios of a strip, the correction to side-view data.

    Parameters
    ----------
    stack, length, width, strain
        As :func:`fem_strip`. ``length=None`` (a long strip's mid-length cross-section, the
        slice; right for L/w >= 10) takes ≈ 2 s per strain step; a finite length runs the 3D
        strip with ``n_length`` = 24 times as many cells.
    **mesh
        Mesh keywords of :func:`fem_strip`; default :data:`DEFAULT_MESH`, converged to
        ≈ 1e-3 (docs/mechanics.md).

    Returns
    -------
    dict
        ``nu_t`` = ν_t(width average) − ν_t(side face) and ``nu_w`` = ν_w(through-thickness
        average) − ν_w(top surface) [-], over ``strain``; add to a measured ratio with
        :func:`stretchcap.laminate.free_edge_correction`.
    """
    r = fem_strip(stack, length, width, strain, **{**DEFAULT_MESH, **mesh})
    return {"strain": r.strain, "nu_t": r.nu_t - r.nu_t_face, "nu_w": r.nu_w - r.nu_w_top}
