"""The registry of capacitance models: each model with its declared parameter table.

Like pvlib's model families, a model is a public function ``f(strain, c0, **parameters)``
plus a table of its parameters (:class:`ModelParameter`: name, unit, default, kind and a
one-line description). :func:`register_model` is the one way into :data:`MODELS`, for the
built-in models as for a user's; :func:`stretchcap.capacitance.predict`, the inverse, the CLI
and the docs read the table.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import Numeric, as_float, check_positive, check_strain, like
from stretchcap.capacitance._ratios import _Function, _LogRatio, _Segments
from stretchcap.errors import ModelDomainError, StretchcapError

__all__ = [
    "REQUIRED",
    "ModelParameter",
    "ModelSpec",
    "MODELS",
    "register_model",
    "parameters_table",
    "DEFAULT_TRANSITION_FACTOR",
]

DEFAULT_TRANSITION_FACTOR = paper.TRANSITION_FACTOR
"""Strain of the transition area as a share of the gauge strain (the paper: 0.5)."""

_TRANSITION_KEYS = ("length", "transition_length", "transition_factor")
_RESERVED = ("strain", "c0", *_TRANSITION_KEYS)  # keywords predict() takes for every model


class _Required:
    """Type of :data:`REQUIRED`."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Final = _Required()
"""The default of a :class:`ModelParameter` the model cannot do without."""


@dataclass(frozen=True)
class ModelParameter:
    """One row of a capacitance model's parameter table.

    Attributes
    ----------
    name : str
        Keyword of the model's function and of :func:`~stretchcap.capacitance.predict`.
    unit : str
        Unit inside stretchcap (SI; ``"-"`` for a ratio).
    description : str
        What the parameter is, in one line (shown by the CLI and the docs).
    default : object
        Value used when the parameter is omitted; :data:`REQUIRED` when there is none.
    kind : {"constant", "curve", "stack"}
        How it is given: one number; a function of strain (a
        :class:`~stretchcap.poisson.PoissonCurve`, polynomial coefficients constant first,
        a number or a callable); a :class:`stretchcap.laminate.Stack`.
    symbol : str
        The quantity's symbol in listings and ``--help`` (``"ν_w"``); ``""``: its name.
    bounds : (float, float), optional
        For a constant: the range of meaningful values, ``low < value <= high``, which the
        command line's option refuses to leave; None: any finite number. The model's
        function keeps its own checks.
    """

    name: str
    unit: str
    description: str
    default: object = REQUIRED
    kind: Literal["constant", "curve", "stack"] = "constant"
    symbol: str = ""
    bounds: tuple[float, float] | None = None

    @property
    def required(self) -> bool:
        """True when the model needs the parameter (it has no default)."""
        return self.default is REQUIRED


@dataclass(frozen=True)
class ModelSpec:
    """A registered capacitance model (built by :func:`register_model`).

    Attributes
    ----------
    name : str
        The model's name (``"empirical"``).
    function : callable
        ``function(strain, c0, **parameters)`` → capacitance [F].
    parameters : tuple of ModelParameter
        The model's parameter table (without ``c0``).
    equation : str
        Where the model comes from (``"Eq 5"``).
    log_ratio : callable
        ``log_ratio(**parameters)`` → the model's ln(C/C0) (private interface).
    """

    name: str
    function: Callable[..., ArrayLike]
    parameters: tuple[ModelParameter, ...]
    equation: str
    log_ratio: Callable[..., _LogRatio]

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The names of :attr:`parameters`, in order."""
        return tuple(p.name for p in self.parameters)

    def parameter(self, name: str) -> ModelParameter:
        """The table row of parameter ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p
        raise StretchcapError(
            f"model {self.name!r} has no parameter {name!r}; "
            f"its parameters: {', '.join(self.parameter_names) or 'none'}"
        )


MODELS: dict[str, ModelSpec] = {}
"""The registered models by name (the names of DESIGN.md), in registration order."""


