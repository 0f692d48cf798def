"""Hysteresis in a calibration: one calibrated model per branch, and each reading's branch.

A sensor with hysteresis gives a different capacitance at the same strain on loading and on
unloading, so one calibration (usually the loading branch) misreads the other branch.
:class:`BranchModels` holds one :func:`~stretchcap.calibration.calibrate` model per branch
(:func:`~stretchcap.calibration.calibrate_branches` fits them, beside :func:`calibrate`
whose branches it makes) and chooses the branch from the direction in which the capacitance
changes in a stream (C rises with strain, so a rise is loading: :func:`stream_branches`).
:func:`branch_labels` gives the branch of each reading of a calibration file: the file's
labels, or the cycles :func:`stretchcap.cycles.segment` finds in it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from stretchcap._arrays import as_float_array
from stretchcap.calibration.model import CalibratedModel, StrainReading
from stretchcap.errors import StretchcapError
from stretchcap.io.model_file import BRANCHES

if TYPE_CHECKING:
    from stretchcap.io.calibration_data import CalibrationData

__all__ = ["BranchModels", "branch_labels", "stream_branches"]


def stream_branches(capacitance: ArrayLike, deadband: float = 0.0) -> np.ndarray:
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

    def strain(self, capacitance: ArrayLike, branch: str = "loading") -> StrainReading:
        """Strain [-] read from ``capacitance`` [F] by one branch's model, with its band."""
        if branch not in BRANCHES:
            raise StretchcapError(f"branch = {branch!r}: expected 'loading' or 'unloading'")
        model: CalibratedModel = getattr(self, branch)
        return model.strain(capacitance)

    def read_stream(
        self, capacitance: ArrayLike, deadband: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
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


def branch_labels(data: CalibrationData) -> np.ndarray | None:
    """The branch of each reading of a calibration file, for ``calibrate(direction=...)``.

    The file's own labels when it has them (:attr:`CalibrationData.direction
    <stretchcap.io.calibration_data.CalibrationData.direction>`: a ``direction`` column,
    StretchSense's IN/DE); otherwise the readings are taken to be in time order and each
    trial's record (the lengths when the file gave lengths, else the strain) is segmented
    into cycles (:func:`stretchcap.cycles.segment`): ``"loading"``, ``"unloading"``, or
    ``""`` for a reading of neither. None when the file has no labels and no trial holds
    both a loading and an unloading branch.
    """
    if data.direction is not None:
        return data.direction
    return _segmented(data.strain if data.length is None else data.length, data.groups)


def _segmented(record: np.ndarray, groups: np.ndarray | None) -> np.ndarray | None:
    """Branch labels from segmenting each trial's strain (or length) record in file order;
    None when no trial holds a complete cycle."""
    import pandas as pd

    from stretchcap.cycles.segment import segment  # SciPy: only for a file without labels

    labels = np.full(record.size, "", dtype=object)
    trials = np.zeros(record.size, int) if groups is None else pd.factorize(groups)[0]
    for g in np.unique(trials):
        rows = np.flatnonzero(trials == g)
        if rows.size < 4 or not np.all(np.isfinite(record[rows])):
            continue
        try:
            cycles = segment(record[rows]).cycles
        except StretchcapError:  # a record the segmentation refuses: one branch only
            continue
        for cycle in cycles:
            labels[rows[cycle.loading]] = "loading"
            labels[rows[cycle.unloading]] = "unloading"
    out = labels.astype(str)
    return out if np.isin(BRANCHES, out).all() else None
