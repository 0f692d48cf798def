r"""A bonded stack of hyperelastic layers under uniaxial stretch with free faces.

Every layer :math:`i` (reference thickness :math:`H_i`) shares the axial stretch
:math:`\lambda_L` and the width stretch :math:`\lambda_w`; its thickness stretch
:math:`\lambda_{t,i}` is free. The stack's strain energy per unit reference length and width

.. math:: \Pi(\lambda_w, \lambda_{t,1}, \dots) = \sum_i H_i\,W_i(\lambda_L, \lambda_w, \lambda_{t,i})
   :label: stack-energy

is stationary (minimal):

.. math:: \frac{\partial W_i}{\partial\lambda_{t,i}} = 0 \;\; (\sigma_{t,i} = 0),\qquad
   \sum_i H_i \frac{\partial \hat W_i}{\partial\lambda_w} = 0
   \;\;\Longleftrightarrow\;\; \sum_i t_i\,\sigma_{w,i} = 0
   :label: stack-equilibrium

with current thicknesses :math:`t_i = H_i\lambda_{t,i}`. An incompressible layer has
:math:`\lambda_{t,i} = 1/(\lambda_L\lambda_w)` and enters through its reduced energy
:math:`\hat W_i(\lambda_L, \lambda_w) = W_i(\lambda_L, \lambda_w, 1/(\lambda_L\lambda_w))`.
The system is solved by a Newton method vectorised over the strain points (the arrow-shaped
Hessian is eliminated layer by layer), with continuation from the previous strain for points
that fail. Results: the stack's width ratio :math:`\nu_w`, the dielectric's thickness ratio
:math:`\nu_t` (Hencky :math:`-\ln\lambda/\ln\lambda_L` and Cauchy
:math:`-(\lambda-1)/(\lambda_L-1)`), the capacitance ratio

.. math:: C/C_0 = \lambda_L\lambda_w / \lambda_{t,\mathrm{d}}
   :label: laminate-capacitance

(parallel plate, Eq 1 of the paper, with the dielectric's own thickness stretch), and the
axial force per unit reference width :math:`F/W_0 = \sum_i H_i P_{L,i}`.

The capacitance itself, C [F] of a stack, is the capacitance model ``laminate``
(:func:`stretchcap.capacitance.laminate`), which solves the stack here: the physics of
capacitance imports this module, never the other way round.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from stretchcap import paper
from stretchcap._arrays import FloatArray, Numeric, like
from stretchcap._files import long_number_at, open_regular
from stretchcap.errors import ConvergenceError, InputFileError, StretchcapError
from stretchcap.materials import (
    MATERIALS,
    CompressibleNeoHooke,
    Hyperfoam,
    Material,
    material_from_dict,
    secant_modulus,
)

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = [
    "Layer",
    "Stack",
    "LaminateResult",
    "solve",
    "standard_stack",
    "IdentificationResult",
    "identify_electrode",
    "gauge_factor_map",
    "plot_gauge_factor_map",
    "free_edge_correction",
]

MM = 1e-3


@dataclass(frozen=True)
class Layer:
    """One layer of a stack.

    Attributes
    ----------
    name : str
    thickness : float
        Reference thickness H [m], > 0.
    material : Material
    dielectric : bool
        True for the layer whose thickness sets the capacitance.
    sheet_resistance : float or None
        Sheet resistance of an electrode at rest [Ω/□] (STACK.toml's
        ``sheet_resistance_ohm_sq``); None: :data:`stretchcap.paper.ELECTRODE_SHEET_RESISTANCE`.
    eps_r : float or None
        Relative permittivity of an insulating layer [-]; None: the dielectric's default
        :data:`stretchcap.paper.DIELECTRIC_EPS_R`.
    tan_delta : float or None
        Loss tangent of an insulating layer [-]; None:
        :data:`stretchcap.paper.DIELECTRIC_TAN_DELTA`.

    The electrical attributes are used by the solved sensor (:mod:`stretchcap.fem`) only;
    the layers next to the dielectric are its electrodes.
    """

    name: str
    thickness: float
    material: Material
    dielectric: bool = False
    sheet_resistance: float | None = None
    eps_r: float | None = None
    tan_delta: float | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.thickness) and self.thickness > 0):
            raise StretchcapError(
                f"layer {self.name!r}: thickness must be > 0 (got {self.thickness * 1e3:g} mm)"
            )
        for key, value, low in (
            ("sheet_resistance_ohm_sq", self.sheet_resistance, 0.0),
            ("eps_r", self.eps_r, 1.0),
            ("tan_delta", self.tan_delta, 0.0),
        ):
            if value is not None and not (np.isfinite(value) and value >= low):
                raise StretchcapError(
                    f"layer {self.name!r}: {key} must be >= {low:g} (got {value})"
                )
        if self.dielectric and self.sheet_resistance is not None:
            raise StretchcapError(
                f"layer {self.name!r}: the dielectric has no sheet_resistance_ohm_sq"
            )


@dataclass(frozen=True)
class Stack:
    """A bonded stack of layers, bottom to top, exactly one of them the dielectric."""

    layers: tuple[Layer, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "layers", tuple(self.layers))
        if not self.layers:
            raise StretchcapError("stack has no layers")
        n_d = sum(layer.dielectric for layer in self.layers)
        if n_d != 1:
            names = [layer.name for layer in self.layers if layer.dielectric]
            raise StretchcapError(
                "stack needs exactly one layer marked dielectric = true "
                f"(got {n_d}: {names or 'none'})"
            )

    @property
    def dielectric_index(self) -> int:
        return next(i for i, layer in enumerate(self.layers) if layer.dielectric)

    @property
    def dielectric(self) -> Layer:
        return self.layers[self.dielectric_index]

    @property
    def thickness(self) -> float:
        """Total reference thickness [m]."""
        return float(sum(layer.thickness for layer in self.layers))

    def with_dielectric_thickness(self, thickness: float) -> Stack:
        """The same stack with the dielectric's reference thickness set to ``thickness`` [m]."""
        layers = list(self.layers)
        layers[self.dielectric_index] = dataclasses.replace(self.dielectric, thickness=thickness)
        return Stack(tuple(layers))

    def with_layer_material(self, index: int, material: Material) -> Stack:
        layers = list(self.layers)
        layers[index] = dataclasses.replace(layers[index], material=material)
        return Stack(tuple(layers))

    @classmethod
    def from_dict(cls, spec: dict[str, Any], where: str = "stack") -> Stack:
        """Build from DESIGN.md's STACK.toml structure: ``{"layer": [{...}, ...]}``.

        Each layer: ``name``, ``thickness_mm``, ``material`` and its parameters in [MPa]
        (see :func:`stretchcap.materials.material_from_dict`), ``dielectric = true`` on one;
        optionally ``sheet_resistance_ohm_sq`` (an electrode), ``eps_r`` and ``tan_delta``
        (the dielectric or another insulating layer), see :class:`Layer`.
        """
        if unknown := sorted(set(spec) - {"layer"}):  # refused as a layer's unknown keys are
            raise StretchcapError(f"{where}: unknown top-level keys {unknown}: only [[layer]]")
        layers = spec.get("layer")
        if not isinstance(layers, list) or not layers:
            raise StretchcapError(f"{where}: no [[layer]] tables")
        built = []
        for k, entry in enumerate(layers):
            name = str(entry.get("name", f"layer {k + 1}"))
            here = f"{where}: layer {name!r}"
            if "thickness_mm" not in entry:
                raise StretchcapError(f"{here}: needs thickness_mm")
            try:
                thickness = float(entry["thickness_mm"]) * MM
            except (TypeError, ValueError, OverflowError):
                raise StretchcapError(
                    f"{here}: thickness_mm {entry['thickness_mm']!r} is not a number"
                ) from None
            if not thickness <= paper.MAX_OPTION_LENGTH_MM * MM:  # 1e300 mm: garbage, not a film
                raise StretchcapError(
                    f"{here}: thickness_mm {entry['thickness_mm']!r}: at most "
                    f"{paper.MAX_OPTION_LENGTH_MM:g} mm"
                )
            material = material_from_dict(entry, where=here)
            electrical = {}
            for key, attr in (
                ("sheet_resistance_ohm_sq", "sheet_resistance"),
                ("eps_r", "eps_r"),
                ("tan_delta", "tan_delta"),
            ):
                if key in entry:
                    value = entry[key]
                    if isinstance(value, bool) or not isinstance(value, int | float):
                        raise StretchcapError(f"{here}: {key} {value!r} is not a number")
                    electrical[attr] = float(value)
            try:
                dielectric = bool(entry.get("dielectric", False))
                built.append(Layer(name, thickness, material, dielectric, **electrical))
            except StretchcapError as exc:
                raise StretchcapError(f"{where}: {exc}") from None
        try:
            return cls(tuple(built))
        except StretchcapError as exc:
            raise StretchcapError(f"{where}: {exc}") from None

    def to_toml(self, comment: str = "") -> str:
        """The STACK.toml text of this stack, the inverse of :meth:`from_dict`: each layer's
        material parameters under the keys and in the units of the materials registry, the
        electrical attributes that are set; ``comment`` heads it (one ``#`` line each)."""
        lines = [f"# {line}" for line in comment.splitlines()]
        for layer in self.layers:
            material = layer.material
            spec = MATERIALS[material.name]
            lines += [*([""] if lines else []), "[[layer]]", f"name = {json.dumps(layer.name)}"]
            lines.append(f"thickness_mm = {float(layer.thickness / MM)!r}")
            lines.append(f"material = {json.dumps(material.name)}")
            for key, value in material.parameters.items():
                declared = spec.parameter(key)
                if declared is None:
                    raise StretchcapError(
                        f"layer {layer.name!r}: parameter {key!r} has no file key"
                    )
                if isinstance(value, tuple):
                    converted = [float(declared.to_file(v)) for v in value]
                    text = repr(converted[0]) if len(converted) == 1 else repr(converted)
                else:
                    text = repr(float(declared.to_file(value)))
                lines.append(f"{declared.key} = {text}")
            for key, electrical in (
                ("sheet_resistance_ohm_sq", layer.sheet_resistance),
                ("eps_r", layer.eps_r),
                ("tan_delta", layer.tan_delta),
            ):
                if electrical is not None:
                    lines.append(f"{key} = {float(electrical)!r}")
            if layer.dielectric:
                lines.append("dielectric = true")
        return "\n".join(lines) + "\n"

    @classmethod
    def from_toml(cls, path: str | PathLike[str]) -> Stack:
        """Read a STACK.toml file (DESIGN.md)."""
        path = Path(path)
        try:
            with open_regular(path) as fh:  # a regular file, size-capped (else InputFileError)
                raw = fh.read()
        except OSError as exc:
            raise InputFileError(path, f"cannot read it: {exc.strerror or exc}") from None
        try:
            spec = tomllib.loads(raw.decode("utf-8"))
        except UnicodeDecodeError as exc:
            line = raw[: exc.start].count(b"\n") + 1
            raise InputFileError(path, f"not UTF-8 text ({exc.reason})", line) from None
        except tomllib.TOMLDecodeError as exc:
            raise InputFileError(path, f"not valid TOML: {exc}") from None
        except RecursionError:  # deep nesting
            raise InputFileError(path, "not valid TOML: nested too deep") from None
        except ValueError:  # an integer of more digits than Python converts
            at, key = long_number_at(raw.decode("utf-8"))
            where = f"{key} = " if key else ""
            raise InputFileError(
                path,
                f"{where}an integer of more than {sys.get_int_max_str_digits()} digits: not a value",
                at,
            ) from None
        return cls.from_dict(spec, where=str(path))


