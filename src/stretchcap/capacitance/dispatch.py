"""Dispatch by model name: predict, the transition-area correction and the gauge factors."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar, overload

import numpy as np
from numpy.typing import ArrayLike

from stretchcap._arrays import Numeric, as_float_array, check_positive, check_strain, like
from stretchcap.capacitance.registry import DEFAULT_TRANSITION_FACTOR, _build, _evaluate
from stretchcap.errors import StretchcapError

__all__ = ["transition_area", "predict", "local_gauge_factor", "gauge_factor"]

_Out = TypeVar("_Out")


def transition_area(
    strain: ArrayLike,
    c0: float,
    length: float,
    transition_length: float,
    model: str = "empirical",
    transition_factor: float = DEFAULT_TRANSITION_FACTOR,
    **params: object,
) -> Numeric:
    """A model with the transition-area correction of the paper (Figure 3a).

    The stretchable length is the gauge length L plus a transition of length L_t at each end.
    The transitions strain by k times the gauge strain (the paper: k = 0.5); the total
    extension is conserved, so at nominal strain ε (extension over L + 2 L_t) the gauge
    strains by ε_g = ε (L + 2 L_t)/(L + 2 k L_t). The segments' capacitances add:

    .. math:: C = C_0 \\left[\\frac{L}{L + 2L_t} r(\\varepsilon_g) + \\frac{2L_t}{L + 2L_t} r(k\\varepsilon_g)\\right]

    with r the C/C0 of ``model``.

    Parameters
    ----------
    strain : numeric
        Nominal engineering strain of the stretchable length [-].
    c0 : float
        Capacitance of the stretchable area at rest [F].
    length : float
        Gauge length [m].
    transition_length : float
        Length of each of the two transitions [m].
    model : str
        Name of the model used in each segment.
    transition_factor : float
        k, the transition strain as a share of the gauge strain [-].
    **params
        The model's parameters (``nu_w``, ``nu_t``, ...).
    """
    lr = _build(
        model,
        {
            **params,
            "length": length,
            "transition_length": transition_length,
            "transition_factor": transition_factor,
        },
    )
    return _evaluate(lr, strain, c0, model + " (transition-corrected)")


@overload
def predict(strain: float, model: str = "empirical", **params: object) -> float: ...
@overload
def predict(strain: ArrayLike, model: str = "empirical", **params: object) -> Numeric: ...
@overload
def predict(strain: ArrayLike, model: Callable[..., _Out], **params: object) -> _Out: ...
def predict(
    strain: ArrayLike, model: str | Callable[..., _Out] = "empirical", **params: object
) -> Numeric | _Out:
    """Capacitance at ``strain`` by the model named ``model`` (or a callable).

    Parameters
    ----------
    strain : numeric
        Engineering strain [-].
    model : str or callable
        A name of :data:`MODELS` (``isotropic``, ``linear-elastic``, ``hyperelastic``,
        ``hyperelastic-incompressible``, ``empirical``, ``empirical-incompressible``, ...)
        or a function ``f(strain, **params)``.
    **params
        ``c0`` [F] and the model's ratios; ``length`` and ``transition_length`` [m] (and
        optionally ``transition_factor``) add the transition-area correction.

    Returns
    -------
    numeric
        Capacitance [F], of the kind of ``strain``.
    """
    if callable(model):
        return model(strain, **params)
    params = dict(params)
    if "c0" not in params:
        raise StretchcapError(f"model {model!r} needs c0, the capacitance at rest")
    c0 = params.pop("c0")
    return _evaluate(_build(model, params), strain, c0, model)


def local_gauge_factor(strain: ArrayLike, model: str = "empirical", **params: object) -> Numeric:
    """Local slope d(C/C0)/dε of a model at ``strain`` [-] (the sensitivity there)."""
    params = dict(params)
    params.pop("c0", None)  # the slope of C/C0 does not depend on C0
    lr = _build(model, params)
    eps = check_strain(strain)
    g, dg = lr.g_dg(eps)
    return like(np.exp(g) * dg, strain)


def gauge_factor(strain: ArrayLike, capacitance: ArrayLike, c0: float) -> Numeric:
    """Gauge factor (ΔC/C0)/ε of measured or predicted capacitance.

    At ε = 0 the ratio is 0/0; NaN is returned there (use :func:`local_gauge_factor`).

    Parameters
    ----------
    strain : numeric
        Engineering strain [-].
    capacitance : numeric
        Capacitance at ``strain`` [F].
    c0 : float
        Capacitance at rest [F].
    """
    c0 = check_positive(c0, "c0")
    eps = check_strain(strain)
    c = as_float_array(capacitance, "capacitance")
    with np.errstate(divide="ignore", invalid="ignore"):
        gf = np.where(eps != 0, (c / c0 - 1.0) / np.where(eps != 0, eps, 1.0), np.nan)
    return like(gf, strain)
