"""Hysteresis in a calibration: one calibrated model per branch, and each reading's branch.

A sensor with hysteresis gives a different capacitance at the same strain on loading and on
unloading, so one calibration (usually the loading branch) misreads the other branch.
:class:`BranchModels` holds one :func:`~stretchcap.calibration.calibrate` model per branch
(:func:`~stretchcap.calibration.calibrate_branches` fits them, beside :func:`calibrate`
whose branches it makes) and chooses the branch from the direction in which the capacitance
changes in a stream (C rises with strain, so a rise is loading: :func:`stream_branches`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from stretchcap._arrays import as_float_array
from stretchcap.calibration.model import CalibratedModel, StrainReading
from stretchcap.errors import StretchcapError
from stretchcap.io.model_file import BRANCHES

__all__ = ["BranchModels", "stream_branches"]


def stream_branches(capacitance: Any, deadband: float = 0.0) -> np.ndarray:
    """The branch of each reading of a stream, from the direction of change of C.

    A reading more than ``deadband`` [F] above the last turning level is loading, more than
    ``deadband`` below it unloading; otherwise the branch stays what it was (the first
    readings: loading).
    """
    c = as_float_array(capacitance, "capacitance").ravel()
    out = np.empty(c.size, dtype=object)
    branch, anchor = "loading", c[0] if c.size else 0.0
    for i, v in enumerate(c):
        if v > anchor + deadband:
            branch = "loading"
        elif v < anchor - deadband:
            branch = "unloading"
        anchor = max(anchor, v) if branch == "loading" else min(anchor, v)
        out[i] = branch
    return out.astype(str)


@dataclass(frozen=True)
class BranchModels:
    """A calibrated model per branch (:func:`~stretchcap.calibration.calibrate_branches`)."""

    loading: CalibratedModel
    unloading: CalibratedModel

    def strain(self, capacitance: Any, branch: str = "loading") -> StrainReading:
        """Strain [-] read from ``capacitance`` [F] by one branch's model, with its band."""
        if branch not in BRANCHES:
            raise StretchcapError(f"branch = {branch!r}: expected 'loading' or 'unloading'")
        model: CalibratedModel = getattr(self, branch)
        return model.strain(capacitance)

    def read_stream(self, capacitance: Any, deadband: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(strain [-], branch) of each reading of a stream in time order (branch chosen by
        :func:`stream_branches`)."""
        c = as_float_array(capacitance, "capacitance").ravel()
        branch = stream_branches(c, deadband)
        eps = np.where(
            branch == "loading",
            self.loading.exact_strain(c),
            self.unloading.exact_strain(c),
        )
        return eps, branch