def standard_stack(
    dielectric_thickness: float = paper.STANDARD_THICKNESS,
    electrode_thickness: float = paper.ELECTRODE_THICKNESS,
    electrode_alpha: float = 2.0,
) -> Stack:
    """The paper's standard sensor as a stack (DESIGN.md defaults).

    Electrodes: EIG–silicone as a one-term hyperfoam (α = ``electrode_alpha``, default 2;
    ν = 0.25) with μ such that the secant modulus over 10 % is 0.8 MPa; dielectric: compressible neo-Hookean with ν = 0.47
    and a secant modulus of 0.2 MPa over 10 %. μ is found by solving for the secant modulus,
    not set by hand.
    """
    electrode = _material_for_secant(
        lambda mu: Hyperfoam(mu, electrode_alpha, paper.ELECTRODE_NU),
        paper.ELECTRODE_SECANT_MODULUS,
    )
    dielectric = _material_for_secant(
        lambda mu: CompressibleNeoHooke.from_poisson(mu, paper.SILICONE_NU),
        paper.SILICONE_SECANT_MODULUS,
    )
    return _three_layer(electrode, electrode_thickness, dielectric, dielectric_thickness)


def _three_layer(electrode: Material, h_e: float, dielectric: Material, h_d: float) -> Stack:
    """The symmetric sensor: the ``dielectric`` (``h_d`` [m]) between two ``electrode``
    layers of ``h_e`` [m] each."""
    return Stack(
        (
            Layer("bottom electrode", h_e, electrode),
            Layer("dielectric", h_d, dielectric, dielectric=True),
            Layer("top electrode", h_e, electrode),
        )
    )


