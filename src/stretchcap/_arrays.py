"""Small helpers shared by the numerical modules: validation and type preservation.

Public functions accept a scalar, a NumPy array or a pandas Series and return the same
kind: :func:`as_float_array` turns the input into an array and :func:`like` turns a
result back into the input's kind.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from stretchcap.errors import StretchcapError


def as_float_array(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a float ndarray, refusing what cannot be one, with its name."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise StretchcapError(f"{name} = {value!r} is not numeric") from None
    return arr


def check_finite(arr: np.ndarray, name: str) -> None:
    """Refuse NaN or infinite entries, naming the first one."""
    bad = ~np.isfinite(arr)
    if np.any(bad):
        idx = np.flatnonzero(bad.ravel())[0]
        raise StretchcapError(f"{name}[{idx}] = {float(arr.ravel()[idx])!r} is not a finite number")


def check_strain(value: Any, name: str = "strain") -> np.ndarray:
    """Engineering strain as an array: finite and greater than -1 (a positive length)."""
    arr = as_float_array(value, name)
    check_finite(arr, name)
    low = arr <= -1.0
    if np.any(low):
        idx = np.flatnonzero(low.ravel())[0]
        raise StretchcapError(
            f"{name}[{idx}] = {float(arr.ravel()[idx])!r}: a strain must be > -1 (positive length)"
        )
    return arr


def check_positive(value: Any, name: str) -> float:
    """A positive, finite scalar parameter."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise StretchcapError(f"{name} = {value!r} is not a number") from None
    if not np.isfinite(v) or v <= 0:
        raise StretchcapError(f"{name} = {value!r} must be a positive finite number")
    return v


def like(result: Any, template: Any) -> Any:
    """Return ``result`` in the kind of ``template``: float, ndarray (its shape) or Series."""
    values = np.asarray(result, dtype=float)
    if _is_series(template):
        import pandas as pd

        return pd.Series(values.ravel(), index=template.index, name=template.name)
    if np.ndim(template) == 0 and values.size == 1:
        return float(values.ravel()[0])
    if values.size == np.size(template):
        return values.reshape(np.shape(template))
    return values


def _is_series(obj: Any) -> bool:
    mod = type(obj).__module__
    return mod.startswith("pandas") and type(obj).__name__ == "Series"
