"""The inverse of every capacitance model: strain from capacitance, vectorised and exact.

A monotone table of ln(C/C0) over the model's branch through ε = 0 gives a first guess,
refined by Newton steps (closed forms for the constant-exponent models and Eq 4); the result
is exact to better than 1e-10 in strain.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from stretchcap._arrays import Numeric, as_float_array, check_finite, check_positive, like
from stretchcap.capacitance._ratios import _LogRatio
from stretchcap.capacitance.registry import _build
from stretchcap.errors import ModelDomainError, StretchcapError

__all__ = [
    "strain_from_capacitance",
    "invertible_range",
    "strain_domain",
]

_TABLE_SIZE = 8193
_TABLE_STRAIN = (-0.9, 9.0)  # strains the inversion table spans (ours): −90 % to 900 %


@dataclass(frozen=True)
class _Branch:
    """The monotone branch of ln(C/C0) that contains ε = 0, tabulated for inversion.

    ``eps`` and ``g`` sample the branch uniformly in ln(1+ε); ``inverse`` holds ε at
    ``_TABLE_SIZE`` values of g spaced uniformly from ``g[0]`` to ``g[-1]``, so a lookup is
    an index computation instead of a binary search.
    """

    eps: np.ndarray
    g: np.ndarray
    inverse: np.ndarray

    @property
    def strain_range(self) -> tuple[float, float]:
        return float(self.eps[0]), float(self.eps[-1])


_BRANCHES: dict[tuple[Hashable, ...], _Branch] = {}
_BRANCH_CACHE_SIZE = 64


def _branch(lr: _LogRatio) -> _Branch:
    """The tabulated branch of a model, cached by the model's identity."""
    key = lr.key()
    if key is not None and key in _BRANCHES:
        return _BRANCHES[key]
    branch = _tabulate(lr)
    if key is not None:
        if len(_BRANCHES) >= _BRANCH_CACHE_SIZE:
            _BRANCHES.pop(next(iter(_BRANCHES)))
        _BRANCHES[key] = branch
    return branch


def _grid(domain: tuple[float, float]) -> np.ndarray:
    """The strains of the table: uniform in ln(1+ε), 0 on the grid (index ``_TABLE_SIZE // 2``),
    stopping just inside an open domain bound."""
    lo, hi = domain
    e_lo = max(_TABLE_STRAIN[0], lo)
    e_hi = min(_TABLE_STRAIN[1], hi)
    x_lo = np.log1p(e_lo) if e_lo > lo else np.log1p(e_lo) + 1e-12
    x_hi = np.log1p(e_hi) if e_hi < hi else np.log1p(e_hi) - 1e-9 * max(1.0, abs(np.log1p(e_hi)))
    half = _TABLE_SIZE // 2
    x = np.concatenate(
        [np.linspace(x_lo, 0.0, half, endpoint=False), np.linspace(0.0, x_hi, half + 1)]
    )
    out: np.ndarray = np.expm1(x)
    return out


