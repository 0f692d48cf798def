"""Cyclic tests: cycles and branches, sensor metrics, the clock offset of a periodic test.

- :mod:`~stretchcap.cycles.segment`: cycles and loading/unloading branches of a record;
- :mod:`~stretchcap.cycles.metrics`: hysteresis, loop area, linearity, gauge factor per
  branch, repeatability, C0 drift, stabilisation and rate dependence;
- :mod:`~stretchcap.cycles.onset`: the clock offset of a periodic test anchored at the
  onset of motion;
- :mod:`~stretchcap.cycles.files`: one file (capacitance–strain, StretchSense, Bluehill) to
  its cycle report.

Definitions: ``docs/cycles.md``. A calibrated model per branch, and the branch of each
reading, are calibration's (:mod:`stretchcap.calibration.branches`): cycles imports nothing
of it.
"""

from __future__ import annotations

from stretchcap.cycles.files import CycleFile, read_cycle_file
from stretchcap.cycles.metrics import CycleMetrics, CycleReport, analyze_cycles, cycle_metrics
from stretchcap.cycles.onset import anchored_offset, motion_onset
from stretchcap.cycles.segment import Cycle, Segmentation, from_branches, noise_level, segment

__all__ = [
    "Cycle",
    "CycleFile",
    "CycleMetrics",
    "CycleReport",
    "Segmentation",
    "analyze_cycles",
    "anchored_offset",
    "cycle_metrics",
    "from_branches",
    "motion_onset",
    "noise_level",
    "read_cycle_file",
    "segment",
]
