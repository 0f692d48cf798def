r"""The solved sensor: finite elements in place of the lumped equations (extra ``fem``).

A physics-layer package: it imports numpy, scipy, FElupe and scikit-fem (these two inside
the functions) and stretchcap's physics only, never lab or workflow code.

- :mod:`~stretchcap.fem.mechanics`: the strip of a layer stack stretched with FElupe
  (:func:`fem_strip`: the mid-length cross-section as a one-cell generalized-plane-strain
  slice, or the 3-D strip between grips), its Hencky ratios averaged and at the free face,
  the deformed section (:class:`Section`), and the mesh studies (:func:`richardson`,
  :func:`convergence_study`, :func:`free_edge_difference`).
"""

from __future__ import annotations

from stretchcap.fem.mechanics import (
    DEFAULT_MESH,
    FemStripResult,
    Section,
    convergence_study,
    edge_layer_width,
    felupe_material,
    fem_strip,
    free_edge_difference,
    reference_section,
    richardson,
)

__all__ = [
    "FemStripResult",
    "Section",
    "fem_strip",
    "reference_section",
    "felupe_material",
    "free_edge_difference",
    "edge_layer_width",
    "richardson",
    "convergence_study",
    "DEFAULT_MESH",
]
