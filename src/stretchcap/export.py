"""The calibrated model's inverse for a controller: lookup table, CSV and C header.

:func:`export_c_header` writes the model's inverse as a self-contained C99 header: a
monotone table of (capacitance, strain) knots uniform in ln C and a monotone piecewise
cubic Hermite interpolant with Fritsch–Carlson slopes (F. N. Fritsch and R. E. Carlson,
"Monotone piecewise cubic interpolation", SIAM J. Numer. Anal. 17, 238–246 (1980),
doi:10.1137/0717021), found by binary search; :func:`export_csv` writes the same table.

The calibrated model itself, its readings and :func:`~stretchcap.calibration.calibrate`
live in :mod:`stretchcap.calibration`, the model file's schema in
:mod:`stretchcap.io.model_file`.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from stretchcap._output import write_text_atomic
from stretchcap.calibration import (
    CalibratedModel,
)
from stretchcap.errors import StretchcapError

__all__ = [
    "LookupTable",
    "lookup_table",
    "c_identifier",
    "export_c_header",
    "export_csv",
]


@dataclass(frozen=True)
class LookupTable:
    """Knots of the model's inverse: capacitance [pF], strain [-] and PCHIP slopes [1/pF].

    ``max_error`` is the largest absolute strain difference between the interpolant and the exact
    inverse measured at ``checked`` points between the knots.
    """

    capacitance_pf: np.ndarray
    strain: np.ndarray
    slope: np.ndarray
    max_error: float
    checked: int


def lookup_table(
    model: CalibratedModel,
    n_points: int | None = None,
    tolerance: float = 1e-5,
    per_interval: int = 16,
) -> LookupTable:
    """A monotone table of the model's inverse over its calibrated strain range.

    Knots are uniform in ln C (the inverse is smooth in ln C: ε ≈ (C/C0)^(1/n) − 1); the
    interpolant is the monotone cubic Hermite with Fritsch–Carlson slopes (scipy's PCHIP).
    Its error against the exact inverse is measured at ``per_interval`` points inside each
    interval between knots.

    Parameters
    ----------
    model : CalibratedModel
    n_points : int, optional
        Knots; when omitted, the fewest of 9, 17, 33, ... whose error is at most ``tolerance``.
    tolerance : float
        Largest error in strain allowed when choosing ``n_points`` [-].
    per_interval : int
        Check points per interval.
    """
    if n_points is not None and n_points < 2:
        raise StretchcapError(f"n_points = {n_points!r}: a table needs at least 2 points")
    if not tolerance > 0:
        raise StretchcapError(f"tolerance = {tolerance!r}: must be > 0")
    lo, hi = model.strain_range
    if not hi > lo:
        raise StretchcapError(f"the calibrated strain range {lo}..{hi} is a single point: no table")
    c_lo, c_hi = (float(v) for v in model.predict(np.array([lo, hi])))
    if not c_hi > c_lo:
        raise StretchcapError("the model's capacitance does not rise over its calibrated range")
    sizes = [n_points] if n_points is not None else [2**k + 1 for k in range(3, 17)]
    for n in sizes:
        table = _table(model, c_lo, c_hi, n, per_interval)
        if table.max_error <= tolerance:
            break
    return table


def _table(
    model: CalibratedModel, c_lo: float, c_hi: float, n: int, per_interval: int
) -> LookupTable:
    from scipy.interpolate import PchipInterpolator

    c = np.exp(np.linspace(np.log(c_lo), np.log(c_hi), n)) * 1e12
    c[0], c[-1] = c_lo * 1e12, c_hi * 1e12
    eps = model.exact_strain(c * 1e-12)
    eps[0], eps[-1] = model.strain_range  # the ends exactly
    if not np.all(np.diff(eps) > 0):
        raise StretchcapError("the model's inverse is not increasing over its calibrated range")
    interp = PchipInterpolator(c, eps)
    t = (np.arange(1, per_interval + 1) / (per_interval + 1))[None, :]
    check = (c[:-1, None] + t * np.diff(c)[:, None]).ravel()
    error = float(np.max(np.abs(interp(check) - model.exact_strain(check * 1e-12))))
    return LookupTable(c, eps, interp.derivative()(c), error, check.size)


def export_csv(
    model: CalibratedModel, path: str | os.PathLike | None = None, **table_options: Any
) -> str:
    """The lookup table as CSV ``capacitance_pf,strain,slope_per_pf`` (written to ``path`` if given)."""
    t = lookup_table(model, **table_options)
    text = pd.DataFrame(
        {"capacitance_pf": t.capacitance_pf, "strain": t.strain, "slope_per_pf": t.slope}
    ).to_csv(index=False, float_format="%.17g", lineterminator="\n")
    if path is not None:
        write_text_atomic(path, text)
    return text


def c_identifier(name: str) -> str:
    """A C identifier from a design name (``half-length`` → ``stretchcap_half_length``).

    Every character but ASCII letters, digits and ``_`` becomes ``_``.
    """
    return "stretchcap_" + re.sub(r"[^a-z0-9_]", "_", name.lower())


def c_comment_text(text: str) -> str:
    """``text`` made safe inside a C block comment and on one line.

    Printable ASCII is kept, except ``*/`` and ``/*`` (split by a space) and ``?`` runs that
    could form trigraphs (C99 translates ``??/`` before comments are seen); every other
    character (a backslash, a line break, non-ASCII) is written as ``<U+XXXX>``.
    """
    out = "".join(
        ch if " " <= ch <= "~" and ch not in "\\<" else f"<U+{ord(ch):04X}>" for ch in str(text)
    )
    out = out.replace("??", "?<U+003F>")
    while "*/" in out or "/*" in out:
        out = out.replace("*/", "* /").replace("/*", "/ *")
    return out


def export_c_header(
    model: CalibratedModel,
    path: str | os.PathLike | None = None,
    n_points: int | None = None,
    name: str | None = None,
    tolerance: float = 1e-5,
) -> str:
    """A self-contained C99 header reading strain from capacitance by the model's table.

    It defines ``<name>_strain_from_capacitance(double c_pf)`` (capacitance in pF, strain
    as a fraction) and ``<name>_strain_from_capacitance_flagged(double c_pf, int *flag)``,
    which sets ``*flag`` to −1 below the table, +1 above it (the strain clamped to the
    table's end) and 0 inside; NaN in gives NaN out and flag 2. The header's comment states
    the table's maximum error against the exact inverse (see :func:`lookup_table`) and the
    branch the model holds (:func:`branch_text`); a header per branch comes from
    ``model.for_branch("loading")`` and ``model.for_branch("unloading")``.

    Parameters
    ----------
    model : CalibratedModel
    path : path, optional
        Where to write the header (atomically); the text is returned either way.
    n_points : int, optional
        Number of knots (chosen to meet ``tolerance`` when omitted).
    name : str, optional
        Prefix of the C names; ``stretchcap_<design>`` when omitted.
    tolerance : float
        Error in strain the automatic choice of ``n_points`` meets [-].
    """
    from stretchcap import __version__

    name = c_identifier(model.design) if name is None else name
    if not re.fullmatch(r"[A-Za-z_]\w*", name, flags=re.ASCII):
        raise StretchcapError(f"name = {name!r} is not a C identifier")
    t = lookup_table(model, n_points=n_points, tolerance=tolerance)
    guard = name.upper() + "_H"
    n = t.capacitance_pf.size
    lo, hi = model.strain_range
    text = _C_TEMPLATE.format(
        version=__version__,
        design=c_comment_text(model.design),
        model=c_comment_text(model.model),
        branch=branch_text(model),
        c0_pf=model.c0 * 1e12,
        n=n,
        c_lo=t.capacitance_pf[0],
        c_hi=t.capacitance_pf[-1],
        lo=lo,
        hi=hi,
        max_error=t.max_error,
        checked=t.checked,
        guard=guard,
        size_macro=name.upper() + "_TABLE_SIZE",
        name=name,
        c_table=_c_array(t.capacitance_pf),
        eps_table=_c_array(t.strain),
        slope_table=_c_array(t.slope),
    )
    if path is not None:
        write_text_atomic(path, text)
    return text


def branch_text(model: CalibratedModel) -> str:
    """The readings a model was fitted to, in words (the C header's comment)."""
    text = {
        "loading": "the loading branch (strain rising) only",
        "unloading": "the unloading branch (strain falling) only",
        "both": "one curve over the loading and the unloading branch",
        None: "not recorded (the data's branches were not told apart)",
    }[model.branch]
    if model.branches is not None:
        text += ";\n * the model file also has one model per branch (stretchcap export --branch)"
    return text


def _c_array(values: np.ndarray) -> str:
    items = [f"{v:.17g}" for v in values]
    return ",\n".join("    " + ", ".join(items[i : i + 4]) for i in range(0, len(items), 4))


_C_TEMPLATE = """\
/* Strain from capacitance for the sensor design "{design}".
 *
 * Generated by stretchcap {version} from a calibrated model (model "{model}",
 * C0 = {c0_pf:.10g} pF). Self-contained C99; include it where it is used.
 * Branch: {branch}.
 *
 * Units: capacitance in pF, strain as engineering strain (fraction, 1.5 = 150 %).
 * Table: {n} knots uniform in ln C, from {c_lo:.10g} pF to {c_hi:.10g} pF, the calibrated
 * strain range {lo:.6g} to {hi:.6g}. Interpolation: monotone piecewise cubic Hermite with
 * Fritsch-Carlson (PCHIP) slopes, doi:10.1137/0717021; the interval by binary search.
 * Maximum error against the exact inverse of the model, measured at {checked} points
 * between the knots: {max_error:.3e} strain.
 * Outside the table the strain is clamped to the table's end and *flag is -1 (below) or
 * +1 (above); inside, *flag is 0; a NaN reading gives NaN and *flag 2.
 */
#ifndef {guard}
#define {guard}

#define {size_macro} {n}

static const double {name}_c_pf[{n}] = {{
{c_table}
}};

static const double {name}_strain[{n}] = {{
{eps_table}
}};

/* d(strain)/d(capacitance) at each knot [1/pF] */
static const double {name}_slope[{n}] = {{
{slope_table}
}};

static inline double {name}_strain_from_capacitance_flagged(double c_pf, int *flag)
{{
    const int last = {n} - 1;
    int lo = 0, hi = last, f = 0;
    double y;
    if (c_pf != c_pf) {{
        f = 2;
        y = c_pf;
    }} else if (c_pf <= {name}_c_pf[0]) {{
        f = c_pf < {name}_c_pf[0] ? -1 : 0;
        y = {name}_strain[0];
    }} else if (c_pf >= {name}_c_pf[last]) {{
        f = c_pf > {name}_c_pf[last] ? 1 : 0;
        y = {name}_strain[last];
    }} else {{
        while (hi - lo > 1) {{
            int mid = lo + (hi - lo) / 2;
            if ({name}_c_pf[mid] <= c_pf) lo = mid; else hi = mid;
        }}
        {{
            const double h = {name}_c_pf[hi] - {name}_c_pf[lo];
            const double t = (c_pf - {name}_c_pf[lo]) / h;
            const double t2 = t * t, t3 = t2 * t;
            y = (2.0 * t3 - 3.0 * t2 + 1.0) * {name}_strain[lo]
                + (t3 - 2.0 * t2 + t) * h * {name}_slope[lo]
                + (-2.0 * t3 + 3.0 * t2) * {name}_strain[hi]
                + (t3 - t2) * h * {name}_slope[hi];
        }}
    }}
    if (flag) *flag = f;
    return y;
}}

static inline double {name}_strain_from_capacitance(double c_pf)
{{
    return {name}_strain_from_capacitance_flagged(c_pf, 0);
}}

#endif /* {guard} */
"""
