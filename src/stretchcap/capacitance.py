r"""Capacitance models of a stretchable parallel-plate sensor (Eqs 4-6 of the paper).

Every model gives the capacitance of the stretchable area at engineering strain ε from its
value at rest C0 and the sensor's Poisson's ratios in width (ν_w) and thickness (ν_t):

=============================  ===================================================  ========
model name                     capacitance                                           source
=============================  ===================================================  ========
``isotropic``                  C0 (1 + ε)                                            Eq 6
``linear-elastic``             C0 (1 + ε)(1 − ν_w ε) / (1 − ν_t ε)                   Eq 4
``hyperelastic``               C0 (1 + ε)^(1 − ν_w + ν_t), constant ν                Eq 5
``hyperelastic-incompressible`` C0 (1 + ε)^(2 (1 − ν_w)), ν_t = 1 − ν_w              Eq 5
``empirical``                  C0 (1 + ε)^(1 − ν_w(ε) + ν_t(ε))                      Eq 5
``empirical-incompressible``   C0 (1 + ε)^(1 − ν_w(ε) + K − ν_w(ε)), K = 0.94        Eq 5
=============================  ===================================================  ========

With Hencky ratios (Eq 3) the width is w0 (1+ε)^(−ν_w) and the thickness t0 (1+ε)^(−ν_t),
so Eq 1 gives Eq 5; because Eq 3 is a secant definition, a strain-dependent ν(ε) enters the
exponent unchanged (the paper's empirical model). Eq 4 uses the Cauchy form (Eq 2) and has a
pole at ε = 1/ν_t.

:func:`predict` dispatches by name; :func:`strain_from_capacitance` inverts every model
(vectorised, to 1e-10 in strain) on the monotone branch that contains ε = 0 and refuses,
or returns NaN for, a capacitance no strain of that branch gives.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from stretchcap import paper
from stretchcap._arrays import as_float_array, check_finite, check_positive, check_strain, like
from stretchcap.errors import ModelDomainError, StretchcapError
from stretchcap.poisson import NuLike, PoissonCurve, as_curve

__all__ = [
    "isotropic",
    "linear_elastic",
    "hyperelastic",
    "hyperelastic_incompressible",
    "empirical",
    "empirical_incompressible",
    "effective_exponent",
    "laminate",
    "transition_area",
    "predict",
    "strain_from_capacitance",
    "invertible_range",
    "strain_domain",
    "gauge_factor",
    "local_gauge_factor",
    "MODELS",
    "register_model",
    "DEFAULT_INCOMPRESSIBLE_SUM",
    "DEFAULT_TRANSITION_FACTOR",
    "CONSTANT_NU_STRAIN",
    "paper_model_set",
    "model_errors",
]

DEFAULT_INCOMPRESSIBLE_SUM = paper.INCOMPRESSIBLE_SUM
"""ν_w + ν_t of the paper's sensor dielectric ("ν_w + ν_t ≈ 0.94")."""

DEFAULT_TRANSITION_FACTOR = paper.TRANSITION_FACTOR
"""Strain of the transition area as a share of the gauge strain (the paper: 0.5)."""


# ---------------------------------------------------------------------------------------------
# log capacitance ratio g(ε) = ln(C/C0) and its derivative: what every model reduces to


