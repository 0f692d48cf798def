r"""The solved sensor: finite elements in place of the lumped equations (extra ``fem``).

A physics-layer package: it imports numpy, scipy, FElupe and scikit-fem (these two inside
the functions) and stretchcap's physics only, never lab or workflow code.

- :mod:`~stretchcap.fem.mechanics`: the strip of a layer stack stretched with FElupe
  (:func:`fem_strip`: the mid-length cross-section as a one-cell generalized-plane-strain
  slice, or the 3-D strip between grips), its Hencky ratios averaged and at the free face,
  the deformed section (:class:`Section`), and the mesh studies (:func:`richardson`,
  :func:`convergence_study`);
- :mod:`~stretchcap.fem.free_edge`: the side camera's free-face ν_t against the section's
  mean (:func:`free_edge_nu_t`, :class:`FreeEdgeCorrection`, :func:`free_edge_difference`),
  the correction ``analyze --free-edge-correction`` applies;
- :mod:`~stretchcap.fem.field`: the electrostatics of the deformed section with the air
  around it (scikit-fem): capacitance per unit length and the fringe factor;
- :mod:`~stretchcap.fem.line`: the electrodes as a distributed RC line, the meter's Cp and D
  from its input impedance;
- :mod:`~stretchcap.fem.sensor`: one design solved over a strain grid (gauge, transitions and
  tabs chained), with a Richardson estimate over three meshes, the library behind
  ``stretchcap solve``.
"""

from __future__ import annotations

from stretchcap.fem.field import FieldGrid, field_grid, fringe_factor, section_capacitance
from stretchcap.fem.free_edge import (
    FREE_EDGE_MESH,
    FreeEdgeCorrection,
    free_edge_difference,
    free_edge_nu_t,
)
from stretchcap.fem.line import Segment, cp_d, line_impedance, lumped_cs
from stretchcap.fem.mechanics import (
    DEFAULT_MESH,
    FemStripResult,
    Section,
    convergence_study,
    edge_layer_width,
    felupe_material,
    fem_strip,
    reference_section,
    richardson,
)
from stretchcap.fem.sensor import ROW_KEYS, Line, SensorSolution, electrical, solve_sensor

__all__ = [
    "FemStripResult",
    "Section",
    "fem_strip",
    "reference_section",
    "felupe_material",
    "FieldGrid",
    "field_grid",
    "section_capacitance",
    "fringe_factor",
    "free_edge_difference",
    "free_edge_nu_t",
    "FreeEdgeCorrection",
    "FREE_EDGE_MESH",
    "edge_layer_width",
    "richardson",
    "convergence_study",
    "DEFAULT_MESH",
    "Segment",
    "line_impedance",
    "cp_d",
    "lumped_cs",
    "Line",
    "SensorSolution",
    "solve_sensor",
    "electrical",
    "ROW_KEYS",
]
