"""The one registry of the strain-energy models and their parameters.

Every parameter is declared once (:class:`Parameter`): its name in the model (SI), its key
in files (STACK.toml, ``fit-material`` output: ``mu_mpa``), its unit ([Pa] inside, [MPa] in
files), the bounds :func:`stretchcap.materials.fit` searches and the narrower range
:func:`stretchcap.laminate.identify_electrode` searches. :data:`MATERIALS` maps a file's
``material`` name to its model and parameters, used by :func:`material_from_dict`;
:data:`MODELS` maps a fittable model's name (``ogden3`` …) to the parameters it fits, its
builder and its initial guess, derived from the same declarations; :func:`field_units`
turns fitted values into the file keys and units.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import overload

import numpy as np

from stretchcap import paper
from stretchcap._arrays import FloatArray
from stretchcap.errors import StretchcapError
from stretchcap.materials.models import (
    BlatzKo,
    CompressibleNeoHooke,
    Hyperfoam,
    Material,
    MooneyRivlin,
    NeoHooke,
    Ogden,
    Yeoh,
)

__all__ = [
    "MPA",
    "Parameter",
    "MaterialSpec",
    "MATERIALS",
    "register_material",
    "material_from_dict",
    "FitModel",
    "MODELS",
    "field_units",
]

MPA = 1e6
"""Pascals in a megapascal: files and the CLI give moduli in [MPa]."""

_INF = np.inf


@dataclass(frozen=True)
class Parameter:
    """One declared parameter of a strain-energy model.

    Attributes
    ----------
    name : str
        Keyword of the model's class (and name in fit results), SI (``mu``).
    key : str
        Key in files: STACK.toml and ``stretchcap fit-material`` output (``mu_mpa``).
    unit : str
        Unit inside stretchcap: ``"Pa"`` (given in [MPa] in files) or ``"-"``.
    description : str
        What it is, in one line.
    bounds : tuple of float
        (lower, upper) that :func:`stretchcap.materials.fit` searches.
    identify_bounds : tuple of float or None
        (lower, upper) that :func:`stretchcap.laminate.identify_electrode` searches (ours,
        narrower: a stack's ν_w identifies its electrodes only weakly); None: unbounded.
    required : bool
        Whether a file must give it (False: the model's default applies).
    terms : bool
        One value per term of a multi-term model (a list in files).
    """

    name: str
    key: str
    unit: str
    description: str
    bounds: tuple[float, float] = (-_INF, _INF)
    identify_bounds: tuple[float, float] | None = None
    required: bool = True
    terms: bool = False

    @property
    def file_unit(self) -> str:
        """Unit in files and on the command line (``"MPa"`` for moduli)."""
        return "MPa" if self.unit == "Pa" else self.unit

    @overload
    def to_si(self, value: float) -> float: ...
    @overload
    def to_si(self, value: FloatArray) -> FloatArray: ...
    def to_si(self, value: float | FloatArray) -> float | FloatArray:
        """A value in the file unit → SI."""
        return value * MPA if self.unit == "Pa" else value

    def to_file(self, value: float) -> float:
        """An SI value → the file unit."""
        return value / MPA if self.unit == "Pa" else value

    def term(self, index: int) -> Parameter:
        """Term ``index`` (1-based) of a multi-term parameter: ``mu_2``, key ``mu_2_mpa``."""
        suffix = "_mpa" if self.key.endswith("_mpa") else ""
        key = f"{self.key.removesuffix(suffix)}_{index}{suffix}"
        return dataclasses.replace(self, name=f"{self.name}_{index}", key=key, terms=False)


# ---------------------------------------------------------------------------------------------
# the declarations, one per parameter

_MODULUS_RANGE = (1e3, 1e9)  # identify_electrode: a shear modulus of 1 kPa to 1 GPa (ours)

_MU = Parameter("mu", "mu_mpa", "Pa", "shear modulus μ", (0.0, _INF), _MODULUS_RANGE)
_MU_TERMS = Parameter(
    "mu",
    "mu_mpa",
    "Pa",
    "μ_p of each term (may be negative)",
    (-_INF, _INF),
    _MODULUS_RANGE,
    terms=True,
)
_MU_FOAM = Parameter(
    "mu", "mu_mpa", "Pa", "μ_p of each term", (0.0, _INF), _MODULUS_RANGE, terms=True
)
_ALPHA = Parameter(
    "alpha",
    "alpha",
    "-",
    "exponent α_p of each term, non-zero",
    (-30.0, 30.0),
    (-20.0, 20.0),
    terms=True,
)
_POISSON = Parameter(
    "poisson",
    "poisson",
    "-",
    "small-strain Poisson's ratio ν, −1 < ν < 0.5",
    (-0.99, 0.4999),
    (-0.9, 0.499),
)
_POISSON_TERMS = dataclasses.replace(
    _POISSON, description="ν_p, one per term or one for all, −1 < ν < 0.5", terms=True
)
_BULK = Parameter("bulk", "bulk_mpa", "Pa", "bulk modulus κ", (0.0, _INF), (1e3, 1e12))
_C10 = Parameter("C10", "c10_mpa", "Pa", "modulus C10 (μ = 2(C10 + C01))")
_C01 = Parameter("C01", "c01_mpa", "Pa", "modulus C01")
_YEOH_C10 = Parameter("C10", "c10_mpa", "Pa", "modulus C10 (μ = 2 C10)", (0.0, _INF))
_C20 = Parameter("C20", "c20_mpa", "Pa", "modulus C20", required=False)
_C30 = Parameter("C30", "c30_mpa", "Pa", "modulus C30", required=False)


@dataclass(frozen=True)
class MaterialSpec:
    """A strain-energy model as files name it, with its declared parameters.

    Attributes
    ----------
    name : str
        The ``material`` of a STACK.toml layer (``"hyperfoam"``).
    cls : type
        The :class:`~stretchcap.materials.Material` subclass.
    parameters : tuple of Parameter
        Its parameters, in the order of the class's keywords.
    alternative : tuple of Parameter, optional
        Another parameter set, used when a key of it that ``parameters`` lacks is given
        (compressible neo-Hookean: ``mu_mpa, bulk_mpa`` instead of ``mu_mpa, poisson``).
    build : callable, optional
        ``build(**si_values)`` → material; ``cls`` when omitted.
    example : mapping
        File values of one valid material of this model (``{"mu_mpa": 0.1}``), which
        :func:`register_material` builds and the tests take every model's checks on (the
        energy's gradient, the uniaxial response): a model added is a model tested.
    """

    name: str
    cls: type[Material]
    parameters: tuple[Parameter, ...]
    alternative: tuple[Parameter, ...] = ()
    build: Callable[..., Material] | None = None
    example: Mapping[str, float | list[float]] = dataclasses.field(default_factory=dict)

    def parameter(self, name: str) -> Parameter | None:
        """The declaration of parameter ``name`` (either set), or None."""
        return next((p for p in self.parameters + self.alternative if p.name == name), None)

    def parameters_for(self, keys: Mapping[str, object]) -> tuple[Parameter, ...]:
        """The parameter set that the file keys ``keys`` give."""
        own = {p.key for p in self.parameters}
        if any(p.key in keys and p.key not in own for p in self.alternative):
            return self.alternative
        return self.parameters

    def make(self, **values: float | tuple[float, ...]) -> Material:
        """The material from SI parameter values."""
        return (self.build or self.cls)(**values)


def _compressible_neo_hooke(
    mu: float, poisson: float | None = None, bulk: float | None = None
) -> CompressibleNeoHooke:
    if poisson is not None:
        return CompressibleNeoHooke.from_poisson(mu, poisson)
    if bulk is None:
        raise StretchcapError("compressible-neo-hookean: give poisson or bulk")
    return CompressibleNeoHooke(mu, bulk)


MATERIALS: dict[str, MaterialSpec] = {}
"""The strain-energy models by the name files give them (DESIGN.md's STACK.toml), in the
order of registration (:func:`register_material`)."""


def register_material(spec: MaterialSpec) -> MaterialSpec:
    """Add a strain-energy model to :data:`MATERIALS`: its name not yet taken, and its
    ``example`` a valid material of its class (built here, through
    :func:`material_from_dict`, as a STACK.toml layer would be).

    Raises
    ------
    StretchcapError
        The name is taken, the example is missing, or it does not build a ``spec.cls``.
    """
    where = f"register_material({spec.name!r})"
    if spec.name in MATERIALS:
        raise StretchcapError(f"{where}: a material named {spec.name!r} is already registered")
    if not spec.example:
        raise StretchcapError(f"{where}: give an example (file values of one valid material)")
    MATERIALS[spec.name] = spec
    try:
        built = material_from_dict({"material": spec.name, **spec.example}, where)
        if not isinstance(built, spec.cls):
            raise StretchcapError(f"{where}: its example built a {type(built).__name__}")
    except BaseException:
        del MATERIALS[spec.name]
        raise
    return spec


_LAYER_KEYS = {
    "material",
    "name",
    "thickness_mm",
    "dielectric",
    # electrical keys of a layer, read by stretchcap.laminate.Stack (the solved sensor's)
    "sheet_resistance_ohm_sq",
    "eps_r",
    "tan_delta",
}


def material_from_dict(spec: Mapping[str, object], where: str = "material") -> Material:
    """Build a material from field units: ``{"material": "hyperfoam", "mu_mpa": 0.32, ...}``.

    Keys per material (moduli in [MPa]), as declared in :data:`MATERIALS`: ``neo-hookean``
    mu_mpa; ``mooney-rivlin`` c10_mpa, c01_mpa; ``yeoh`` c10_mpa, c20_mpa, c30_mpa;
    ``ogden`` mu_mpa = [...], alpha = [...] (Eq :eq:`ogden`); ``compressible-neo-hookean``
    mu_mpa, poisson (or bulk_mpa); ``hyperfoam`` mu_mpa, alpha, poisson (Eq :eq:`hyperfoam`);
    ``blatz-ko`` mu_mpa. Keys other than these and ``name``, ``thickness_mm``,
    ``dielectric`` are refused.
    """
    kind = spec.get("material")
    if not isinstance(kind, str) or kind not in MATERIALS:
        raise StretchcapError(
            f"{where}: invalid material {kind!r}; valid: {', '.join(sorted(MATERIALS))}"
        )
    material = MATERIALS[kind]
    parameters = material.parameters_for(spec)
    unknown = set(spec) - {p.key for p in parameters} - _LAYER_KEYS
    if unknown:
        raise StretchcapError(f"{where}: unknown keys {sorted(unknown)} for material {kind!r}")
    kwargs = {}
    for p in parameters:
        if p.key not in spec:
            if not p.required:
                continue
            raise StretchcapError(f"{where}: material {kind!r} needs {p.key!r}")
        raw = spec[p.key]
        try:
            if isinstance(raw, bool) or (
                isinstance(raw, list) and any(isinstance(v, bool) for v in raw)
            ):
                raise TypeError("true/false is not a number")
            value = np.asarray(raw, dtype=float)
        except (TypeError, ValueError, OverflowError):  # "x", true, a table, a ragged list
            raise StretchcapError(
                f"{where}: {p.key} = {spec[p.key]!r:.40}: expected a number (or a list of them)"
            ) from None
        if value.ndim > 1 or value.size == 0 or (value.ndim == 1 and not p.terms):
            want = "a list of numbers, one per term" if p.terms else "one number"
            raise StretchcapError(f"{where}: {p.key} = {spec[p.key]!r:.40}: expected {want}")
        if not np.all(np.isfinite(value)):
            raise StretchcapError(f"{where}: {p.key} = {spec[p.key]!r} is not finite")
        if p.unit == "Pa" and np.any(np.abs(value) > paper.MAX_FILE_MODULUS_MPA):
            raise StretchcapError(
                f"{where}: {p.key} = {spec[p.key]!r:.40}: expected at most "
                f"{paper.MAX_FILE_MODULUS_MPA:g} MPa in magnitude (beyond any solid's)"
            )
        value = p.to_si(value)
        kwargs[p.name] = value.item() if value.ndim == 0 else tuple(value.tolist())
    terms = {p.key: np.size(kwargs[p.name]) for p in parameters if p.terms and p.name in kwargs}
    if len(set(terms.values())) > 1:  # checked before the model multiplies them
        counts = [f"{k} ({n} term{'s' * (n != 1)})" for k, n in terms.items()]
        raise StretchcapError(f"{where}: {' and '.join(counts)}: need the same number of terms")
    try:
        return material.make(**kwargs)
    except StretchcapError as exc:
        raise StretchcapError(f"{where}: {exc}") from None


# ---------------------------------------------------------------------------------------------
# the models files can name, each with an example that the tests check it on

for _spec in (
    MaterialSpec("neo-hookean", NeoHooke, (_MU,), example={"mu_mpa": 0.1}),
    MaterialSpec(
        "mooney-rivlin", MooneyRivlin, (_C10, _C01), example={"c10_mpa": 0.08, "c01_mpa": 0.02}
    ),
    MaterialSpec(
        "yeoh",
        Yeoh,
        (_YEOH_C10, _C20, _C30),
        example={"c10_mpa": 0.05, "c20_mpa": -1e-3, "c30_mpa": 5e-5},
    ),
    MaterialSpec(
        "ogden",
        Ogden,
        (_MU_TERMS, _ALPHA),
        example={"mu_mpa": [0.618, 0.00118, -0.00981], "alpha": [1.3, 5.0, -2.0]},
    ),
    MaterialSpec(
        "compressible-neo-hookean",
        CompressibleNeoHooke,
        (_MU, _POISSON),
        alternative=(_MU, _BULK),
        build=_compressible_neo_hooke,
        example={"mu_mpa": 0.1, "poisson": 0.4},
    ),
    MaterialSpec(
        "hyperfoam",
        Hyperfoam,
        (_MU_FOAM, _ALPHA, _POISSON_TERMS),
        example={"mu_mpa": [0.2, 0.01], "alpha": [2.0, 6.0], "poisson": [0.25, 0.4]},
    ),
    MaterialSpec("blatz-ko", BlatzKo, (_MU,), example={"mu_mpa": 0.1}),
):
    register_material(_spec)
del _spec


# ---------------------------------------------------------------------------------------------
# the fittable models


@dataclass(frozen=True)
class FitModel:
    """A model :func:`stretchcap.materials.fit` can fit, its parameters from :data:`MATERIALS`.

    Attributes
    ----------
    material : str
        The :data:`MATERIALS` entry it fits.
    parameters : tuple of Parameter
        The fitted parameters in order (one per term for a multi-term model).
    build : callable
        Parameter vector (SI) → material.
    guess : callable
        Initial parameter vector from an initial shear modulus [Pa].
    needs_lateral : bool
        Whether axial data alone cannot identify it (a Poisson's ratio).
    simpler : str or None
        The model of the same family with fewer parameters, suggested when a fit of this
        one is ill-determined (``ogden3`` → ``ogden2``); None for the simplest.
    """

    material: str
    parameters: tuple[Parameter, ...]
    build: Callable[[FloatArray], Material]
    guess: Callable[[float], FloatArray]
    needs_lateral: bool = False
    simpler: str | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the fitted parameters (moduli [Pa])."""
        return tuple(p.name for p in self.parameters)

    @property
    def lower(self) -> tuple[float, ...]:
        return tuple(p.bounds[0] for p in self.parameters)

    @property
    def upper(self) -> tuple[float, ...]:
        return tuple(p.bounds[1] for p in self.parameters)


def _fitted(
    material: str,
    build: Callable[[FloatArray], Material],
    guess: Callable[[float], FloatArray],
    *,
    terms: int | None = None,
    needs_lateral: bool = False,
    simpler: str | None = None,
) -> FitModel:
    """A :class:`FitModel` of ``material``: its declared parameters, or ``terms`` of each."""
    declared = MATERIALS[material].parameters
    if terms is not None:
        declared = tuple(p.term(i + 1) for p in declared for i in range(terms))
    return FitModel(material, declared, build, guess, needs_lateral, simpler)


def _ogden(n: int) -> FitModel:
    alphas = {1: (2.0,), 2: (2.0, -2.0), 3: (1.5, 5.0, -2.0)}[n]

    def guess(mu0: float) -> FloatArray:
        return np.array([2 * mu0 / (n * a) for a in alphas] + list(alphas))

    simpler = f"ogden{n - 1}" if n > 1 else "neo-hookean"  # Ogden α = 2 is neo-Hookean
    return _fitted(
        "ogden",
        lambda x: Ogden(tuple(map(float, x[:n])), tuple(map(float, x[n:]))),
        guess,
        terms=n,
        simpler=simpler,
    )


MODELS: dict[str, FitModel] = {
    "neo-hookean": _fitted("neo-hookean", lambda x: NeoHooke(x[0]), lambda m: np.array([m])),
    "mooney-rivlin": _fitted(
        "mooney-rivlin",
        lambda x: MooneyRivlin(*x),
        lambda m: np.array([0.4 * m, 0.1 * m]),
        simpler="neo-hookean",
    ),
    "yeoh": _fitted(
        "yeoh",
        lambda x: Yeoh(*x),
        lambda m: np.array([0.5 * m, 0.0, 0.0]),
        simpler="neo-hookean",  # Yeoh with C20 = C30 = 0
    ),
    **{f"ogden{n}": _ogden(n) for n in (1, 2, 3)},
    "compressible-neo-hookean": _fitted(
        "compressible-neo-hookean",
        lambda x: CompressibleNeoHooke.from_poisson(x[0], x[1]),
        lambda m: np.array([m, 0.3]),
        needs_lateral=True,
    ),
    "hyperfoam": _fitted(
        "hyperfoam",
        lambda x: Hyperfoam(x[0], x[1], x[2]),
        lambda m: np.array([m, 2.0, 0.3]),
        needs_lateral=True,
        simpler="compressible-neo-hookean",
    ),
    "blatz-ko": _fitted("blatz-ko", lambda x: BlatzKo(x[0]), lambda m: np.array([m])),
}
"""Fittable models: name → parameters (moduli [Pa]), builder, initial guess, the simpler model
of the family; bounds declared."""


def field_units(model: str, values: Mapping[str, float]) -> dict[str, float]:
    """Fitted values (SI, by parameter name) → the file keys and units (``mu_mpa`` [MPa]).

    Parameters
    ----------
    model : str
        A key of :data:`MODELS`.
    values : mapping
        Parameter name → value (or standard error) in SI, as in a fit result.
    """
    if model not in MODELS:
        raise StretchcapError(f"invalid model selection {model!r}; valid: {', '.join(MODELS)}")
    declared = {p.name: p for p in MODELS[model].parameters}
    return {declared[k].key: declared[k].to_file(v) for k, v in values.items()}