def register_model(
    name: str,
    function: Callable[..., ArrayLike],
    parameters: Sequence[ModelParameter] = (),
    *,
    equation: str = "",
    log_ratio: Callable[..., _LogRatio] | None = None,
) -> ModelSpec:
    """Register a capacitance model with its parameter table.

    After registration :func:`~stretchcap.capacitance.predict`,
    :func:`~stretchcap.capacitance.strain_from_capacitance` (the inverse),
    :func:`~stretchcap.capacitance.transition_area`, the gauge factors, model files and the
    CLI know the model by ``name``.

    Parameters
    ----------
    name : str
        The model's name; a name already registered is refused (choose another).
    function : callable
        ``function(strain, c0, **parameters)`` → capacitance [F] at engineering strain
        ``strain`` [-] (an ndarray), with ``function(0, c0, ...) == c0``. Its keyword
        parameters after ``strain`` and ``c0`` must be exactly those of ``parameters``, with
        the same defaults (checked here).
    parameters : sequence of ModelParameter
        The model's parameter table, without ``c0`` [F] and without the transition keywords
        (``length``, ``transition_length``, ``transition_factor``), which every model takes.
    equation : str
        Where the model comes from, for listings (``"Eq 5"``).
    log_ratio : callable, optional
        For stretchcap's built-in models: ``log_ratio(**parameters)`` building the model's
        closed-form ln(C/C0) with its derivative. Omitted, ln(C/C0) is taken from
        ``function`` at C0 = 1, with a numerical derivative (accurate to ~1e-9, enough for
        the inverse's Newton steps).

    Returns
    -------
    ModelSpec
        The registered entry, also in :data:`MODELS`.

    Raises
    ------
    StretchcapError
        When ``name`` is taken, a parameter is declared twice or under a reserved name, or
        the table does not match the signature of ``function`` (or ``log_ratio``).

    Examples
    --------
    >>> from stretchcap.capacitance import ModelParameter, register_model
    >>> def power(strain, c0, n):
    ...     return c0 * (1 + strain) ** n
    >>> spec = register_model(
    ...     "my-power", power, [ModelParameter("n", "-", "exponent of (1 + ε)")], equation="ours"
    ... )  # doctest: +SKIP
    """
    if not isinstance(name, str) or not name:
        raise StretchcapError(f"register_model: name = {name!r} must be a non-empty string")
    if name in MODELS:
        raise StretchcapError(
            f"register_model: a model named {name!r} is already registered; choose another name"
        )
    if not callable(function):
        raise StretchcapError(f"register_model({name!r}): function = {function!r} is not callable")
    table = tuple(parameters)
    _check_table(name, table)
    _check_signature(name, "function", function, table, skip=2)
    if log_ratio is None:

        def log_ratio(**params: object) -> _LogRatio:
            return _Function(function, params)

    else:
        _check_signature(name, "log_ratio", log_ratio, table, skip=0)
    spec = ModelSpec(name, function, table, equation, log_ratio)
    MODELS[name] = spec
    return spec


def parameters_table(models: dict[str, ModelSpec] | None = None) -> str:
    """The registered models' parameter tables as one Markdown table (MyST): model, source,
    then one row per parameter (symbol, name, kind, unit, default, range, description).
    ``docs/models.md`` shows it (``docs/conf.py`` fills it in at build time)."""
    rows = [
        "| model | source | parameter | kind | unit | default | range | description |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for spec in (MODELS if models is None else models).values():
        for i, p in enumerate(spec.parameters or (None,)):
            head = (f"`{spec.name}`", spec.equation) if i == 0 else ("", "")
            if p is None:
                rows.append(f"| {head[0]} | {head[1]} | — |  |  |  |  | C0 only |")
                continue
            name = f"{p.symbol} (`{p.name}`)" if p.symbol else f"`{p.name}`"
            default = "required" if p.required else f"`{p.default!r}`"
            bounds = "" if p.bounds is None else f"({p.bounds[0]:g}, {p.bounds[1]:g}]"
            cells = (*head, name, p.kind, p.unit, default, bounds, p.description)
            rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows) + "\n"