class _LogRatio:
    """ln(C/C0) as a function of strain, with its derivative and its strain domain."""

    domain: tuple[float, float] = (-1.0, np.inf)

    def key(self) -> tuple | None:
        """A hashable identity of the function (None: not cacheable)."""
        return None

    def g(self, eps: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def dg(self, eps: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def g_dg(self, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Both at once (models override it where sharing work pays)."""
        return self.g(eps), self.dg(eps)

    def closed_inverse(self, y: np.ndarray, lo: float, hi: float) -> np.ndarray | None:
        """Exact inverse on the branch lo <= ε <= hi where one exists (None: table and Newton)."""
        return None


class _Power(_LogRatio):
    """C/C0 = (1+ε)^n(ε) with n a polynomial in ε (coefficients constant first) or a callable."""

    def __init__(self, exponent: tuple[float, ...] | Callable[[np.ndarray], np.ndarray]) -> None:
        self.exponent = exponent

    def key(self) -> tuple | None:
        return None if callable(self.exponent) else ("power", self.exponent)

    def _n(self, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if callable(self.exponent):
            h = 1e-6
            n = np.asarray(self.exponent(eps), float)
            dn = (
                np.asarray(self.exponent(eps + h), float)
                - np.asarray(self.exponent(eps - h), float)
            ) / (2 * h)
            return n, dn
        c = self.exponent
        if len(c) == 1:
            return np.full_like(eps, c[0]), np.zeros_like(eps)
        n = c[-1] * eps + c[-2]
        dn = np.full_like(eps, c[-1])
        for k in range(len(c) - 3, -1, -1):  # Horner for n and dn/dε together
            dn = dn * eps + n
            n = n * eps + c[k]
        return n, dn

    def g(self, eps: np.ndarray) -> np.ndarray:
        return self._n(eps)[0] * np.log1p(eps)

    def dg(self, eps: np.ndarray) -> np.ndarray:
        return self.g_dg(eps)[1]

    def g_dg(self, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n, dn = self._n(eps)
        x = np.log1p(eps)
        return n * x, dn * x + n / (1.0 + eps)

    def closed_inverse(self, y: np.ndarray, lo: float, hi: float) -> np.ndarray | None:
        if callable(self.exponent) or len(self.exponent) > 1:
            return None
        n = self.exponent[0]
        return np.expm1(y / n) if n > 0 else None


class _LinearElastic(_LogRatio):
    """C/C0 = (1+ε)(1 − a ε)/(1 − b ε), Eq 4."""

    def __init__(self, a: float, b: float) -> None:
        self.a, self.b = a, b
        lo, hi = -1.0, np.inf
        for c in (a, b):
            if c > 0:
                hi = min(hi, 1.0 / c)
            elif c < 0:
                lo = max(lo, 1.0 / c)
        self.domain = (lo, hi)

    def key(self) -> tuple | None:
        return ("linear-elastic", self.a, self.b)

    def g(self, eps: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.log1p(eps) + np.log1p(-self.a * eps) - np.log1p(-self.b * eps)

    def dg(self, eps: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return 1.0 / (1.0 + eps) - self.a / (1.0 - self.a * eps) + self.b / (1.0 - self.b * eps)

    def closed_inverse(self, y: np.ndarray, lo: float, hi: float) -> np.ndarray | None:
        # r (1 − b ε) = (1 + ε)(1 − a ε)  ⇔  a ε² − (1 − a + r b) ε + (r − 1) = 0
        r = np.exp(y)
        A, B, C = self.a, -(1.0 - self.a + r * self.b), r - 1.0
        if A == 0.0:
            return -C / B
        disc = np.sqrt(np.maximum(B * B - 4.0 * A * C, 0.0))
        q = -0.5 * (B + np.copysign(disc, B))  # the stable form of the two roots
        with np.errstate(divide="ignore", invalid="ignore"):
            roots = (q / A, np.where(q != 0, C / q, 0.0))
        tol = 1e-12 * max(1.0, abs(hi))
        first_ok = (roots[0] >= lo - tol) & (roots[0] <= hi + tol)
        return np.clip(np.where(first_ok, roots[0], roots[1]), lo, hi)


class _Segments(_LogRatio):
    """Gauge and transition segments in series along the length, their capacitances adding.

    ``eps`` is the nominal strain (extension over the stretchable length); the gauge strains
    by ``scale`` × ε and the transitions by ``factor`` × the gauge strain.
    """

    def __init__(self, inner: _LogRatio, gauge_share: float, factor: float) -> None:
        self.inner, self.share, self.factor = inner, gauge_share, factor
        # extension conserved: share·εg + (1 − share)·k·εg = ε
        self.scale = 1.0 / (gauge_share + (1.0 - gauge_share) * factor)
        lo, hi = inner.domain
        self.domain = (max(-1.0, lo / self.scale), hi / self.scale)

    def key(self) -> tuple | None:
        inner = self.inner.key()
        return None if inner is None else ("segments", inner, self.share, self.factor)

    def _parts(self, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        eg = self.scale * eps
        et = self.factor * eg
        rg, rt = np.exp(self.inner.g(eg)), np.exp(self.inner.g(et))
        return eg, et, self.share * rg, (1.0 - self.share) * rt

    def g(self, eps: np.ndarray) -> np.ndarray:
        _, _, a, b = self._parts(eps)
        return np.log(a + b)

    def dg(self, eps: np.ndarray) -> np.ndarray:
        eg, et, a, b = self._parts(eps)
        da = a * self.inner.dg(eg) * self.scale
        db = b * self.inner.dg(et) * self.scale * self.factor
        return (da + db) / (a + b)


class _Laminate(_LogRatio):
    """C/C0 of a bonded layer stack (:mod:`stretchcap.laminate`), solved at each strain.

    The stack model is solved for strains in (−0.5, 4) (ours: where the default materials'
    solutions are well behaved); the derivative is a central difference (h = 1e-6), which
    is accurate to ~1e-9 and only steers the inversion's Newton step.
    """

    domain = (-0.5, 4.0)

    def __init__(self, stack: Any) -> None:
        from stretchcap.laminate import Stack

        if not isinstance(stack, Stack):
            raise StretchcapError(f"stack = {stack!r}: expected a stretchcap.laminate.Stack")
        self.stack = stack

    def key(self) -> tuple | None:
        try:
            return ("laminate", hash(self.stack), self.stack)
        except TypeError:
            return None

    def g(self, eps: np.ndarray) -> np.ndarray:
        from stretchcap.laminate import solve

        flat = np.ravel(eps)
        order = np.argsort(flat)  # the solver continues from one strain to the next
        out = np.empty_like(flat, dtype=float)
        out[order] = np.log(solve(self.stack, flat[order]).capacitance_ratio)
        return out.reshape(np.shape(eps))

    def dg(self, eps: np.ndarray) -> np.ndarray:
        h = 1e-6
        return (self.g(eps + h) - self.g(eps - h)) / (2 * h)


# ---------------------------------------------------------------------------------------------
# parameter handling


def _constant_nu(nu: NuLike, name: str, model: str) -> float:
    curve = as_curve(nu, name)
    if isinstance(curve, PoissonCurve):
        if not curve.is_constant:
            raise StretchcapError(
                f"{name} = {list(curve.coefficients)}: model {model!r} takes a constant ratio; "
                "use 'empirical' for a strain-dependent one"
            )
        value = curve.coefficients[0]
    else:
        raise StretchcapError(f"{name}: model {model!r} takes a constant ratio, not a function")
    if not np.isfinite(value):
        raise StretchcapError(f"{name} = {value!r} must be finite")
    return float(value)


def _exponent(
    nu_w: NuLike, nu_t: NuLike | None, incompressible_sum: float | None
) -> tuple[float, ...] | Callable[[np.ndarray], np.ndarray]:
    """Exponent n(ε) = 1 − ν_w(ε) + ν_t(ε), with ν_t = K − ν_w when ``incompressible_sum`` is K."""
    w = as_curve(nu_w, "nu_w")
    t = None if nu_t is None else as_curve(nu_t, "nu_t")
    k = 0.0 if incompressible_sum is None else incompressible_sum  # used only without nu_t
    if isinstance(w, PoissonCurve) and (t is None or isinstance(t, PoissonCurve)):
        tc = np.asarray((w.complement(k) if t is None else t).coefficients)
        m = max(len(w.coefficients), len(tc))
        wc = np.pad(np.asarray(w.coefficients), (0, m - len(w.coefficients)))
        tc = np.pad(tc, (0, m - len(tc)))
        n = -wc + tc
        n[0] += 1.0
        return tuple(float(v) for v in n)
    if t is None:
        return lambda e: 1.0 + k - 2.0 * np.asarray(w(e), float)
    return lambda e: 1.0 - np.asarray(w(e), float) + np.asarray(t(e), float)


def _evaluate(log_ratio: _LogRatio, strain: Any, c0: float, model: str) -> Any:
    c0 = check_positive(c0, "c0")
    eps = check_strain(strain)
    lo, hi = log_ratio.domain
    outside = (eps <= lo) | (eps >= hi)
    if np.any(outside):
        i = int(np.flatnonzero(outside.ravel())[0])
        raise ModelDomainError(
            f"strain = {float(eps.ravel()[i])!r} is outside the domain of model {model!r}: "
            f"{lo:.6g} < strain < {hi:.6g} (a dimension would be non-positive or C infinite)"
        )
    return like(c0 * np.exp(log_ratio.g(eps)), strain)


# ---------------------------------------------------------------------------------------------
# each model reduced to ln(C/C0): shared by its public function, predict and the inverse


def _lr_isotropic() -> _LogRatio:
    return _Power((1.0,))


def _lr_linear(nu_w: NuLike, nu_t: NuLike) -> _LogRatio:
    return _LinearElastic(
        _constant_nu(nu_w, "nu_w", "linear-elastic"), _constant_nu(nu_t, "nu_t", "linear-elastic")
    )


def _lr_hyper(nu_w: NuLike, nu_t: NuLike) -> _LogRatio:
    a, b = _constant_nu(nu_w, "nu_w", "hyperelastic"), _constant_nu(nu_t, "nu_t", "hyperelastic")
    return _Power((1.0 - a + b,))


def _lr_hyper_inc(nu_w: NuLike) -> _LogRatio:
    return _Power((2.0 * (1.0 - _constant_nu(nu_w, "nu_w", "hyperelastic-incompressible")),))


def _lr_empirical(nu_w: NuLike, nu_t: NuLike) -> _LogRatio:
    return _Power(_exponent(nu_w, nu_t, None))


def _lr_empirical_inc(
    nu_w: NuLike, incompressible_sum: float = DEFAULT_INCOMPRESSIBLE_SUM
) -> _LogRatio:
    k = float(incompressible_sum)
    if not np.isfinite(k):
        raise StretchcapError(f"incompressible_sum = {incompressible_sum!r} must be finite")
    return _Power(_exponent(nu_w, None, k))


def _lr_exponent(exponent: NuLike) -> _LogRatio:
    n = as_curve(exponent, "exponent")
    return _Power(n.coefficients if isinstance(n, PoissonCurve) else n)


# ---------------------------------------------------------------------------------------------
# the models


def isotropic(strain: Any, c0: float) -> Any:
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


def linear_elastic(strain: Any, c0: float, nu_w: float, nu_t: float) -> Any:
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


def hyperelastic(strain: Any, c0: float, nu_w: float, nu_t: float) -> Any:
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


def hyperelastic_incompressible(strain: Any, c0: float, nu_w: float) -> Any:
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


def empirical(strain: Any, c0: float, nu_w: NuLike, nu_t: NuLike) -> Any:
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
    strain: Any, c0: float, nu_w: NuLike, incompressible_sum: float = DEFAULT_INCOMPRESSIBLE_SUM
) -> Any:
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


def effective_exponent(strain: Any, c0: float, exponent: NuLike) -> Any:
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


def laminate(strain: Any, c0: float, stack: Any) -> Any:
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
# registry and dispatch


@dataclass(frozen=True)
class ModelSpec:
    """A registered capacitance model: its public function and how to reduce it to ln(C/C0)."""

    name: str
    function: Callable[..., Any]
    equation: str
    log_ratio: Callable[..., _LogRatio]


MODELS: dict[str, ModelSpec] = {}
"""The registered models by name (the names of DESIGN.md)."""


def register_model(spec: ModelSpec) -> None:
    """Register a model so that :func:`predict` and :func:`strain_from_capacitance` know it."""
    MODELS[spec.name] = spec


for _builtin in (
    ModelSpec("isotropic", isotropic, "Eq 6", _lr_isotropic),
    ModelSpec("linear-elastic", linear_elastic, "Eq 4", _lr_linear),
    ModelSpec("hyperelastic", hyperelastic, "Eq 5", _lr_hyper),
    ModelSpec(
        "hyperelastic-incompressible",
        hyperelastic_incompressible,
        "Eq 5 (right side)",
        _lr_hyper_inc,
    ),
    ModelSpec("empirical", empirical, "Eq 5 with ν(ε)", _lr_empirical),
    ModelSpec(
        "empirical-incompressible",
        empirical_incompressible,
        "Eq 5 with ν_t = K − ν_w(ε)",
        _lr_empirical_inc,
    ),
    ModelSpec("effective-exponent", effective_exponent, "Eq 5 as C0 (1+ε)^n(ε)", _lr_exponent),
    ModelSpec("laminate", laminate, "layer-stack mechanics", _Laminate),
):
    register_model(_builtin)

_TRANSITION_KEYS = ("length", "transition_length", "transition_factor")


def _spec(model: str) -> ModelSpec:
    if model not in MODELS:
        raise StretchcapError(
            f"invalid model selection {model!r}; valid names: {', '.join(MODELS)}"
        )
    return MODELS[model]


def _build(model: str, params: dict[str, Any]) -> _LogRatio:
    """The log ratio of a registered model, wrapped in the transition correction when asked."""
    params = dict(params)
    transition = {k: params.pop(k) for k in _TRANSITION_KEYS if k in params}
    spec = _spec(model)
    try:
        inner = spec.log_ratio(**params)
    except TypeError as exc:
        raise StretchcapError(f"model {model!r}: {exc}") from None
    if not transition:
        return inner
    if "length" not in transition or "transition_length" not in transition:
        raise StretchcapError("the transition correction needs both length and transition_length")
    length = check_positive(transition["length"], "length")
    lt = float(transition["transition_length"])
    if not np.isfinite(lt) or lt < 0:
        raise StretchcapError(f"transition_length = {lt!r} must be non-negative")
    k = float(transition.get("transition_factor", DEFAULT_TRANSITION_FACTOR))
    if not (np.isfinite(k) and 0 < k <= 1):
        raise StretchcapError(f"transition_factor = {k!r} must be in (0, 1]")
    return _Segments(inner, length / (length + 2.0 * lt), k)


def transition_area(
    strain: Any,
    c0: float,
    length: float,
    transition_length: float,
    model: str = "empirical",
    transition_factor: float = DEFAULT_TRANSITION_FACTOR,
    **params: Any,
) -> Any:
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


def predict(strain: Any, model: str | Callable[..., Any] = "empirical", **params: Any) -> Any:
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


def local_gauge_factor(strain: Any, model: str = "empirical", **params: Any) -> Any:
    """Local slope d(C/C0)/dε of a model at ``strain`` [-] (the sensitivity there)."""
    params = dict(params)
    params.pop("c0", None)  # the slope of C/C0 does not depend on C0
    lr = _build(model, params)
    eps = check_strain(strain)
    g, dg = lr.g_dg(eps)
    return like(np.exp(g) * dg, strain)


def gauge_factor(strain: Any, capacitance: Any, c0: float) -> Any:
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


# ---------------------------------------------------------------------------------------------
# inversion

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


_BRANCHES: dict[tuple, _Branch] = {}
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


def _tabulate(lr: _LogRatio) -> _Branch:
    lo, hi = lr.domain
    e_lo = max(_TABLE_STRAIN[0], lo)
    e_hi = min(_TABLE_STRAIN[1], hi)
    # uniform in ln(1+ε), 0 on the grid, stopping just inside an open domain bound
    x_lo = np.log1p(e_lo) if e_lo > lo else np.log1p(e_lo) + 1e-12
    x_hi = np.log1p(e_hi) if e_hi < hi else np.log1p(e_hi) - 1e-9 * max(1.0, abs(np.log1p(e_hi)))
    half = _TABLE_SIZE // 2
    x = np.concatenate(
        [np.linspace(x_lo, 0.0, half, endpoint=False), np.linspace(0.0, x_hi, half + 1)]
    )
    eps = np.expm1(x)
    with np.errstate(all="ignore"):
        g = np.asarray(lr.g(eps), float)
    i0 = half
    ok = np.isfinite(g)
    rising = np.diff(g) > 0
    hi_i = i0
    while hi_i + 1 < g.size and ok[hi_i + 1] and rising[hi_i]:
        hi_i += 1
    lo_i = i0
    while lo_i - 1 >= 0 and ok[lo_i - 1] and rising[lo_i - 1]:
        lo_i -= 1
    if hi_i == i0 and lo_i == i0:
        raise ModelDomainError(
            "the model's capacitance does not increase with strain at 0: cannot invert"
        )
    eps, g = eps[lo_i : hi_i + 1], g[lo_i : hi_i + 1]
    y = np.linspace(g[0], g[-1], _TABLE_SIZE)
    inv = np.interp(y, g, eps)
    for _ in range(3):  # polish the table itself with Newton steps, kept inside the branch
        gv, dg = lr.g_dg(inv)
        inv = np.clip(inv - (gv - y) / dg, eps[0], eps[-1])
    inv[0], inv[-1] = eps[0], eps[-1]
    return _Branch(eps, g, inv)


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
        new = np.where(inside, step, 0.5 * (lo + hi))
        if np.all(np.abs(new - eps) <= 1e-15 * np.maximum(1.0, np.abs(eps))):
            return new
        eps = new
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
            e0 = inv[i]
            eps = e0 + t * (inv[i + 1] - e0)
            g, dg = lr.g_dg(eps)
            g -= yv
            g /= dg
            eps -= g
            np.clip(eps, e_lo, e_hi, out=eps)
            slow = np.flatnonzero(np.abs(g) > 2e-6)
            if slow.size:
                j = i[slow]
                eps[slow] = _bracketed(lr, yv[slow], inv[j], inv[j + 1], eps[slow])
        bad = ~((yc >= g0) & (yc <= g1))
        if bad.any():
            eps[bad] = np.nan
        out[start : start + _CHUNK] = eps
    return out.reshape(y.shape)


def strain_domain(model: str = "empirical", **params: Any) -> tuple[float, float]:
    """Open interval of strain where a model is defined (Eq 4: below its pole), cheaply."""
    params = dict(params)
    params.pop("c0", None)
    return _build(model, params).domain


def invertible_range(model: str = "empirical", **params: Any) -> dict[str, float]:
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


def strain_from_capacitance(
    capacitance: Any,
    model: str = "empirical",
    errors: Literal["raise", "nan"] = "raise",
    **params: Any,
) -> Any:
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


# ---------------------------------------------------------------------------------------------
# comparing the models (Figure 2a of the paper)

CONSTANT_NU_STRAIN = paper.CONSTANT_NU_STRAIN
"""Strain whose measured ν the paper's constant-ν models use (5 %)."""


def paper_model_set(
    nu_w: NuLike,
    nu_t: NuLike,
    incompressible_sum: float = DEFAULT_INCOMPRESSIBLE_SUM,
    at: float = CONSTANT_NU_STRAIN,
) -> dict[str, dict[str, Any]]:
    """The paper's Figure 2a/2b model set, as model name → parameters (without ``c0``).

    The constant-ν models take the ratios at ``at`` (the paper: 5 % strain), the empirical
    ones the whole curves; ``empirical-incompressible`` uses ν_t = K − ν_w(ε).
    """
    w, t = as_curve(nu_w, "nu_w"), as_curve(nu_t, "nu_t")
    w5, t5 = float(np.asarray(w(at))), float(np.asarray(t(at)))
    return {
        "isotropic": {},
        "linear-elastic": {"nu_w": w5, "nu_t": t5},
        "hyperelastic": {"nu_w": w5, "nu_t": t5},
        "hyperelastic-incompressible": {"nu_w": w5},
        "empirical": {"nu_w": w, "nu_t": t},
        "empirical-incompressible": {"nu_w": w, "incompressible_sum": incompressible_sum},
    }


def model_errors(
    strain: float, capacitance: float, c0: float, models: dict[str, dict[str, Any]]
) -> dict[str, dict[str, float]]:
    """Each model's error at one strain against a reference (measured) capacitance.

    Returns, per model, ``capacitance_error`` = C_model(ε)/C_ref − 1 and ``strain_error`` =
    ε_model(C_ref)/ε − 1, the relative error of the strain a controller would read through
    that model (−0.14 = 14 % low). A model that cannot reach C_ref (past a pole) or is not
    defined at ε gives NaN.
    """
    out = {}
    for name, params in models.items():
        try:
            c = float(predict(strain, name, c0=c0, **params))
        except ModelDomainError:
            c = np.nan
        e = float(strain_from_capacitance(capacitance, name, errors="nan", c0=c0, **params))
        out[name] = {"capacitance_error": c / capacitance - 1.0, "strain_error": e / strain - 1.0}
    return out
