"""Small helpers shared by the numerical modules: validation and type preservation.

Public functions accept a scalar, a NumPy array or a pandas Series and return the same
kind: :func:`as_float_array` turns the input into an array and :func:`like` turns a
result back into the input's kind.
"""

from __future__ import annotations

from typing import (
    TYPE_CHECKING,
    Any,
    SupportsFloat,
    SupportsIndex,
    TypeAlias,
    TypeGuard,
    Union,
    overload,
)

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stretchcap.errors import StretchcapError

if TYPE_CHECKING:
    import pandas as pd

FloatArray: TypeAlias = NDArray[np.float64]
"""A float64 array, what the numerical functions compute in and return."""

# pandas named as a string: the modules that return this kind do not import pandas
Numeric: TypeAlias = Union[float, FloatArray, "pd.Series[float]"]
"""What a function that keeps its input's kind returns (:func:`like`): a float for a
scalar, an array of the input's shape, or a Series on the input's index."""


def as_float_array(value: object, name: str) -> FloatArray:
    """Return ``value`` as a float ndarray, refusing what cannot be one, with its name."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise StretchcapError(f"{name} = {value!r} is not numeric") from None
    return arr


def check_finite(arr: np.ndarray, name: str, allow_nan: bool = False) -> None:
    """Refuse NaN (unless ``allow_nan``) or infinite entries, naming the first one."""
    bad = np.isinf(arr) if allow_nan else ~np.isfinite(arr)
    if np.any(bad):
        idx = np.flatnonzero(bad.ravel())[0]
        raise StretchcapError(f"{name}[{idx}] = {float(arr.ravel()[idx])!r} is not a finite number")


def check_strain(value: object, name: str = "strain", allow_nan: bool = False) -> FloatArray:
    """Engineering strain as an array: finite (or NaN, with ``allow_nan``: a reading no
    model read) and greater than -1 (a positive length)."""
    arr = as_float_array(value, name)
    check_finite(arr, name, allow_nan)
    low = arr <= -1.0
    if np.any(low):
        idx = np.flatnonzero(low.ravel())[0]
        raise StretchcapError(
            f"{name}[{idx}] = {float(arr.ravel()[idx])!r}: a strain must be > -1 (positive length)"
        )
    return arr


def as_float(value: object, name: str) -> float:
    """``float(value)``, refusing what is not a number with its name."""
    if isinstance(value, str | bytes | SupportsFloat | SupportsIndex):
        try:
            return float(value)
        except (TypeError, ValueError):
            pass
    raise StretchcapError(f"{name} = {value!r} is not a number")


def check_positive(value: object, name: str) -> float:
    """A positive, finite scalar parameter."""
    v = as_float(value, name)
    if not np.isfinite(v) or v <= 0:
        raise StretchcapError(f"{name} = {value!r} must be a positive finite number")
    return v


@overload
def like(result: ArrayLike, template: float) -> float: ...
@overload
def like(result: ArrayLike, template: pd.Series[Any]) -> pd.Series[float]: ...
@overload
def like(result: ArrayLike, template: ArrayLike) -> Numeric: ...
def like(result: ArrayLike, template: ArrayLike) -> Numeric:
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


def _is_series(obj: object) -> TypeGuard[pd.Series[Any]]:
    mod = type(obj).__module__
    return mod.startswith("pandas") and type(obj).__name__ == "Series"


def nan_percentiles(values: ArrayLike, q: ArrayLike) -> FloatArray:
    """``np.nanpercentile(values, q, axis=0)`` (its default ``linear`` method), without the
    import of ``numpy.ma`` that numpy's quantiles make on their first call (10–25 ms of the
    start of ``stretchcap strain --model-file``, issue 13 item 3).

    Percentile p of the n non-NaN values x₍₀₎ ≤ … ≤ x₍ₙ₋₁₎ of a column is
    x₍ᵢ₎ + f (x₍ᵢ₊₁₎ − x₍ᵢ₎) with i + f = p (n − 1)/100 (Hyndman & Fan's type 7); NaN for a
    column without values. Equal to numpy's to rounding (tests/test_calibration.py).
    """
    s = np.sort(np.asarray(values, float), axis=0)  # NaN sorts last
    n = np.sum(~np.isnan(s), axis=0)
    out = []
    for p in np.atleast_1d(q):
        h = np.maximum(n - 1, 0) * (float(p) / 100.0)
        i = np.minimum(np.floor(h).astype(np.intp), np.maximum(n - 2, 0))
        f = h - i
        lo = np.take_along_axis(s, i[None], axis=0)[0]
        hi = np.take_along_axis(s, np.minimum(i + 1, np.maximum(n - 1, 0))[None], axis=0)[0]
        out.append(np.where(n > 0, lo + f * (hi - lo), np.nan))
    return np.array(out)