def _monotone_grid(
    lr: _LogRatio, reach: tuple[float, float] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(ε, g) on the grid of the table over the branch through ε = 0: all of it, or with
    ``reach`` = (y_min, y_max) only as far out on each side as g first gets past y_min and
    y_max (or the branch ends) — the same branch for every y in that range, for less work."""
    eps = _grid(lr.domain)
    i0 = _TABLE_SIZE // 2
    lo = _outward(lr, eps[i0::-1], -1, None if reach is None else reach[0])
    hi = _outward(lr, eps[i0:], 1, None if reach is None else reach[1])
    if lo.size == 1 and hi.size == 1:
        raise ModelDomainError(
            "the model's capacitance does not increase with strain at 0: cannot invert"
        )
    return eps[i0 - lo.size + 1 : i0 + hi.size], np.concatenate([lo[::-1], hi[1:]])


def _outward(lr: _LogRatio, eps: np.ndarray, sign: int, target: float | None) -> np.ndarray:
    """g along ``eps`` (outward from ε = 0) over its run of finite values moving away from
    g(0) (rising for ``sign`` 1, falling for −1); with ``target``, evaluated on doubling
    prefixes and cut once the run gets past it."""
    n = eps.size if target is None else min(eps.size, 257)
    while True:
        with np.errstate(all="ignore"):
            g = np.asarray(lr.g(eps[:n]), float)
        steps = np.isfinite(g[1:]) & (sign * np.diff(g) > 0)
        run = _leading_true(steps)
        if run < n - 1 or target is None or n == eps.size or sign * g[-1] >= sign * target:
            return g[: run + 1]
        n = min(eps.size, 2 * n - 1)


def _tabulate(lr: _LogRatio) -> _Branch:
    eps, g = _monotone_grid(lr)
    y = np.linspace(g[0], g[-1], _TABLE_SIZE)
    inv = np.interp(y, g, eps)
    for _ in range(3):  # polish the table itself with Newton steps, kept inside the branch
        gv, dg = lr.g_dg(inv)
        inv = np.clip(inv - (gv - y) / dg, eps[0], eps[-1])
    inv[0], inv[-1] = eps[0], eps[-1]
    return _Branch(eps, g, inv)


def _leading_true(mask: np.ndarray) -> int:
    """How many values at the start of ``mask`` are True."""
    return int(mask.size if mask.all() else np.argmin(mask))


_CHUNK = 1 << 14  # values per block: keeps the Newton step's temporaries in cache


def _bracketed(
    lr: _LogRatio, y: np.ndarray, lo: np.ndarray, hi: np.ndarray, eps: np.ndarray
) -> np.ndarray:
    """Newton safeguarded by bisection inside the table's bracket [lo, hi] (g increasing)."""
    lo, hi = lo.copy(), hi.copy()
    eps = np.clip(eps, lo, hi)
    for _ in range(100):
        g, dg = lr.g_dg(eps)
        above = g > y
        hi = np.where(above, eps, hi)
        lo = np.where(above, lo, eps)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = eps - (g - y) / dg
        inside = (step > lo) & (step < hi)
        new: np.ndarray = np.where(inside, step, 0.5 * (lo + hi))
        if np.all(np.abs(new - eps) <= 1e-15 * np.maximum(1.0, np.abs(eps))):
            return new
        eps = new
    return eps


def _finish(
    lr: _LogRatio,
    y: np.ndarray,
    eps: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    strain_range: tuple[float, float],
) -> np.ndarray:
    """Roots of g(ε) = y from close guesses ``eps`` (changed in place) inside brackets
    [lo, hi]: one Newton step, then a bracketed Newton-bisection for the values whose step
    was large."""
    g, dg = lr.g_dg(eps)
    g -= y
    g /= dg
    eps -= g
    np.clip(eps, *strain_range, out=eps)
    slow = np.flatnonzero(np.abs(g) > 2e-6)
    if slow.size:
        eps[slow] = _bracketed(lr, y[slow], lo[slow], hi[slow], eps[slow])
    return eps


def _invert(lr: _LogRatio, y: np.ndarray, branch: _Branch) -> np.ndarray:
    """Strain with ln(C/C0) = y on the branch (NaN outside, and for NaN).

    A linear lookup in the inverse table (8193 points) comes within ~1e-6 of the root
    where the branch is well conditioned, and one Newton step brings it below 1e-12
    (quadratic convergence); the few values whose first step was large (near a maximum
    of C(ε), where the inverse is steep) are finished by a bracketed Newton-bisection. The tests check
    1e-10 over the whole branch.
    """
    flat = y.ravel()
    out = np.empty_like(flat)
    e_lo, e_hi = branch.strain_range
    g0, g1 = float(branch.g[0]), float(branch.g[-1])
    top = _TABLE_SIZE - 1
    scale = top / (g1 - g0)
    inv = branch.inverse
    for start in range(0, flat.size, _CHUNK):
        yc = flat[start : start + _CHUNK]
        yv = np.clip(yc, g0, g1)  # NaN stays NaN
        eps = lr.closed_inverse(yv, e_lo, e_hi)
        if eps is None:
            t = (yv - g0) * scale
            np.nan_to_num(t, copy=False, nan=0.0)
            i = np.minimum(t.astype(np.intp), top - 1)
            t -= i
            e0, e1 = inv[i], inv[i + 1]
            eps = _finish(lr, yv, e0 + t * (e1 - e0), e0, e1, (e_lo, e_hi))
        bad = ~((yc >= g0) & (yc <= g1))
        if bad.any():
            eps[bad] = np.nan
        out[start : start + _CHUNK] = eps
    return out.reshape(y.shape)


def _strains_of_one(lr: _LogRatio, y: np.ndarray) -> np.ndarray:
    """Strain with ln(C/C0) = y on one set's branch: by its cached table where it has one,
    else on the table's grid as far out as ``y`` reaches (NaN outside, and for NaN)."""
    finite = y[np.isfinite(y)]
    reach = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    key = lr.key()
    if key is not None and key in _BRANCHES:
        return _invert(lr, y, _BRANCHES[key])
    return _solve_on_grid(lr, y, *_monotone_grid(lr, reach))


def _power_strains(lrs: Sequence[_LogRatio], coef: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:func:`~stretchcap.capacitance.strains_of_parameter_sets` for sets of
    C/C0 = (1+ε)^n(ε), n a polynomial, all at once (``coef``: the exponents' coefficients,
    one row per set; ``y``: ln(C/C0), one row per set): each set's branch found on the
    table's grid, then, a block of readings at a time (:data:`_CHUNK` values), each reading
    bracketed between two grid points of its set's branch (a binary search of all rows
    together), a linear guess and one Newton step for all; the few values whose step was
    large are finished one by one."""
    grid = _grid(lrs[0].domain)
    x = np.log1p(grid)
    i0 = _TABLE_SIZE // 2
    with np.errstate(invalid="ignore"):
        lo, hi = np.nanmin(y, axis=1, initial=0.0), np.nanmax(y, axis=1, initial=0.0)
    run_lo = _outward_rows(coef, grid[i0::-1], x[i0::-1], -1, lo)
    run_hi = _outward_rows(coef, grid[i0:], x[i0:], 1, hi)
    if np.any((run_lo == 0) & (run_hi == 0)):
        raise ModelDomainError(
            "the model's capacitance does not increase with strain at 0: cannot invert"
        )
    first, last = i0 - run_lo, i0 + run_hi  # each set's branch: grid[first[i] : last[i] + 1]
    out = np.empty_like(y)
    step = max(1, _CHUNK // len(lrs))
    for start in range(0, y.shape[1], step):
        block = slice(start, start + step)
        out[:, block] = _power_block(lrs, coef, grid, x, first, last, y[:, block])
    return out


def _power_block(
    lrs: Sequence[_LogRatio],
    coef: np.ndarray,
    grid: np.ndarray,
    x: np.ndarray,
    first: np.ndarray,
    last: np.ndarray,
    y: np.ndarray,
) -> np.ndarray:
    """:func:`_power_strains` for one block of readings ``y`` (one row per set), each set's
    branch being ``grid[first[i] : last[i] + 1]`` (``x``: the grid's ln(1+ε))."""
    rows = np.arange(len(lrs))[:, None]

    def g_at(j: np.ndarray) -> np.ndarray:  # g of set i at grid point j[i, r]
        out: np.ndarray = _power_g(coef, grid[j], x[j], rows)
        return out

    with np.errstate(all="ignore"):
        inside = (y >= g_at(first[:, None])) & (y <= g_at(last[:, None]))
        j = _rows_search(g_at, first, last, np.where(inside, y, 0.0))
        e0, e1, g0, g1 = grid[j - 1], grid[j], g_at(j - 1), g_at(j)
        guess = e0 + (y - g0) / (g1 - g0) * (e1 - e0)
        out = np.where(inside, np.clip(guess, e0, e1), np.nan)
        gv, dg = _power_g(coef, out, np.log1p(out), rows, derivative=True)
        step = (gv - y) / dg
        out -= step
        out = np.clip(out, e0, e1)
        slow = np.argwhere(np.abs(step) > 2e-6)
    for i, r in slow:
        out[i, r] = _bracketed(
            lrs[i], y[i, r : r + 1], e0[i, r : r + 1], e1[i, r : r + 1], out[i, r : r + 1]
        )[0]
    return out


def _rows_search(
    g_at: Callable[[np.ndarray], np.ndarray], first: np.ndarray, last: np.ndarray, y: np.ndarray
) -> np.ndarray:
    """For each value ``y[i, r]``, the grid index j with g_i(j − 1) < y ≤ g_i(j), clipped to
    first[i] + 1 … last[i] (g_i increasing over first[i] … last[i]; ``g_at(j)`` gives g_i at
    the indices j[i, r]): a binary search of every row at once (as
    :func:`numpy.searchsorted` row by row)."""
    lo = np.broadcast_to(first[:, None], y.shape).copy()  # g(lo) < y, or lo = first
    hi = np.broadcast_to(np.maximum(last, first + 1)[:, None], y.shape).copy()  # y ≤ g(hi)
    while True:
        wide = hi - lo > 1
        if not wide.any():
            return hi
        mid = (lo + hi) // 2
        below = wide & (g_at(mid) < y)
        lo = np.where(below, mid, lo)
        hi = np.where(wide & ~below, mid, hi)


@overload
def _power_g(
    coef: np.ndarray,
    eps: np.ndarray,
    log1p_eps: np.ndarray,
    rows: slice | np.ndarray = ...,
    derivative: Literal[False] = ...,
) -> np.ndarray: ...
@overload
def _power_g(
    coef: np.ndarray,
    eps: np.ndarray,
    log1p_eps: np.ndarray,
    rows: slice | np.ndarray = ...,
    *,
    derivative: Literal[True],
) -> tuple[np.ndarray, np.ndarray]: ...
def _power_g(
    coef: np.ndarray,
    eps: np.ndarray,
    log1p_eps: np.ndarray,
    rows: slice | np.ndarray = slice(None),
    derivative: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """g = n(ε) ln(1+ε) with n(ε) = Σ coef[i, k] ε^k (Horner) for the sets ``rows``: at
    the points ``eps`` (one row for all those sets, or one row per set: ``rows`` a column
    of set indices), ``log1p_eps`` their ln(1+ε); with ``derivative``, (g, dg/dε)."""
    c = coef[rows]
    if c.ndim == 2:
        c = c[:, None, :]  # set i's coefficient k: c[i, :, k], against a row of points
    n = c[..., -1] * np.ones_like(eps)
    dn = np.zeros_like(n) if derivative else None
    for k in range(coef.shape[1] - 2, -1, -1):
        if dn is not None:  # Horner for n and dn/dε together
            dn = dn * eps + n
        n = n * eps + c[..., k]
    g = n * log1p_eps
    return g if dn is None else (g, dn * log1p_eps + n / (1.0 + eps))


_WALK_BLOCK = 64  # grid points per step of the walk: a block of all sets stays in cache


def _outward_rows(
    coef: np.ndarray, eps: np.ndarray, x: np.ndarray, sign: int, target: np.ndarray
) -> np.ndarray:
    """:func:`_outward` for every set (row of ``coef``) at once: the index along ``eps``
    (``x`` its ln(1+ε)) of the last point of each set's run, each set walked until its
    run ends or its g gets past its target.

    The walk goes block by block of :data:`_WALK_BLOCK` points, each point evaluated once
    for the sets still walking, and keeps no more than a block of g: the branch's values
    are evaluated again where a reading needs them."""
    size, sets = eps.size, coef.shape[0]
    run = np.zeros(sets, dtype=np.intp)
    walking = np.arange(sets)
    last = np.zeros(sets)  # g at each walking set's last point: g(0) = 0
    start = 1
    while walking.size and start < size:
        stop = min(size, start + _WALK_BLOCK)
        with np.errstate(all="ignore"):
            g = _power_g(coef, eps[start:stop], x[start:stop], walking)
            rises = np.isfinite(g) & (sign * np.diff(g, axis=1, prepend=last[:, None]) > 0)
        whole = rises.all(axis=1)
        run[walking] = start - 1 + np.where(whole, stop - start, rises.argmin(axis=1))
        keep = whole & (sign * g[:, -1] < sign * target[walking])
        walking, last, start = walking[keep], g[keep, -1], stop
    return run


def _solve_on_grid(lr: _LogRatio, y: np.ndarray, eps: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Strain with ln(C/C0) = y on the branch sampled by (ε, g) (NaN outside, and for NaN)."""
    flat = y.ravel()
    yv = np.clip(flat, g[0], g[-1])
    closed = lr.closed_inverse(yv, float(eps[0]), float(eps[-1]))
    if closed is not None:
        root = closed
    else:
        finite = np.nan_to_num(yv, nan=float(g[0]))
        j = np.clip(np.searchsorted(g, finite), 1, g.size - 1)
        guess = np.interp(finite, g, eps)
        root = _finish(lr, finite, guess, eps[j - 1], eps[j], (float(eps[0]), float(eps[-1])))
    root = np.where((flat >= g[0]) & (flat <= g[-1]), root, np.nan)
    return root.reshape(y.shape)


def strain_domain(model: str = "empirical", **params: object) -> tuple[float, float]:
    """Open interval of strain where a model is defined (Eq 4: below its pole), cheaply."""
    params = dict(params)
    params.pop("c0", None)
    return _build(model, params).domain


def invertible_range(model: str = "empirical", **params: object) -> dict[str, float]:
    """Range of C/C0 (and strain) over which a model can be inverted: its monotone branch
    through ε = 0, within the strains −90 % … 900 % and the model's own domain."""
    params = dict(params)
    params.pop("c0", None)
    b = _branch(_build(model, params))
    return {
        "strain_min": b.strain_range[0],
        "strain_max": b.strain_range[1],
        "ratio_min": float(np.exp(b.g[0])),
        "ratio_max": float(np.exp(b.g[-1])),
    }


@overload
def strain_from_capacitance(
    capacitance: float,
    model: str = "empirical",
    errors: Literal["raise", "nan"] = "raise",
    **params: object,
) -> float: ...
@overload
def strain_from_capacitance(
    capacitance: ArrayLike,
    model: str = "empirical",
    errors: Literal["raise", "nan"] = "raise",
    **params: object,
) -> Numeric: ...
def strain_from_capacitance(
    capacitance: ArrayLike,
    model: str = "empirical",
    errors: Literal["raise", "nan"] = "raise",
    **params: object,
) -> Numeric:
    """Strain that gives ``capacitance`` under a model: the inverse of :func:`predict`.

    Vectorised: a monotone table of ln(C/C0) over the model's branch through ε = 0 gives a
    first guess, refined by two Newton steps (closed forms for the constant-exponent models);
    the result is exact to better than 1e-10 in strain.

    Parameters
    ----------
    capacitance : numeric
        Capacitance [F].
    model : str
        A registered model name.
    errors : {"raise", "nan"}
        What to do with a capacitance the model's monotone branch does not reach (past the
        pole of Eq 4, beyond a maximum, non-positive): raise :class:`ModelDomainError`
        naming it, or return NaN there (see :func:`invertible_range` for the flag).
    **params
        ``c0`` [F] and the model's parameters, as for :func:`predict`.

    Returns
    -------
    numeric
        Engineering strain [-], of the kind of ``capacitance``.
    """
    if errors not in ("raise", "nan"):
        raise StretchcapError(f"errors = {errors!r}: expected 'raise' or 'nan'")
    params = dict(params)
    if "c0" not in params:
        raise StretchcapError(f"model {model!r} needs c0, the capacitance at rest")
    c0 = check_positive(params.pop("c0"), "c0")
    c = as_float_array(capacitance, "capacitance")
    if errors == "raise":
        check_finite(c, "capacitance")
    lr = _build(model, params)
    branch = _branch(lr)
    with np.errstate(divide="ignore", invalid="ignore"):
        y = np.log(c / c0)
    eps = _invert(lr, y, branch)
    if errors == "raise":
        bad = np.isnan(eps)
        if np.any(bad):
            i = int(np.flatnonzero(bad.ravel())[0])
            lo, hi = np.exp(branch.g[0]), np.exp(branch.g[-1])
            raise ModelDomainError(
                f"capacitance[{i}] = {float(c.ravel()[i])!r} F (C/C0 = {c.ravel()[i] / c0:.6g}) is outside "
                f"what model {model!r} gives on its monotone range: C/C0 from {lo:.6g} to {hi:.6g} "
                f"(strain {branch.strain_range[0]:.6g} to {branch.strain_range[1]:.6g})"
            )
    return like(eps, capacitance)