def _material_for_secant(
    build: Callable[[float], Material], target: float, strain: float = 0.1
) -> Material:
    """The material ``build(mu)`` whose secant modulus over ``strain`` is ``target`` [Pa]."""
    from scipy.optimize import brentq

    mu = float(brentq(lambda m: secant_modulus(build(m), strain) - target, target / 20, target))
    return build(mu)


# --------------------------------------------------------------------------------------------
# the solve


@dataclass(frozen=True)
class LaminateResult:
    """The stack's response at each strain.

    Attributes
    ----------
    strain : ndarray
        Engineering axial strain ε [-].
    stretch_width : ndarray
        λ_w [-].
    stretch_thickness : ndarray
        λ_t of every layer, shape (n_layers, n_points) [-].
    nu_w, nu_t : ndarray
        Hencky ratios −ln λ_w/ln λ_L (stack) and −ln λ_t,d/ln λ_L (dielectric) [-]; at ε = 0
        their small-strain limits.
    nu_w_cauchy, nu_t_cauchy : ndarray
        Cauchy ratios −(λ − 1)/ε [-].
    capacitance_ratio : ndarray
        C/C0, Eq :eq:`laminate-capacitance` [-].
    force_per_width : ndarray
        Axial force per unit reference width F/W0 [N/m].
    nominal_stress : ndarray
        F/(W0 ΣH), the stack's stress-strain curve [Pa].
    layer_names : tuple of str
    """

    strain: FloatArray
    stretch_width: FloatArray
    stretch_thickness: FloatArray
    nu_w: FloatArray
    nu_t: FloatArray
    nu_w_cauchy: FloatArray
    nu_t_cauchy: FloatArray
    capacitance_ratio: FloatArray
    force_per_width: FloatArray
    nominal_stress: FloatArray
    layer_names: tuple[str, ...]

    def to_frame(self) -> pd.DataFrame:
        """One row per strain point."""
        import pandas as pd

        cols = {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name not in ("stretch_thickness", "layer_names")
        }
        for name, lt in zip(self.layer_names, self.stretch_thickness, strict=True):
            cols[f"stretch_thickness[{name}]"] = lt
        return pd.DataFrame(cols)


