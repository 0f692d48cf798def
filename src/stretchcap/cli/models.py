"""``predict`` and ``strain``: the capacitance models forward and inverted (DESIGN.md).

The model options are made from the capacitance registry
(:data:`stretchcap.capacitance.MODELS`): ``--model`` lists the registered models, and each
parameter name of their tables is one option (``nu_w`` → ``--nu-w``), given as its rows' kind says (coefficients, a
``STACK.toml``, a number within the row's ``bounds``) with help from the rows' symbol and
description. A model registered before the command runs needs no edit here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import click
import numpy as np

from stretchcap import paper
from stretchcap.capacitance import MODELS, ModelParameter
from stretchcap.cli._common import (
    CAPACITANCE_PF,
    EPS_R,
    FORMAT,
    LENGTH_MM,
    FiniteRange,
    cli,
    emit,
    parse_coefficients,
    parse_grid,
    within,
)
from stretchcap.errors import StretchcapError

KIND_ORDER = ("curve", "stack", "constant")
"""How a parameter is given on the command line, in the order of the options: coefficients
``A[,B,..]``, a ``STACK.toml``, one number."""


@dataclass(frozen=True)
class ParameterOption:
    """The command-line option of one model-parameter name, made from the registry's rows.

    Attributes
    ----------
    name : str
        The parameter's keyword (``"nu_w"``); the option is ``--nu-w``.
    rows : tuple of (str, ModelParameter)
        Each registered model that takes the parameter, with its table row.
    """

    name: str
    rows: tuple[tuple[str, ModelParameter], ...]

    @property
    def flag(self) -> str:
        """The option's flag: the name with hyphens (``--nu-w``)."""
        return "--" + self.name.replace("_", "-")

    @property
    def kind(self) -> str:
        """How the option is given: a curve when any model takes the parameter as one (a
        constant model reads one coefficient), else a stack, else a number."""
        kinds = {row.kind for _, row in self.rows}
        return next(k for k in KIND_ORDER if k in kinds)

    @property
    def models(self) -> tuple[str, ...]:
        """The models that take the parameter, in registration order."""
        return tuple(model for model, _ in self.rows)

    def help(self) -> str:
        """The option's help: what it takes, the models, and the row's description when
        every model describes the parameter alike."""
        first = self.rows[0][1]
        symbol = first.symbol or self.name
        if self.kind == "curve":
            lead = f"{symbol} coefficients A[,B,..] (constant first)"
        elif self.kind == "stack":
            lead = "STACK.toml"
        else:
            lead = symbol
        text = f"{lead} ({', '.join(self.models)})"
        descriptions = {row.description for _, row in self.rows}
        if len(descriptions) == 1:
            text += f": {descriptions.pop()}"
        if self.kind == "constant" and not first.required:
            default = first.default
            text += (
                f" (default {default:g})"
                if isinstance(default, float)
                else f" (default {default!r})"
            )
        return text + "."

    def click_option(self) -> click.Option:
        """The click option (``default=None``: a parameter left out is the model's default)."""
        kind: Any = None  # text: coefficients
        if self.kind == "stack":
            kind = click.Path(dir_okay=False)
        elif self.kind == "constant":
            bounds = next((row.bounds for _, row in self.rows if row.bounds is not None), None)
            kind = FiniteRange() if bounds is None else FiniteRange(*bounds, min_open=True)
        return click.Option([self.flag, self.name], type=kind, default=None, help=self.help())

    def value(self, given: Any) -> Any:
        """The parameter's value for the model from what the option was given."""
        if self.kind == "stack":
            from stretchcap.laminate import Stack

            return Stack.from_toml(given)
        if self.kind == "constant":
            return given
        coefficients = parse_coefficients(given, self.flag)
        most = paper.MAX_CURVE_COEFFICIENTS
        if coefficients is not None and len(coefficients) > most:
            raise StretchcapError(
                f"{self.flag}: {len(coefficients)} coefficients, at most {most} "
                f"(a polynomial of degree {most - 1})"
            )
        return coefficients


def parameter_options() -> tuple[ParameterOption, ...]:
    """One option per parameter name of the registered models (:data:`MODELS`): curves
    first, then stacks, then numbers, each in the order the registry first names them."""
    rows: dict[str, list[tuple[str, ModelParameter]]] = {}
    for spec in MODELS.values():
        for row in spec.parameters:
            rows.setdefault(row.name, []).append((spec.name, row))
    options = [ParameterOption(name, tuple(r)) for name, r in rows.items()]
    return tuple(sorted(options, key=lambda opt: KIND_ORDER.index(opt.kind)))


