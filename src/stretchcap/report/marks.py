"""Which mean points a figure marks instead of drawing like the rest (issue 11 item 5).

A design's mean ν at a strain rests on ``n`` samples (the ``n`` column of the mean table);
it is marked when ``n`` is below :data:`stretchcap.paper.REPORT_MIN_SAMPLES`, or when it lies
more than :data:`stretchcap.paper.REPORT_OUTLIER_SIGMA` robust standard deviations from the
design's linear fit. The robust standard deviation is 1.4826 × the median absolute deviation
of the points' residuals from the fit (:func:`scipy.stats.median_abs_deviation`,
``scale="normal"``), so that one wild point (a ν_t of 0.82 at 5 % from two samples) does not
widen the band it is judged by.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.pipeline.results import MEASURED_FIT, band_flags

__all__ = ["point_marks", "ratio_warnings"]


def point_marks(mean: pd.DataFrame, fit: Callable[[np.ndarray], np.ndarray] | None) -> pd.DataFrame:
    """``few`` and ``far`` masks of a design's mean points of one direction.

    Parameters
    ----------
    mean : pandas.DataFrame
        Rows of the mean ν table (``strain`` [-], ``mean`` [-], ``n``).
    fit : callable or None
        The design's fit ν(ε) (a :class:`~stretchcap.poisson.PoissonCurve`); None marks no
        point as far.

    Returns
    -------
    pandas.DataFrame
        ``mean`` with boolean columns ``few`` (fewer than ``REPORT_MIN_SAMPLES`` samples),
        ``far`` (beyond ``REPORT_OUTLIER_SIGMA`` robust σ of the fit) and ``residual``.
    """
    from scipy.stats import median_abs_deviation

    out = mean.copy()
    n = out["n"].to_numpy(float) if "n" in out else np.full(len(out), np.inf)
    out["few"] = n < paper.REPORT_MIN_SAMPLES
    out["far"] = False
    out["residual"] = np.nan
    if fit is None or out.empty:
        return out
    residual = out["mean"].to_numpy(float) - np.asarray(fit(out["strain"].to_numpy(float)))
    out["residual"] = residual
    ok = np.isfinite(residual)
    if ok.sum() >= 3:
        sigma = float(median_abs_deviation(residual[ok], scale="normal"))
        out["far"] = ok & (np.abs(residual) > paper.REPORT_OUTLIER_SIGMA * sigma) & (sigma > 0)
    return out


def ratio_warnings(
    name: str, design: Mapping[str, Any], models: pd.DataFrame | None = None
) -> list[str]:
    """The warnings a design's row of the report carries as badges: a ratio resting on fewer
    than ``REPORT_MIN_SAMPLES`` samples, and a bootstrap that was impossible (fewer than two
    samples, or no model band drawn for the design)."""
    out = []
    for key, symbol in (("nu_w", "ν_w"), ("nu_t", "ν_t")):
        n = ((design.get("poisson") or {}).get(key) or {}).get("n_samples")
        if n is not None and n < paper.REPORT_MIN_SAMPLES:
            out.append(f"{symbol} rests on {n} sample{'s' if n != 1 else ''}")
    if design.get("warning") or not _has_band(name, models):
        out.append("no bootstrap band: too few samples to resample")
    if band_flags(design):
        out.append("band-from-one-sample: a ratio's scatter is in no band (not a 95 % band)")
    return out


def _has_band(name: str, models: pd.DataFrame | None) -> bool:
    """Whether any model curve of design ``name`` has a finite band (True when unknown)."""
    if models is None or models.empty or "lower_pf" not in models:
        return True
    rows = models[(models["design"] == name) & (models["curve"] != MEASURED_FIT)]
    return rows.empty or bool(np.isfinite(rows["lower_pf"].to_numpy(float)).any())