_H = 1e-6  # relative step of the finite-difference second derivatives


def _reduced_width_gradient(mat: Material, ll: FloatArray, lw: FloatArray) -> FloatArray:
    """∂Ŵ/∂λ_w of an incompressible material, at λ_t = 1/(λ_L λ_w)."""
    lt = 1 / (ll * lw)
    g = mat.gradient(ll, lw, lt)
    grad: FloatArray = g[1] - lt / lw * g[2]  # numpy leaves g[1] untyped
    return grad


def _newton(
    stack: Stack, ll: FloatArray, lw: FloatArray, lt: FloatArray, tol: float = 1e-12
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Vectorised Newton on Eq :eq:`stack-equilibrium`; returns λ_w, λ_t, converged mask."""
    layers = stack.layers
    h_ref = np.array([layer.thickness for layer in layers])[:, None] / stack.thickness
    mu_ref = max(layer.material.shear_modulus for layer in layers)
    lw, lt = lw.copy(), lt.copy()
    done = np.zeros(ll.shape, dtype=bool)
    for _ in range(50):
        g_w = np.zeros_like(ll)
        k_ww = np.zeros_like(ll)
        schur_r = np.zeros_like(ll)
        schur_k = np.zeros_like(ll)
        cols: list[tuple[FloatArray, FloatArray, FloatArray] | None] = []
        for i, layer in enumerate(layers):
            m, hi = layer.material, h_ref[i]
            dw = _H * lw
            if m.incompressible:
                lt[i] = 1 / (ll * lw)
                gw = _reduced_width_gradient(m, ll, lw)
                kww = (
                    _reduced_width_gradient(m, ll, lw + dw)
                    - _reduced_width_gradient(m, ll, lw - dw)
                ) / (2 * dw)
                g_w += hi * gw / mu_ref
                k_ww += hi * kww / mu_ref
                cols.append(None)
                continue
            dt = _H * lt[i]
            g = m.gradient(ll, lw, lt[i]) / mu_ref
            gp_w = m.gradient(ll, lw + dw, lt[i]) / mu_ref
            gm_w = m.gradient(ll, lw - dw, lt[i]) / mu_ref
            gp_t = m.gradient(ll, lw, lt[i] + dt) / mu_ref
            gm_t = m.gradient(ll, lw, lt[i] - dt) / mu_ref
            k22 = (gp_w[1] - gm_w[1]) / (2 * dw)
            k23 = (gp_t[1] - gm_t[1]) / (2 * dt)
            k33 = (gp_t[2] - gm_t[2]) / (2 * dt)
            g_w += hi * g[1]
            k_ww += hi * k22
            # eliminate dλ_t,i = −(g3 + k23 dλ_w)/k33 (the layer's own row, divided by H_i)
            schur_r += hi * k23 * g[2] / k33
            schur_k += hi * k23**2 / k33
            cols.append((g[2], k23, k33))
        d_w = -(g_w - schur_r) / (k_ww - schur_k)
        steps = [np.abs(d_w / lw)]
        d_t: list[FloatArray | None] = []
        for i, c in enumerate(cols):
            if c is None:
                d_t.append(None)
                continue
            g3, k23, k33 = c
            d_t.append(-(g3 + k23 * d_w) / k33)
            steps.append(np.abs(d_t[-1] / lt[i]))
        rel = np.max(np.stack(steps), axis=0)
        damp = np.where(np.isfinite(rel), np.minimum(1.0, 0.2 / np.maximum(rel, 1e-300)), 0.0)
        lw = lw + damp * np.nan_to_num(d_w)
        for i, d in enumerate(d_t):
            if d is not None:
                lt[i] = lt[i] + damp * np.nan_to_num(d)
        done = np.isfinite(rel) & (rel < tol)
        if done.all():
            break
    for i, layer in enumerate(layers):
        if layer.material.incompressible:
            lt[i] = 1 / (ll * lw)
    ok = done & (lw > 0) & np.all(lt > 0, axis=0)
    return lw, lt, ok


def _initial_guess(stack: Stack, ll: FloatArray) -> tuple[FloatArray, FloatArray]:
    """λ_w and λ_t from small-strain ν: λ^(−ν̄) with a stiffness-weighted ν̄ for the width."""
    weights = np.array([layer.thickness * layer.material.shear_modulus for layer in stack.layers])
    nus = np.array([layer.material.poisson for layer in stack.layers])
    nu_bar = float(np.dot(weights, nus) / weights.sum())
    lw = ll ** (-nu_bar)
    lt = np.stack([ll ** (-(2 * nu - nu_bar) if nu < 0.5 else -(1 - nu_bar)) for nu in nus])
    lt = np.clip(lt, 1e-3, None)
    return lw, lt


def _continue(
    stack: Stack, ll_from: float, lw: FloatArray, lt: FloatArray, ll_to: float, substeps: int = 8
) -> tuple[FloatArray, FloatArray] | None:
    """Walk from a converged point to ``ll_to`` in substeps (scalar continuation)."""
    for s in np.linspace(ll_from, ll_to, substeps + 1)[1:]:
        lw_n, lt_n, ok = _newton(stack, np.array([s]), lw, lt)
        if not ok[0]:
            return None
        lw, lt = lw_n, lt_n
    return lw, lt


def solve(stack: Stack, strain: ArrayLike) -> LaminateResult:
    """Solve the stack under uniaxial stretch with free faces at each strain.

    Parameters
    ----------
    stack : Stack
    strain : array_like
        Engineering axial strain ε [-], > −1.

    Returns
    -------
    LaminateResult

    Raises
    ------
    ConvergenceError
        When a point does not converge, naming the strain.
    """
    eps = np.atleast_1d(np.asarray(strain, dtype=float)).ravel()
    if np.any(~np.isfinite(eps)) or np.any(eps <= -1):
        raise StretchcapError(f"strain must be finite and > -1 (got min {np.min(eps)})")
    tiny = 1e-6  # ratios at ε = 0 are their small-strain limits, evaluated at this strain
    ll = 1 + np.concatenate([eps, [tiny]])
    lw0, lt0 = _initial_guess(stack, ll)
    lw, lt, ok = _newton(stack, ll, lw0, lt0)
    order = np.argsort(np.abs(ll - 1))
    for k in order:
        if ok[k]:
            continue
        near = [j for j in order if ok[j] and abs(ll[j] - 1) <= abs(ll[k] - 1)]
        start = (1.0, np.ones(1), np.ones((len(stack.layers), 1)))
        if near:
            j = near[-1]
            start = (ll[j], lw[j : j + 1], lt[:, j : j + 1])
        walked = _continue(stack, start[0], start[1], start[2], ll[k])
        if walked is None:
            raise ConvergenceError(f"laminate solve did not converge at strain {ll[k] - 1:.6g}")
        lw[k], lt[:, k] = walked[0][0], walked[1][:, 0]
        ok[k] = True
    return _result(stack, ll, lw, lt)


def _ratios(lam: FloatArray, ll: FloatArray, tiny_index: int) -> tuple[FloatArray, FloatArray]:
    with np.errstate(divide="ignore", invalid="ignore"):
        hencky = -np.log(lam) / np.log(ll)
        cauchy = -(lam - 1) / (ll - 1)
    at_zero = np.abs(ll - 1) < 1e-12
    hencky[at_zero] = hencky[tiny_index]
    cauchy[at_zero] = cauchy[tiny_index]
    return hencky[:tiny_index], cauchy[:tiny_index]


def _result(stack: Stack, ll: FloatArray, lw: FloatArray, lt: FloatArray) -> LaminateResult:
    d = stack.dielectric_index
    last = ll.size - 1
    nu_w, nu_w_c = _ratios(lw, ll, last)
    nu_t, nu_t_c = _ratios(lt[d], ll, last)
    force = np.zeros_like(ll)
    for i, layer in enumerate(stack.layers):
        g = layer.material.gradient(ll, lw, lt[i])
        force += layer.thickness * (g[0] - lt[i] / ll * g[2])
    n = last
    return LaminateResult(
        strain=ll[:n] - 1,
        stretch_width=lw[:n],
        stretch_thickness=lt[:, :n],
        nu_w=nu_w,
        nu_t=nu_t,
        nu_w_cauchy=nu_w_c,
        nu_t_cauchy=nu_t_c,
        capacitance_ratio=(ll * lw / lt[d])[:n],
        force_per_width=force[:n],
        nominal_stress=force[:n] / stack.thickness,
        layer_names=tuple(layer.name for layer in stack.layers),
    )


# --------------------------------------------------------------------------------------------
# identification of electrode parameters from a measured ν_w(ε)


@dataclass(frozen=True)
class IdentificationResult:
    """Result of :func:`identify_electrode`.

    Attributes
    ----------
    parameters, stderr : dict
        Fitted parameters (moduli [Pa]) and standard errors from the Jacobian; the dielectric's
        are named ``dielectric.<name>``.
    rms_error : float
        RMS of all residuals (ν_w, and ν_t where it was given) [-].
    success : bool
    rms_error_w, rms_error_t : float
        RMS of ν_w,model − ν_w,measured and of ν_t,model − ν_t,measured (NaN where ν_t was
        not given) [-].
    starts : int
        Starting points tried (the first is the stack's own parameters).
    """

    parameters: dict[str, float]
    stderr: dict[str, float]
    rms_error: float
    success: bool
    rms_error_w: float = float("nan")
    rms_error_t: float = float("nan")
    starts: int = 1


def _identify_bounds(material: Material, names: Sequence[str]) -> tuple[FloatArray, FloatArray]:
    """Lower and upper bounds of parameters ``names`` (``mu[1]``: its term), as declared in
    :data:`stretchcap.materials.MATERIALS` (``identify_bounds``); unbounded where none is."""
    spec = MATERIALS.get(material.name)
    bounds = []
    for name in names:
        declared = None if spec is None else spec.parameter(name.partition("[")[0])
        found = None if declared is None else declared.identify_bounds
        bounds.append((-np.inf, np.inf) if found is None else found)
    return np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])


def _with_params(material: Material, names: Sequence[str], x: FloatArray) -> Material:
    """``material`` with parameters ``names`` set to ``x``; a name ``mu[1]`` sets one term."""
    if not names:
        return material
    params = {k: (list(v) if isinstance(v, tuple) else v) for k, v in material.parameters.items()}
    for name, value in zip(names, x, strict=True):
        base, _, idx = name.partition("[")
        current = params[base]
        if isinstance(current, list):
            if idx:
                current[int(idx.rstrip("]"))] = float(value)
            else:
                params[base] = [float(value)] * len(current)
        else:
            params[base] = float(value)
    return type(material)(**params)


def _start_values(material: Material, names: Sequence[str], what: str) -> FloatArray:
    """The current values of parameters ``names`` of ``material``; unknown names refused."""
    known = material.parameters
    for name in names:
        if name.partition("[")[0] not in known:
            raise StretchcapError(
                f"identify_electrode: the {what} ({material.name}) has no parameter {name!r}; "
                f"valid: {', '.join(known)}"
            )
    return np.array(
        [
            np.atleast_1d(known[n.partition("[")[0]])[int(n.partition("[")[2].rstrip("]") or 0)]
            for n in names
        ],
        dtype=float,
    )


def _measured(
    strain: ArrayLike, nu_w: ArrayLike, nu_t: ArrayLike | None, n_params: int
) -> tuple[FloatArray, list[FloatArray]]:
    """The measured curves as arrays, their sizes checked (ν_t None: not fitted)."""
    eps = np.asarray(strain, dtype=float).ravel()
    curves = [np.asarray(nu_w, dtype=float).ravel()]
    if nu_t is not None:
        curves.append(np.asarray(nu_t, dtype=float).ravel())
    for label, c in zip(("nu_w_measured", "nu_t_measured"), curves, strict=False):
        if c.size != eps.size:
            raise StretchcapError(f"{label}: {c.size} values for {eps.size} strains")
    if eps.size * len(curves) < n_params:
        raise StretchcapError(
            f"strain: {eps.size} points are too few to identify {n_params} parameters"
        )
    return eps, curves


def _starting_points(
    x0: FloatArray, lower: FloatArray, upper: FloatArray, starts: int, seed: int
) -> list[FloatArray]:
    """``x0`` and ``starts − 1`` random points: moduli (> 0 lower bound) log-uniform within
    :data:`~stretchcap.paper.IDENTIFY_START_DECADES` of ``x0``, the others uniform within the
    bounds clipped to ± :data:`~stretchcap.paper.IDENTIFY_START_SPAN`."""
    points = [np.clip(x0, lower, upper)]
    dec, span = paper.IDENTIFY_START_DECADES, paper.IDENTIFY_START_SPAN
    rng = np.random.default_rng(seed)
    finite_lo, finite_hi = np.where(np.isfinite(lower), lower, -1.0), np.minimum(upper, 1e12)
    for _ in range(starts - 1):
        x = np.empty_like(x0)
        for k, (v, lo, hi) in enumerate(zip(x0, finite_lo, finite_hi, strict=True)):
            if lo > 0 and v > 0:
                x[k] = v * 10 ** rng.uniform(-dec, dec)
            else:
                x[k] = rng.uniform(max(lo, -span), min(hi, span))
        points.append(np.clip(x, lower, upper))
    return points


def _parameter_space(
    material: Material,
    params: Sequence[str],
    dielectric: Material,
    dielectric_params: Sequence[str],
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Start values and bounds of the electrode's ``params`` then the dielectric's."""
    x0_e = _start_values(material, params, "electrode")
    x0_d = _start_values(dielectric, dielectric_params, "dielectric")
    lo_e, hi_e = _identify_bounds(material, params)
    lo_d, hi_d = _identify_bounds(dielectric, dielectric_params)
    return np.concatenate([x0_e, x0_d]), np.concatenate([lo_e, lo_d]), np.concatenate([hi_e, hi_d])


class _LeastSquaresSolution(Protocol):
    """The parts of :func:`scipy.optimize.least_squares`'s result read here (scipy ships no
    types): the parameters, half the sum of squared residuals, the residuals, the Jacobian
    and the optimiser's verdict."""

    x: FloatArray
    cost: float
    fun: FloatArray
    jac: FloatArray
    success: bool


def _best_fit(
    residuals: Callable[[FloatArray], FloatArray],
    points: Sequence[FloatArray],
    lower: FloatArray,
    upper: FloatArray,
) -> _LeastSquaresSolution:
    """The ``least_squares`` solution of lowest cost over the starting ``points`` (the first
    of them on a tie)."""

    fits: list[_LeastSquaresSolution] = [
        least_squares(residuals, x, bounds=(lower, upper), x_scale=np.abs(x) + 1e-3) for x in points
    ]
    return min(fits, key=lambda fit: fit.cost)


def identify_electrode(
    strain: ArrayLike,
    nu_w_measured: ArrayLike,
    stack: Stack,
    params: Sequence[str] = ("mu", "poisson"),
    *,
    nu_t_measured: ArrayLike | None = None,
    dielectric_params: Sequence[str] = (),
    starts: int = 1,
    seed: int = 0,
) -> tuple[Stack, IdentificationResult]:
    """Fit the electrode (every non-dielectric layer) parameters to a measured stack ν_w(ε),
    optionally with the dielectric's ν_t(ε) and some of the dielectric's own parameters.

    An incompressible dielectric has ν_t = 1 − ν_w; to reach a measured ν_w + ν_t ≠ 1 the
    dielectric must be compressible and its compressibility (``dielectric_params``, e.g.
    ``("bulk",)`` of a compressible neo-Hookean or ``("poisson",)`` of a hyperfoam) may be
    identified with the electrode.

    Parameters
    ----------
    strain : array_like
        Engineering strain [-] of the measurements (> 0).
    nu_w_measured : array_like
        The stack's Hencky width ratio at those strains [-].
    stack : Stack
        Starting stack; all non-dielectric layers must share one material.
    params : sequence of str
        Parameter names of that material (``mu``, ``alpha``, ``poisson``, ``bulk``; ``mu[1]``
        for one term of a multi-term model).
    nu_t_measured : array_like, optional
        The dielectric's Hencky thickness ratio at the same strains [-]; fitted with ν_w.
    dielectric_params : sequence of str
        Parameter names of the dielectric's material to fit too (reported as
        ``dielectric.<name>``).
    starts : int
        Starting points: the stack's own parameters and ``starts − 1`` random ones
        (reproducible from ``seed``); the lowest cost wins.
    seed : int

    Returns
    -------
    stack : Stack
        The stack with the fitted electrodes (and dielectric).
    result : IdentificationResult
    """
    names = list(params) + [f"dielectric.{n}" for n in dielectric_params]
    eps, curves = _measured(strain, nu_w_measured, nu_t_measured, len(names))
    if starts < 1:
        raise StretchcapError(f"identify_electrode: starts must be >= 1 (got {starts})")
    electrodes = [i for i, layer in enumerate(stack.layers) if not layer.dielectric]
    d = stack.dielectric_index
    material = stack.layers[electrodes[0]].material if electrodes else stack.dielectric.material
    if any(stack.layers[i].material != material for i in electrodes):
        raise StretchcapError("identify_electrode: the electrode layers differ in material")
    diel = stack.dielectric.material
    n_e = len(params)
    x0, lower, upper = _parameter_space(material, params, diel, dielectric_params)

    def build(x: FloatArray) -> Stack:
        mat = _with_params(material, params, x[:n_e])
        out = stack.with_layer_material(d, _with_params(diel, dielectric_params, x[n_e:]))
        for i in electrodes:
            out = out.with_layer_material(i, mat)
        return out

    def residuals(x: FloatArray) -> FloatArray:
        try:
            r = solve(build(x), eps)
        except StretchcapError:
            return np.full(eps.size * len(curves), 1.0)
        return np.concatenate([m - c for m, c in zip((r.nu_w, r.nu_t), curves, strict=False)])

    sol = _best_fit(residuals, _starting_points(x0, lower, upper, starts, seed), lower, upper)
    return build(sol.x), _identification(sol, names, eps.size, len(curves), starts)


def _identification(
    sol: _LeastSquaresSolution, names: Sequence[str], n_points: int, n_curves: int, starts: int
) -> IdentificationResult:
    """The :class:`IdentificationResult` of a ``least_squares`` solution."""
    dof = max(n_points * n_curves - len(names), 1)
    # in coordinates scaled by |x|: moduli [Pa] and ratios differ by 1e6 and an unscaled pinv
    # would cut the moduli's columns off as numerically zero
    scale = np.abs(sol.x) + 1e-12
    js = sol.jac * scale
    cov = scale[:, None] * np.linalg.pinv(js.T @ js) * scale[None, :] * (2 * sol.cost / dof)
    parts = [sol.fun[k * n_points : (k + 1) * n_points] for k in range(n_curves)]
    return IdentificationResult(
        parameters=dict(zip(names, map(float, sol.x), strict=True)),
        stderr=dict(zip(names, map(float, np.sqrt(np.clip(np.diag(cov), 0, None))), strict=True)),
        rms_error=float(np.sqrt(np.mean(sol.fun**2))),
        success=bool(sol.success),
        rms_error_w=float(np.sqrt(np.mean(parts[0] ** 2))),
        rms_error_t=float(np.sqrt(np.mean(parts[1] ** 2))) if n_curves > 1 else float("nan"),
        starts=starts,
    )


# --------------------------------------------------------------------------------------------
# design exploration


def gauge_factor_map(
    electrode_nu: ArrayLike,
    stiffness_ratio: ArrayLike,
    thickness_ratio: ArrayLike,
    strain: float = 1.0,
    dielectric: Material | None = None,
    alpha: float = 2.0,
) -> FloatArray:
    """Gauge factor (ΔC/C0)/ε of a symmetric three-layer sensor over its design space.

    Electrodes: one-term hyperfoam (Eq :eq:`hyperfoam` of :mod:`stretchcap.materials`) with
    Poisson's ratio ``electrode_nu`` and shear modulus ``stiffness_ratio`` × the dielectric's;
    each electrode is ``thickness_ratio`` × the dielectric's thickness. Isotropic
    incompressible sensors have a gauge factor of at most 1; above 1 only through the Poisson
    mismatch of the layers.

    Parameters
    ----------
    electrode_nu, stiffness_ratio, thickness_ratio : array_like
        Broadcast together [-].
    strain : float
        Engineering strain at which the gauge factor is taken [-].
    dielectric : Material, optional
        Default: the standard stack's dielectric (compressible neo-Hookean, ν = 0.47).
    alpha : float
        Electrode hyperfoam exponent [-].

    Returns
    -------
    ndarray
        Gauge factor [-], the broadcast shape of the inputs.
    """
    base = standard_stack()
    dielectric = dielectric or base.dielectric.material
    nu, ks, ts = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (electrode_nu, stiffness_ratio, thickness_ratio))
    )
    out = np.empty(nu.shape)
    h_d = base.dielectric.thickness
    for idx in np.ndindex(nu.shape):
        electrode = Hyperfoam(ks[idx] * dielectric.shear_modulus, alpha, nu[idx])
        stack = _three_layer(electrode, float(ts[idx] * h_d), dielectric, h_d)
        out[idx] = (solve(stack, [strain]).capacitance_ratio[0] - 1) / strain
    return out