def _geometry_options() -> tuple[list[click.Option], list[click.Option]]:
    """The options every model takes: the model and C0 or the geometry (before the
    parameters), the transition correction (after them)."""
    before = [
        click.Option(
            ["--model", "model"],
            default=None,
            metavar="MODEL",
            help=f"Capacitance model: {', '.join(MODELS)}.",
        ),
        click.Option(
            ["--c0-pf"], type=CAPACITANCE_PF, default=None, help="Capacitance at rest [pF]."
        ),
        click.Option(["--length-mm"], type=LENGTH_MM, default=None, help="Gauge length [mm]."),
        click.Option(["--width-mm"], type=LENGTH_MM, default=None, help="Electrode width [mm]."),
        click.Option(
            ["--thickness-mm"], type=LENGTH_MM, default=None, help="Dielectric thickness [mm]."
        ),
        click.Option(["--eps-r"], type=EPS_R, default=None, help="Relative permittivity [-]."),
        click.Option(
            ["--fringe"],
            is_flag=True,
            help="Palmer's fringe-field factor on C0 (an upper bound).",
        ),
    ]
    after = [
        click.Option(
            ["--transition-mm"],
            type=within(0.0, paper.MAX_OPTION_LENGTH_MM),
            default=None,
            help="Transition length at each end [mm].",
        ),
        click.Option(
            ["--transition-factor"],
            type=within(0.0, 10.0),
            default=None,
            help=f"Transition strain / gauge strain ({paper.TRANSITION_FACTOR}).",
        ),
    ]
    return before, after


_MADE: list[Any] = [(), []]  # the registry's specs the options were made from, the options


def model_parameters() -> list[click.Parameter]:
    """The model options shared by ``predict`` and ``strain`` (DESIGN.md), made from the
    registry as it stands: ``--model``, C0 or the geometry, one option per parameter
    (:func:`parameter_options`), the transition correction. Made again only when a model
    was registered (or removed) since."""
    specs = tuple(MODELS.values())
    made, params = _MADE
    if len(made) != len(specs) or any(a is not b for a, b in zip(made, specs, strict=True)):
        before, after = _geometry_options()
        shared = [opt.click_option() for opt in parameter_options()]
        _refuse_clashes(shared, [*before, *after], "the model options")
        params = [*before, *shared, *after]
        _MADE[:] = [specs, params]
    return list(params)


def _refuse_clashes(params: Sequence[click.Parameter], others: Sequence[Any], whose: str) -> None:
    """Refuse a model parameter whose option takes the name of one of ``others``."""
    taken = {name for p in others for name in (p.name, *p.opts)}
    for p in params:
        clash = taken.intersection({p.name, *p.opts})
        if clash:
            raise StretchcapError(
                f"a model parameter's option {p.opts[0]} clashes with {whose} "
                f"{sorted(clash)[0]}: register the parameter under another name"
            )


class ModelCommand(click.Command):
    """A command whose first options are the models' (:func:`model_parameters`): a model
    registered before the command runs (or shows its help) brings its options with it."""

    _bare = False  # while True, params are the command's own (click's help option)

    @property
    def params(self) -> list[click.Parameter]:
        if self._bare:  # click appends its help option to this list, then pops it
            return self._own
        shared = model_parameters()
        _refuse_clashes(shared, self._own, f"{self.name}'s own")
        return [*shared, *self._own]

    @params.setter
    def params(self, value: list[click.Parameter]) -> None:
        self._own = list(value)

    def get_help_option(self, ctx: click.Context) -> click.Option | None:
        self._bare = True
        try:
            return super().get_help_option(ctx)
        finally:
            self._bare = False


RATIO_OPTIONS = {"nu_w": "ν_w", "nu_t": "ν_t"}
"""The model parameters that are Poisson's ratios (their symbols), checked for plausibility
at the strains a command evaluates them (:func:`check_ratios`)."""


