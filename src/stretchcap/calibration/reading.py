"""Readings through a model file (``stretchcap strain --model-file``): strain with its band,
prediction interval, flags and notes, by branch and at a trial; and a reading table for a
stream of readings (``stretchcap live``)."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from stretchcap import paper
from stretchcap.calibration.model import (
    FLAG_BAND_ONE_SAMPLE,
    NOTE_BAND_ONE_SAMPLE,
    NOTE_NO_SCATTER,
    CalibratedModel,
    StrainReading,
)
from stretchcap.errors import StretchcapError
from stretchcap.io.model_file import BRANCHES


class ReadingTable:
    """:meth:`CalibratedModel.strain` of one reading at a time, at the cost of an
    interpolation (``stretchcap live``: the band's parameter draws are the costly part).

    Built once: the model's band and prediction interval at ``points`` capacitances spanning
    its calibrated strain range (at ``trial``'s drift). A reading inside that span gets its
    strain and flags from the model itself and the four bounds by linear interpolation in
    capacitance (they are smooth in C: the error is below 1e-5 strain for the default grid,
    ``tests/test_calibration.py``); a reading outside it, or a model whose curve does not
    rise over the range, is read by :meth:`CalibratedModel.strain` directly.
    """

    def __init__(
        self,
        model: CalibratedModel,
        trial: float | None = None,
        points: int = paper.READING_TABLE_POINTS,
    ) -> None:
        self.model, self.trial = model, trial
        lo, hi = model.strain_range
        c = np.asarray(model.predict(np.linspace(lo, hi, points)), dtype=float)
        if trial is not None:
            c = c * np.exp(model.trial_drift(trial, c.shape)[0])
        self._c: np.ndarray | None = None
        if np.all(np.isfinite(c)) and np.all(np.diff(c) > 0):
            r = model.strain(c, trial=trial)
            self._c = c
            bounds = (r.lower, r.upper, r.prediction_lower, r.prediction_upper)
            self._bounds = [np.asarray(v, dtype=float) for v in bounds]

    def read(self, capacitance: float) -> StrainReading:
        """The reading [F] as :meth:`CalibratedModel.strain` gives it (scalars)."""
        c = float(capacitance)
        if self._c is None or not self._c[0] <= c <= self._c[-1]:
            return self.model.strain(c, trial=self.trial)
        eps = float(self.model.exact_strain(c, trial=self.trial))
        lower, upper, p_lower, p_upper = (float(np.interp(c, self._c, b)) for b in self._bounds)
        return StrainReading(
            eps, lower, upper, str(self.model.flags(eps, self.trial)), p_lower, p_upper
        )


def strain_from_model_file(
    model_file: str | os.PathLike[str],
    readings_csv: str | os.PathLike[str] | None = None,
    values_pf: Sequence[float] = (),
    branch: str | None = None,
    trial: float | None = None,
    band: bool = True,
) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """Strain with its band, prediction interval and flags for readings through a model file.

    Parameters
    ----------
    model_file : path
        A model file (docs/model-file.md).
    readings_csv : path, optional
        READINGS.csv: ``capacitance_pf`` (or ``capacitance_f``, or its only numeric column,
        in pF), optionally ``time_s``, passed through.
    values_pf : sequence of float
        Readings [pF], used when there is no CSV.
    branch : {None, "loading", "unloading", "auto"}
        None: the file's top-level model; a branch's model (the file must carry branches);
        ``"auto"``: each reading's branch from the direction of change across the readings
        in the order given (:func:`stretchcap.calibration.stream_branches`).
    trial : float, optional
        The readings' trial on the calibration's count (1 … K, K + 1 the next one:
        :meth:`CalibratedModel.trial_drift`): read by the curve shifted by the drift to it,
        the drift's extrapolation variance in the prediction interval.
    band : bool
        Compute the curve's confidence band (one inversion per draw and reading). False:
        no ``strain_lower``/``strain_upper`` columns, a note says so. With the band, at most
        :data:`stretchcap.paper.MAX_BAND_READINGS` readings.

    Returns
    -------
    columns : dict
        ``time_s`` (when the CSV has it), ``capacitance_pf``, ``strain``, ``strain_lower``,
        ``strain_upper`` (the curve's 95 % confidence band), ``prediction_lower``,
        ``prediction_upper`` (one reading's 95 % prediction interval; NaN without a residual
        scatter), ``branch`` (when ``branch`` is given), ``flags``.
    extra : dict
        ``design``, ``model``, ``c0_pf``, ``valid_strain_range``, ``model_file``, ``branch``
        (the file model's branch), ``trial`` (as given, or None), ``notes`` (the drift's
        from the file's top-level model), ``title``.
    """
    model = CalibratedModel.from_json(model_file)
    columns: dict[str, np.ndarray] = {}
    if readings_csv is not None:
        from stretchcap.io.readings import read_readings  # pandas: only for a CSV

        time_s, c = read_readings(readings_csv)
        if time_s is not None:
            columns["time_s"] = time_s
    else:
        if not values_pf:
            raise StretchcapError("strain_from_model_file: give readings_csv or values_pf")
        c = np.asarray(values_pf, float) * 1e-12
    if band and c.size > paper.MAX_BAND_READINGS:
        raise StretchcapError(
            f"{c.size} readings: the confidence band is computed for at most "
            f"{paper.MAX_BAND_READINGS} (one inversion per draw and reading); "
            "pass --no-band (band=False) for strain and its prediction interval alone"
        )
    if branch not in (None, "auto", *BRANCHES):
        raise StretchcapError(f"branch = {branch!r}: expected loading, unloading or auto")
    if branch == "auto":
        from stretchcap.calibration.branches import stream_branches

        model.for_branch("loading")  # refuses a file without branches
        labels = stream_branches(c)
    else:
        labels = np.full(np.shape(c), branch or "")
    r = _read_by_branch(model, c, labels, trial, band)
    columns.update(capacitance_pf=c * 1e12, strain=r.strain)
    columns.update({"strain_lower": r.lower, "strain_upper": r.upper} if band else {})
    columns.update(prediction_lower=r.prediction_lower, prediction_upper=r.prediction_upper)
    if branch is not None:
        columns["branch"] = labels
    columns["flags"] = r.flags
    return columns, _extra(model, model_file, trial, band)


NOTE_NO_BAND = "no confidence band computed (--no-band): strain_lower/upper left out"


def _extra(
    model: CalibratedModel, model_file: str | os.PathLike[str], trial: float | None, band: bool
) -> dict[str, object]:
    """The ``extra`` of :func:`strain_from_model_file`: the model, its notes, a title."""
    lo, hi = model.strain_range
    notes = [] if model.residual_scatter is not None else [NOTE_NO_SCATTER]
    drift = model.drift_note(trial)
    notes += [] if drift is None else [drift]
    one_sample = FLAG_BAND_ONE_SAMPLE in model.band_flags
    if one_sample:
        notes.append(NOTE_BAND_ONE_SAMPLE)
    if not band:
        notes.append(NOTE_NO_BAND)
    band_text = (
        "no 95 % band of the curve (--no-band)"
        if not band
        else "no 95 % band of the curve (band-from-one-sample)"
        if one_sample
        else "95 % band of the curve (strain_lower/upper)"
    )
    return {
        "design": model.design,
        "model": model.model,
        "c0_pf": model.c0 * 1e12,
        "valid_strain_range": [lo, hi],
        "model_file": str(model_file),
        "branch": model.branch,
        "trial": trial,
        "notes": notes,
        "title": f"{model.design} ({model.model}); calibrated {100 * lo:.3g} to {100 * hi:.3g} % strain, "
        f"{band_text} and prediction interval of one reading "
        "(prediction_lower/upper)" + "".join(f"; {n}" for n in notes),
    }


def _read_by_branch(
    model: CalibratedModel,
    c: np.ndarray,
    labels: np.ndarray,
    trial: float | None = None,
    band: bool = True,
) -> StrainReading:
    """Each reading read by the model of its label (``""``: the model itself)."""
    keys = ("strain", "lower", "upper", "prediction_lower", "prediction_upper")
    out = {k: np.full(c.shape, np.nan) for k in keys}
    flags = np.full(c.shape, "", dtype=object)
    for b in dict.fromkeys(labels.tolist()):  # np.unique of strings imports numpy.ma
        rows = labels == b
        reading = model.for_branch(str(b) or None).strain(c[rows], trial=trial, band=band)
        for k in keys:
            out[k][rows] = getattr(reading, k)
        flags[rows] = reading.flags
    return StrainReading(flags=flags.astype(str), **out)


ReadingTable.__module__ = "stretchcap.calibration"  # its public home, as the model's