def plot_gauge_factor_map(
    electrode_nu: Sequence[float] = (0.0, 0.25, 0.4),
    stiffness_ratio: ArrayLike | None = None,
    thickness_ratio: ArrayLike | None = None,
    strain: float = 1.0,
) -> Figure:
    """Figure: gauge factor over stiffness and thickness ratio, one panel per electrode ν.

    The contour GF = 1 marks the limit of an isotropic incompressible sensor. Our figure, not
    one of the paper's.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    ks = np.geomspace(0.3, 30, 13) if stiffness_ratio is None else np.asarray(stiffness_ratio)
    ts = np.geomspace(0.05, 1.0, 11) if thickness_ratio is None else np.asarray(thickness_ratio)
    fig, axes = plt.subplots(
        1, len(electrode_nu), figsize=(4 * len(electrode_nu), 3.6), squeeze=False
    )
    for ax, nu in zip(axes[0], electrode_nu, strict=True):
        gf = gauge_factor_map(nu, ks[None, :], ts[:, None], strain)
        cs = ax.contourf(ks, ts, gf, levels=12, cmap="viridis")
        ax.contour(ks, ts, gf, levels=[1.0], colors="w", linewidths=1.5)
        ax.set(xscale="log", yscale="log", title=f"electrode ν = {nu:g}")
        ax.set_xlabel("electrode / dielectric shear modulus")
        ax.set_ylabel("electrode / dielectric thickness")
        fig.colorbar(cs, ax=ax, label=f"gauge factor at ε = {strain:g}")
    fig.suptitle("Laminate model: gauge factor (white: GF = 1)")
    fig.tight_layout()
    return fig


def free_edge_correction(measured: ArrayLike, correction: ArrayLike) -> Numeric:
    """Effective (width-averaged) ratio from one measured at the free side face.

    Parameters
    ----------
    measured : numeric
        A Poisson's ratio measured at the free side face (e.g. ν_t from a side-view camera)
        [-]; scalar, ndarray or Series.
    correction : numeric
        ν_average − ν_face for the design at the same strains, from :func:`stretchcap.fem.
        free_edge_difference` [-].

    Returns
    -------
    numeric
        ν_effective = ν_measured + correction, the type of ``measured``.
    """
    values = np.asarray(measured, dtype=float) + np.asarray(correction, dtype=float)
    return like(np.asarray(values), measured)