def check_ratios(params: dict[str, Any], strain: Any) -> None:
    """Refuse a ``--nu-w``/``--nu-t`` that gives a Poisson's ratio beyond
    :data:`stretchcap.paper.MAX_POSSIBLE_RATIO` at ``strain`` and note one beyond
    :data:`stretchcap.paper.MAX_PLAUSIBLE_RATIO` (:func:`stretchcap.poisson.ratio_problem`)."""
    import warnings

    from stretchcap.errors import StretchcapWarning
    from stretchcap.poisson import ratio_problem

    for name, symbol in RATIO_OPTIONS.items():
        if name not in params:
            continue
        problem = ratio_problem(params[name], strain, symbol)
        if problem is None:
            continue
        refused, why = problem
        flag = "--" + name.replace("_", "-")
        if refused:
            raise StretchcapError(f"{flag}: {why}")
        warnings.warn(f"{flag}: {why}", StretchcapWarning, stacklevel=2)


def model_from_options(o: dict[str, Any]) -> tuple[str, float, dict[str, Any]]:
    """(model name, C0 [F], model parameters in SI) from the shared model options."""
    model = o["model"]
    if model is None:
        raise StretchcapError(f"--model is required; valid names: {', '.join(MODELS)}")
    if model not in MODELS:
        raise StretchcapError(
            f"invalid model selection {model!r}; valid names: {', '.join(MODELS)}"
        )
    dims = [o[k] for k in ("length_mm", "width_mm", "thickness_mm", "eps_r")]
    if o["c0_pf"] is not None:
        if o["width_mm"] is not None or o["thickness_mm"] is not None or o["eps_r"] is not None:
            raise StretchcapError(
                "give either --c0-pf or the geometry (--length-mm ... --eps-r), not both"
            )
        if not (np.isfinite(o["c0_pf"]) and o["c0_pf"] > 0):
            raise StretchcapError(f"--c0-pf {o['c0_pf']!r}: must be a positive number of pF")
        if o["fringe"]:
            raise StretchcapError("--fringe needs the geometry, not --c0-pf")
        if o["length_mm"] is not None and o["transition_mm"] is None:
            raise StretchcapError(
                "--length-mm with --c0-pf is used only by the transition correction: "
                "add --transition-mm, or give the whole geometry instead of --c0-pf"
            )
        c0 = o["c0_pf"] * 1e-12
    elif all(d is not None for d in dims):
        from stretchcap.geometry import SensorGeometry, palmer_fringe_factor

        lt = 0.0 if o["transition_mm"] is None else o["transition_mm"]
        geo = SensorGeometry.from_mm(
            o["length_mm"], o["width_mm"], o["thickness_mm"], o["eps_r"], transition_length_mm=lt
        )
        c0 = geo.c0
        if o["fringe"]:
            c0 *= palmer_fringe_factor(geo.stretchable_length, geo.width, geo.thickness)
    else:
        raise StretchcapError(
            "give --c0-pf, or all of --length-mm --width-mm --thickness-mm --eps-r"
        )
    # the model's parameters, and which of them it needs, from its parameter table
    table = {p.name: p for p in MODELS[model].parameters}
    params: dict[str, Any] = {}
    for opt in parameter_options():
        value = o.get(opt.name)
        if value is None:
            if opt.name in table and table[opt.name].required:
                raise StretchcapError(f"model {model!r} needs {opt.flag}")
            continue
        if opt.name not in table:
            raise StretchcapError(f"{opt.flag} is not a parameter of model {model!r}")
        params[opt.name] = opt.value(value)
    if o["transition_mm"] is not None:
        if o["length_mm"] is None:
            raise StretchcapError("--transition-mm needs --length-mm (the gauge length)")
        params["length"] = o["length_mm"] * 1e-3
        params["transition_length"] = o["transition_mm"] * 1e-3
        if o["transition_factor"] is not None:
            params["transition_factor"] = o["transition_factor"]
    elif o["transition_factor"] is not None:
        raise StretchcapError("--transition-factor needs --transition-mm")
    return model, c0, params


@cli.command(cls=ModelCommand)
@click.option(
    "--strain",
    "strain_grid",
    default="0:1.5:0.1",
    show_default=True,
    help="START:STOP:STEP (fraction).",
)
@FORMAT
def predict(strain_grid: str, fmt: str, **o: Any) -> None:
    """Capacitance of a sensor against strain by one of the paper's models."""
    from stretchcap import capacitance

    model, c0, params = model_from_options(o)
    strain = parse_grid(strain_grid)
    check_ratios(params, strain)
    c = capacitance.predict(strain, model, c0=c0, **params)
    gf = np.asarray(capacitance.gauge_factor(strain, c, c0))  # an array, as strain is
    at_zero = strain == 0
    if np.any(at_zero):  # the limit of (ΔC/C0)/ε at ε = 0 is the local slope
        gf[at_zero] = capacitance.local_gauge_factor(strain[at_zero], model, c0=c0, **params)
    emit(
        {"strain": strain, "capacitance_pf": c * 1e12, "gauge_factor": gf},
        fmt,
        {"model": model, "c0_pf": c0 * 1e12, "title": f"{model}: C0 = {c0 * 1e12:.4g} pF"},
    )


