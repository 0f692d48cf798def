"""The built-in capacitance models (Eqs 4-6 of the paper, the effective exponent, the laminate).

One public, pure function per model, each registered with its parameter table through
:func:`stretchcap.capacitance.register_model` at import.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import Numeric
from stretchcap.capacitance._ratios import (
    _Laminate,
    _lr_empirical,
    _lr_empirical_inc,
    _lr_exponent,
    _lr_hyper,
    _lr_hyper_inc,
    _lr_isotropic,
    _lr_linear,
)
from stretchcap.capacitance.registry import ModelParameter, _evaluate, register_model
from stretchcap.poisson import NuLike

if TYPE_CHECKING:
    from stretchcap.laminate import Stack

__all__ = [
    "isotropic",
    "linear_elastic",
    "hyperelastic",
    "hyperelastic_incompressible",
    "empirical",
    "empirical_incompressible",
    "effective_exponent",
    "laminate",
    "DEFAULT_INCOMPRESSIBLE_SUM",
]

DEFAULT_INCOMPRESSIBLE_SUM = paper.INCOMPRESSIBLE_SUM
"""ν_w + ν_t of the paper's sensor dielectric ("ν_w + ν_t ≈ 0.94")."""


def isotropic(strain: ArrayLike, c0: float) -> Numeric:
    """Isotropic incompressible sensor, Eq 6: C = C0 (1 + ε).

    Parameters
    ----------
    strain : numeric
        Engineering strain along the length [-] (1.5 = 150 %).
    c0 : float
        Capacitance at rest [F].

    Returns
    -------
    numeric
        Capacitance [F], of the kind of ``strain``.
    """
    return _evaluate(_lr_isotropic(), strain, c0, "isotropic")


def linear_elastic(strain: ArrayLike, c0: float, nu_w: float, nu_t: float) -> Numeric:
    """Linear-elastic model, Eq 4: C = C0 (1 + ε)(1 − ν_w ε)/(1 − ν_t ε).

    Parameters
    ----------
    strain : numeric
        Engineering strain [-]; must stay below the pole ε = 1/ν_t (and below 1/ν_w, where
        the width would vanish).
    c0 : float
        Capacitance at rest [F].
    nu_w, nu_t : float
        Constant Poisson's ratios in width and thickness [-] (the paper: values at 5 %).
    """
    return _evaluate(_lr_linear(nu_w, nu_t), strain, c0, "linear-elastic")


def hyperelastic(strain: ArrayLike, c0: float, nu_w: float, nu_t: float) -> Numeric:
    """Hyperelastic model with constant ratios, Eq 5 (general form): C = C0 (1+ε)^(1−ν_w+ν_t).

    Parameters
    ----------
    strain : numeric
        Engineering strain [-].
    c0 : float
        Capacitance at rest [F].
    nu_w, nu_t : float
        Constant Hencky Poisson's ratios in width and thickness [-].
    """
    return _evaluate(_lr_hyper(nu_w, nu_t), strain, c0, "hyperelastic")


def hyperelastic_incompressible(strain: ArrayLike, c0: float, nu_w: float) -> Numeric:
    """Hyperelastic incompressible model, Eq 5 right side: C = C0 (1+ε)^(2(1−ν_w)).

    Incompressibility with Hencky ratios means ν_w + ν_t = 1.

    Parameters
    ----------
    strain : numeric
        Engineering strain [-].
    c0 : float
        Capacitance at rest [F].
    nu_w : float
        Constant Hencky Poisson's ratio in width [-].
    """
    return _evaluate(_lr_hyper_inc(nu_w), strain, c0, "hyperelastic-incompressible")


def empirical(strain: ArrayLike, c0: float, nu_w: NuLike, nu_t: NuLike) -> Numeric:
    """The paper's empirical model: Eq 5 with strain-dependent ratios, C = C0 (1+ε)^(1−ν_w(ε)+ν_t(ε)).

    Parameters
    ----------
    strain : numeric
        Engineering strain [-].
    c0 : float
        Capacitance at rest [F].
    nu_w, nu_t : PoissonCurve, float, coefficients or callable
        Hencky Poisson's ratios in width and thickness as functions of strain [-];
        coefficients are constant first (``(0.30, 0.06)`` is 0.30 + 0.06 ε).
    """
    return _evaluate(_lr_empirical(nu_w, nu_t), strain, c0, "empirical")