def _check_table(model: str, table: tuple[ModelParameter, ...]) -> None:
    names = [p.name for p in table]
    for p in table:
        if not isinstance(p, ModelParameter):
            raise StretchcapError(
                f"register_model({model!r}): parameter {p!r} is not a ModelParameter"
            )
        if p.name in _RESERVED:
            raise StretchcapError(
                f"register_model({model!r}): parameter name {p.name!r} is reserved "
                f"({', '.join(_RESERVED)} are taken by every model)"
            )
        if names.count(p.name) > 1:
            raise StretchcapError(f"register_model({model!r}): parameter {p.name!r} twice")


def _same(a: object, b: object) -> bool:
    try:
        return a is b or bool(a == b)
    except (TypeError, ValueError):  # an array default
        return False


def _check_signature(
    model: str, what: str, func: Callable[..., object], table: tuple[ModelParameter, ...], skip: int
) -> None:
    """Refuse a table that does not match ``func``'s keywords after the first ``skip``."""
    try:
        params = list(inspect.signature(func).parameters.values())
    except (TypeError, ValueError):  # no signature to read (a builtin): nothing to check
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return  # f(strain, c0, **params): the table is the only declaration
    got = {p.name: p.default for p in params[skip:]}
    want = {p.name: (inspect.Parameter.empty if p.required else p.default) for p in table}
    if (
        len(params) >= skip
        and got.keys() == want.keys()
        and all(_same(got[k], want[k]) for k in want)
    ):
        return

    def show(d: dict[str, object]) -> str:
        return ", ".join(k if v is inspect.Parameter.empty else f"{k}={v!r}" for k, v in d.items())

    after = " after strain, c0" if skip else ""
    raise StretchcapError(
        f"register_model({model!r}): {what} takes ({show(got)}){after}, "
        f"but the parameter table declares ({show(want)})"
    )


def _spec(model: str) -> ModelSpec:
    if model not in MODELS:
        raise StretchcapError(
            f"invalid model selection {model!r}; valid names: {', '.join(MODELS)}"
        )
    return MODELS[model]


def _build(model: str, params: Mapping[str, object]) -> _LogRatio:
    """The log ratio of a registered model, wrapped in the transition correction when asked.

    The keywords are checked against the model's parameter table first.
    """
    params = dict(params)
    transition = {k: params.pop(k) for k in _TRANSITION_KEYS if k in params}
    spec = _spec(model)
    for key in params:
        if key not in spec.parameter_names:
            spec.parameter(key)  # raises, naming the model's parameters
    for p in spec.parameters:
        if p.required and p.name not in params:
            raise StretchcapError(f"model {model!r} needs {p.name} ({p.description})")
    try:
        inner = spec.log_ratio(**params)
    except TypeError as exc:
        raise StretchcapError(f"model {model!r}: {exc}") from None
    if not transition:
        return inner
    if "length" not in transition or "transition_length" not in transition:
        raise StretchcapError("the transition correction needs both length and transition_length")
    length = check_positive(transition["length"], "length")
    lt = as_float(transition["transition_length"], "transition_length")
    if not np.isfinite(lt) or lt < 0:
        raise StretchcapError(f"transition_length = {lt!r} must be non-negative")
    k = as_float(
        transition.get("transition_factor", DEFAULT_TRANSITION_FACTOR), "transition_factor"
    )
    if not (np.isfinite(k) and 0 < k <= 1):
        raise StretchcapError(f"transition_factor = {k!r} must be in (0, 1]")
    return _Segments(inner, length / (length + 2.0 * lt), k)


def _evaluate(log_ratio: _LogRatio, strain: ArrayLike, c0: object, model: str) -> Numeric:
    c0 = check_positive(c0, "c0")
    eps = check_strain(strain)
    _check_domain(log_ratio, eps, model)
    return like(c0 * np.exp(log_ratio.g(eps)), strain)


def _check_domain(log_ratio: _LogRatio, eps: np.ndarray, model: str) -> None:
    """Refuse a strain outside the model's domain (a NaN passes), naming the first."""
    lo, hi = log_ratio.domain
    outside = (eps <= lo) | (eps >= hi)
    if np.any(outside):
        i = int(np.flatnonzero(outside.ravel())[0])
        raise ModelDomainError(
            f"strain = {float(eps.ravel()[i])!r} is outside the domain of model {model!r}: "
            f"{lo:.6g} < strain < {hi:.6g} (a dimension would be non-positive or C infinite)"
        )