@cli.command(cls=ModelCommand)
@click.option(
    "--capacitance-pf",
    "capacitance_pf",
    multiple=True,
    type=CAPACITANCE_PF,
    help="Reading(s) [pF]; more may follow.",
)
@click.option(
    "--model-file", type=click.Path(dir_okay=False), default=None, help="A calibrated model (JSON)."
)
@click.option(
    "--branch",
    type=click.Choice(["loading", "unloading", "auto"]),
    default=None,
    help="With --model-file: read by that branch's model; auto: each reading's branch from "
    "the direction of change across the readings [default: the file's model].",
)
@click.option(
    "--trial",
    type=within(0.0, 1e6),
    default=None,
    help="With --model-file: the readings' trial on the calibration's count (its trials "
    "1..K in file order, K+1 the next): the curve shifted by the trials' drift to it.",
)
@click.option(
    "--no-band",
    "no_band",
    is_flag=True,
    help="With --model-file: leave out the curve's confidence band (strain_lower/upper), "
    "which costs one inversion per draw and reading: any number of readings is read "
    f"(with the band, at most {paper.MAX_BAND_READINGS}).",
)
@click.argument("rest", nargs=-1)
@FORMAT
def strain(
    capacitance_pf: tuple[float, ...],
    model_file: str | None,
    branch: str | None,
    trial: float | None,
    no_band: bool,
    rest: tuple[str, ...],
    fmt: str,
    **o: Any,
) -> None:
    """Strain read from capacitance readings through a model (the inverse of predict).

    With --model-file: strain_lower/upper is the curve's 95 % confidence band,
    prediction_lower/upper one reading's 95 % prediction interval; with --trial, both at that
    trial (docs/model-file.md).
    """
    from stretchcap import capacitance

    values, files = list(capacitance_pf), []
    for item in rest:
        try:  # float() reads '1_0' as 10: a Python literal, not a reading
            value = None if "_" in item else float(item)
        except ValueError:
            value = None
        if value is None:
            files.append(item)
        else:
            values.append(value)
    if model_file is not None:
        if len(files) > 1 or (files and values):
            raise StretchcapError("give readings either as values or as one READINGS.csv, not both")
        if not files and not values:
            raise StretchcapError("give readings: READINGS.csv or --capacitance-pf V [V ...]")
        if any(o.get(p.name) not in (None, False) for p in model_parameters()):
            raise StretchcapError("--model-file carries the model: drop the model options")
        from stretchcap.calibration import strain_from_model_file

        columns, extra = strain_from_model_file(
            model_file,
            files[0] if files else None,
            values,
            branch=branch,
            trial=trial,
            band=not no_band,
        )
        emit(columns, fmt, extra)
        return
    if branch is not None:
        raise StretchcapError("--branch needs --model-file (a model file with branches)")
    if no_band:
        raise StretchcapError("--no-band needs --model-file (only a model file has a band)")
    if trial is not None:
        raise StretchcapError("--trial needs --model-file (a model calibrated on trials)")
    if files:
        raise StretchcapError(
            f"{files[0]!r} is not a capacitance in pF (a READINGS.csv needs --model-file)"
        )
    if not values:
        raise StretchcapError(
            "give --capacitance-pf V [V ...] or --model-file M.json [READINGS.csv]"
        )
    model, c0, params = model_from_options(o)
    c = np.array(values) * 1e-12
    eps = capacitance.strain_from_capacitance(c, model, errors="nan", c0=c0, **params)
    check_ratios(params, np.append(eps, 0.0))  # at rest too, when no reading inverts
    flags = np.where(np.isnan(eps), "out-of-range", "")
    emit(
        {"capacitance_pf": c * 1e12, "strain": eps, "flags": flags},
        fmt,
        {
            "model": model,
            "c0_pf": c0 * 1e12,
            "range": capacitance.invertible_range(model, **params),
        },
    )