def empirical_incompressible(
    strain: ArrayLike,
    c0: float,
    nu_w: NuLike,
    incompressible_sum: float = DEFAULT_INCOMPRESSIBLE_SUM,
) -> Numeric:
    """Empirical model with a nearly incompressible dielectric: ν_t(ε) = K − ν_w(ε) in Eq 5.

    Parameters
    ----------
    strain : numeric
        Engineering strain [-].
    c0 : float
        Capacitance at rest [F].
    nu_w : PoissonCurve, float, coefficients or callable
        Hencky Poisson's ratio in width as a function of strain [-].
    incompressible_sum : float
        K = ν_w + ν_t [-]; the paper measured 0.94 (1 is an incompressible dielectric).
    """
    lr = _lr_empirical_inc(nu_w, incompressible_sum)
    return _evaluate(lr, strain, c0, "empirical-incompressible")


def effective_exponent(strain: ArrayLike, c0: float, exponent: NuLike) -> Numeric:
    """Eq 5 written with its effective exponent: C = C0 (1+ε)^n(ε), n(ε) = 1 − ν_w(ε) + ν_t(ε).

    For a sensor characterised by capacitance alone (``stretchcap calibrate``): the data
    determine n(ε), not ν_w and ν_t separately.

    Parameters
    ----------
    strain : numeric
        Engineering strain [-].
    c0 : float
        Capacitance at rest [F].
    exponent : PoissonCurve, float, coefficients or callable
        n(ε) [-], polynomial coefficients constant first.
    """
    return _evaluate(_lr_exponent(exponent), strain, c0, "effective-exponent")


def laminate(strain: ArrayLike, c0: float, stack: Stack) -> Numeric:
    """A sensor modelled as a bonded layer stack: C = C0 λ_L λ_w / λ_t (dielectric).

    The stack's width stretch and the dielectric's thickness stretch come from the layers'
    own materials (:func:`stretchcap.laminate.solve`), not from measured ratios: the
    physics-based version of the paper's empirical model.

    Parameters
    ----------
    strain : numeric
        Engineering strain [-], −0.5 < ε < 4.
    c0 : float
        Capacitance at rest [F].
    stack : stretchcap.laminate.Stack
        The layers, bottom to top, one marked dielectric.
    """
    return _evaluate(_Laminate(stack), strain, c0, "laminate")


# ---------------------------------------------------------------------------------------------
# the built-in models' parameter tables, registered through the public function

_NU_W = ModelParameter(
    "nu_w",
    "-",
    "constant Poisson's ratio in width (the paper: its value at 5 % strain)",
    symbol="ν_w",
)
_NU_T = ModelParameter(
    "nu_t",
    "-",
    "constant Poisson's ratio in thickness (the paper: its value at 5 % strain)",
    symbol="ν_t",
)
_NU_W_CURVE = ModelParameter(
    "nu_w",
    "-",
    "Hencky Poisson's ratio in width as a function of strain",
    kind="curve",
    symbol="ν_w",
)
_NU_T_CURVE = ModelParameter(
    "nu_t",
    "-",
    "Hencky Poisson's ratio in thickness as a function of strain",
    kind="curve",
    symbol="ν_t",
)
_K = ModelParameter(
    "incompressible_sum",
    "-",
    "K = ν_w + ν_t of the dielectric (the paper: 0.94; 1 is incompressible)",
    default=DEFAULT_INCOMPRESSIBLE_SUM,
    symbol="K",
    bounds=(0.0, 2.0),  # the range the command line took before it read the table
)
_EXPONENT = ModelParameter(
    "exponent",
    "-",
    "effective exponent n(ε) = 1 − ν_w(ε) + ν_t(ε)",
    kind="curve",
    symbol="n(ε)",
)
_STACK = ModelParameter(
    "stack", "-", "the bonded layer stack, bottom to top, one layer the dielectric", kind="stack"
)

for _name, _function, _table, _equation, _log_ratio in (
    ("isotropic", isotropic, (), "Eq 6", _lr_isotropic),
    ("linear-elastic", linear_elastic, (_NU_W, _NU_T), "Eq 4", _lr_linear),
    ("hyperelastic", hyperelastic, (_NU_W, _NU_T), "Eq 5", _lr_hyper),
    (
        "hyperelastic-incompressible",
        hyperelastic_incompressible,
        (_NU_W,),
        "Eq 5 (right side)",
        _lr_hyper_inc,
    ),
    ("empirical", empirical, (_NU_W_CURVE, _NU_T_CURVE), "Eq 5 with ν(ε)", _lr_empirical),
    (
        "empirical-incompressible",
        empirical_incompressible,
        (_NU_W_CURVE, _K),
        "Eq 5 with ν_t = K − ν_w(ε)",
        _lr_empirical_inc,
    ),
    ("effective-exponent", effective_exponent, (_EXPONENT,), "Eq 5 as C0 (1+ε)^n(ε)", _lr_exponent),
    ("laminate", laminate, (_STACK,), "layer-stack mechanics", _Laminate),
):
    register_model(_name, _function, _table, equation=_equation, log_ratio=_log_ratio)
