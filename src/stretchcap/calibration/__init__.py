r"""The calibrated sensor model: strain read from capacitance with a band, and calibration.

A :class:`CalibratedModel` is everything a controller needs to turn a capacitance reading
into strain: a registered capacitance model of :mod:`stretchcap.capacitance` with its C0
and parameters, the strain range the data covered, bootstrap draws of the parameters for
the uncertainty of a reading, and where it came from. ``stretchcap analyze`` writes one per
design (``model-<design>.json``); :func:`calibrate` makes one from capacitance against
strain alone, fitting the effective exponent of Eq 5,

.. math:: \ln(C/C_0) = n(\varepsilon)\,\ln(1+\varepsilon), \qquad
          n(\varepsilon) = 1 - \nu_w(\varepsilon) + \nu_t(\varepsilon)            (5')

A model also carries the residual scatter of the readings about its curve (in ln C), for
the prediction interval of one reading, and may carry one model per branch (loading,
unloading) of a hysteretic sensor.

The package: :mod:`~stretchcap.calibration.model` (the model, its readings, its file),
:mod:`~stretchcap.calibration.fit` (:func:`calibrate`, and :func:`calibrate_branches`, one
model per branch), :mod:`~stretchcap.calibration.branches` (:class:`BranchModels`, and each
reading's branch in a stream or a calibration file) and :mod:`~stretchcap.calibration.reading` (readings through
a model file).

The objects here are SI (F, m). The model file (schema version 5, ``docs/model-file.md``)
is read and written by :mod:`stretchcap.io.model_file` as plain data, which
:meth:`CalibratedModel.from_dict` turns into the object; the file speaks the field's units
(pF, mm).

The names below are imported from their modules on first use (PEP 562): reading a model
file imports neither the fit nor the calibration-data reader.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from stretchcap._lazy import attach

if TYPE_CHECKING:
    from stretchcap.calibration.branches import BranchModels, branch_labels, stream_branches
    from stretchcap.calibration.fit import calibrate, calibrate_branches
    from stretchcap.calibration.model import (
        BRANCHES,
        FLAG_BAND_ONE_SAMPLE,
        FLAG_DRIFT_EXTRAPOLATED,
        FLAG_OUT_OF_RANGE,
        FLAG_OUTSIDE,
        NOTE_NO_SCATTER,
        SCHEMA_VERSION,
        CalibratedModel,
        StrainReading,
    )
    from stretchcap.calibration.reading import ReadingTable, strain_from_model_file
    from stretchcap.io.calibration_data import CalibrationData as CalibrationData
    from stretchcap.io.calibration_data import read_calibration_data as read_calibration_data

__all__ = [
    "SCHEMA_VERSION",
    "BRANCHES",
    "NOTE_NO_SCATTER",
    "FLAG_OUTSIDE",
    "FLAG_OUT_OF_RANGE",
    "FLAG_BAND_ONE_SAMPLE",
    "FLAG_DRIFT_EXTRAPOLATED",
    "CalibratedModel",
    "StrainReading",
    "ReadingTable",
    "strain_from_model_file",
    "calibrate",
    "calibrate_branches",
    "BranchModels",
    "branch_labels",
    "stream_branches",
]

_WHERE = {
    "calibrate": "stretchcap.calibration.fit",
    "calibrate_branches": "stretchcap.calibration.fit",
    "BranchModels": "stretchcap.calibration.branches",
    "stream_branches": "stretchcap.calibration.branches",
    "branch_labels": "stretchcap.calibration.branches",
    **dict.fromkeys(
        [
            "BRANCHES",
            "FLAG_BAND_ONE_SAMPLE",
            "FLAG_DRIFT_EXTRAPOLATED",
            "FLAG_OUT_OF_RANGE",
            "FLAG_OUTSIDE",
            "NOTE_NO_SCATTER",
            "SCHEMA_VERSION",
            "CalibratedModel",
            "StrainReading",
        ],
        "stretchcap.calibration.model",
    ),
    "ReadingTable": "stretchcap.calibration.reading",
    "strain_from_model_file": "stretchcap.calibration.reading",
    # for the callers of calibrate (their home is stretchcap.io.calibration_data)
    "CalibrationData": "stretchcap.io.calibration_data",
    "read_calibration_data": "stretchcap.io.calibration_data",
}
__getattr__, __dir__ = attach(__name__, _WHERE, ("branches", "fit", "model", "reading"))
