"""ln(C/C0) of every capacitance model, with its derivative and its strain domain.

What each model of :mod:`stretchcap.capacitance` reduces to: its public function, the
dispatcher, the gauge factors and the inverse all evaluate these objects. Private: a new
model is registered with :func:`stretchcap.capacitance.register_model`, which wraps its
function in :class:`_Function` when it brings no log ratio of its own.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import FloatArray
from stretchcap.errors import StretchcapError
from stretchcap.poisson import NuLike, PoissonCurve, as_curve


class _LogRatio:
    """ln(C/C0) as a function of strain, with its derivative and its strain domain."""

    domain: tuple[float, float] = (-1.0, np.inf)

    def key(self) -> tuple[Hashable, ...] | None:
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

    def __init__(self, exponent: tuple[float, ...] | Callable[[FloatArray], ArrayLike]) -> None:
        self.exponent = exponent

    def key(self) -> tuple[Hashable, ...] | None:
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
        out: np.ndarray = self._n(eps)[0] * np.log1p(eps)
        return out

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

    def key(self) -> tuple[Hashable, ...] | None:
        return ("linear-elastic", self.a, self.b)

    def g(self, eps: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            out: np.ndarray = np.log1p(eps) + np.log1p(-self.a * eps) - np.log1p(-self.b * eps)
            return out

    def dg(self, eps: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            out: np.ndarray = (
                1.0 / (1.0 + eps) - self.a / (1.0 - self.a * eps) + self.b / (1.0 - self.b * eps)
            )
            return out

    def closed_inverse(self, y: np.ndarray, lo: float, hi: float) -> np.ndarray | None:
        # r (1 − b ε) = (1 + ε)(1 − a ε)  ⇔  a ε² − (1 − a + r b) ε + (r − 1) = 0
        r = np.exp(y)
        A, B, C = self.a, -(1.0 - self.a + r * self.b), r - 1.0
        if A == 0.0:
            linear: np.ndarray = -C / B
            return linear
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

    def key(self) -> tuple[Hashable, ...] | None:
        inner = self.inner.key()
        return None if inner is None else ("segments", inner, self.share, self.factor)

    def _parts(self, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        eg = self.scale * eps
        et = self.factor * eg
        rg, rt = np.exp(self.inner.g(eg)), np.exp(self.inner.g(et))
        return eg, et, self.share * rg, (1.0 - self.share) * rt

    def g(self, eps: np.ndarray) -> np.ndarray:
        _, _, a, b = self._parts(eps)
        out: np.ndarray = np.log(a + b)
        return out

    def dg(self, eps: np.ndarray) -> np.ndarray:
        eg, et, a, b = self._parts(eps)
        da = a * self.inner.dg(eg) * self.scale
        db = b * self.inner.dg(et) * self.scale * self.factor
        out: np.ndarray = (da + db) / (a + b)
        return out


class _Laminate(_LogRatio):
    """C/C0 of a bonded layer stack (:mod:`stretchcap.laminate`), solved at each strain.

    The stack model is solved for strains in (−0.5, 4) (ours: where the default materials'
    solutions are well behaved); the derivative is a central difference (h = 1e-6), which
    is accurate to ~1e-9 and only steers the inversion's Newton step.
    """

    domain = (-0.5, 4.0)

    def __init__(self, stack: object) -> None:
        from stretchcap.laminate import Stack

        if not isinstance(stack, Stack):
            raise StretchcapError(f"stack = {stack!r}: expected a stretchcap.laminate.Stack")
        self.stack = stack

    def key(self) -> tuple[Hashable, ...] | None:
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
        out: np.ndarray = (self.g(eps + h) - self.g(eps - h)) / (2 * h)
        return out


class _Function(_LogRatio):
    """ln(C/C0) of a registered model given only by its function ``f(strain, c0, **params)``.

    Evaluated at C0 = 1; the derivative is a central difference (h = 1e-6), which only
    steers the inversion's Newton step. Not cached (the parameters may be unhashable).
    """

    def __init__(self, function: Callable[..., ArrayLike], params: Mapping[str, object]) -> None:
        self.function, self.params = function, params

    def g(self, eps: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            out: np.ndarray = np.log(np.asarray(self.function(eps, 1.0, **self.params), float))
            return out

    def dg(self, eps: np.ndarray) -> np.ndarray:
        h = 1e-6
        out: np.ndarray = (self.g(eps + h) - self.g(eps - h)) / (2 * h)
        return out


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
        tc: np.ndarray = np.asarray((w.complement(k) if t is None else t).coefficients, float)
        m = max(len(w.coefficients), len(tc))
        wc = np.pad(np.asarray(w.coefficients), (0, m - len(w.coefficients)))
        tc = np.pad(tc, (0, m - len(tc)))
        n = -wc + tc
        n[0] += 1.0
        return tuple(float(v) for v in n)
    if t is None:
        return lambda e: 1.0 + k - 2.0 * np.asarray(w(e), float)
    return lambda e: 1.0 - np.asarray(w(e), float) + np.asarray(t(e), float)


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
    nu_w: NuLike, incompressible_sum: float = paper.INCOMPRESSIBLE_SUM
) -> _LogRatio:
    k = float(incompressible_sum)
    if not np.isfinite(k):
        raise StretchcapError(f"incompressible_sum = {incompressible_sum!r} must be finite")
    return _Power(_exponent(nu_w, None, k))


def _lr_exponent(exponent: NuLike) -> _LogRatio:
    n = as_curve(exponent, "exponent")
    return _Power(n.coefficients if isinstance(n, PoissonCurve) else n)
