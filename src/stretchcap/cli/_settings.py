"""``analyze``'s settings options: each one a key of the manifest's ``[analysis]`` table;
``measure``'s window (:func:`gauge_window`), resolved the same way.

An option given on the command line goes on top of the manifest's table, which goes on top
of the defaults (:meth:`stretchcap.pipeline.AnalysisSettings.layered`); an option left out
sets nothing, so the manifest's value (or the default) applies. ``results.json``'s
``settings`` holds what applied.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import click

from stretchcap import paper
from stretchcap.cli._common import FREQUENCY_HZ, LENGTH_MM, SEED, positive, within
from stretchcap.errors import StretchcapError
from stretchcap.io.analysis_table import ANALYSIS_KEYS, analysis_value, roi_centre

__all__ = [
    "OPTION_KEYS",
    "gauge_window",
    "settings_options",
    "settings_overrides",
    "window_help",
]

#: Option name → the ``[analysis]`` key it sets.
OPTION_KEYS = {
    "fit_range": "fit_range",
    "nonlinearity_sigma": "nonlinearity_sigma",
    "constant_nu_strain": "constant_nu_strain",
    "roi_mm": "width_roi_mm",
    "roi_centre_mm": "width_roi_centre_mm",
    "bootstrap": "bootstrap",
    "seed": "seed",
    "lcr_frequency_hz": "lcr_frequency_hz",
    "cycle": "cycle",
}


def _default(key: str) -> str:
    """`` [manifest, else DEFAULT]``: where an option left out takes its value."""
    value = ANALYSIS_KEYS[key].default
    if isinstance(value, list):
        text = ":".join(f"{v:g}" for v in value)
    else:
        text = value if isinstance(value, str) else f"{value:g}"
    return f" [manifest, else {text}]"


def window_help(key: str, *others: str) -> str:
    """`` [manifest's [analysis], else DEFAULT]`` of ``measure``'s window options: ``key``'s
    default for a width view, then those of ``others`` for a thickness view."""
    texts = [f"{ANALYSIS_KEYS[k].default:g}" for k in (key, *others)]
    text = f"{texts[0]} (width) or {texts[1]} (thickness)" if others else texts[0]
    return f" [manifest's [analysis], else {text}]"


_OPTIONS = (
    click.option(
        "--fit-range",
        metavar="LO:HI|auto",
        default=None,
        help="Strain range of the linear C fit (0:1 = 0–100 %), or auto: up to where the "
        "electrode-resistance nonlinearity leaves n σ." + _default("fit_range"),
    ),
    click.option(
        "--nonlinearity-sigma",
        type=positive(1e3),
        default=None,
        metavar="N",
        help="n of --fit-range auto." + _default("nonlinearity_sigma"),
    ),
    click.option(
        "--constant-nu-strain",
        type=within(0.0, paper.MAX_PLAUSIBLE_STRAIN),
        default=None,
        metavar="STRAIN",
        help="Strain whose ν the constant-ν models take (0.05 = 5 %)."
        + _default("constant_nu_strain"),
    ),
    click.option(
        "--roi-mm",
        type=LENGTH_MM,
        default=None,
        help="Length of the width gauge's measuring window [mm]." + _default("width_roi_mm"),
    ),
    click.option(
        "--roi-centre-mm",
        type=within(-paper.MAX_OPTION_LENGTH_MM, paper.MAX_OPTION_LENGTH_MM),
        default=None,
        help="Its centre along the sample from the frame's centre [mm], + towards the "
        "frame's bottom." + _default("width_roi_centre_mm"),
    ),
    click.option(
        "--bootstrap",
        type=click.IntRange(0, paper.MAX_BOOTSTRAP_DRAWS),
        default=None,
        metavar="DRAWS",
        help="Bootstrap resamples of the 95 % bands." + _default("bootstrap"),
    ),
    click.option(
        "--seed", type=SEED, default=None, help="Seed of the bootstrap." + _default("seed")
    ),
    click.option(
        "--lcr-frequency-hz",
        type=FREQUENCY_HZ,
        default=None,
        metavar="HZ",
        help="Excitation frequency of Cp-Rp logs [Hz]." + _default("lcr_frequency_hz"),
    ),
    click.option(
        "--cycle",
        default=None,
        metavar="settled|N",
        help="On a cyclic test, the cycle whose loading branch feeds the fits (0 = the "
        "first)." + _default("cycle"),
    ),
)


def settings_options(command: Callable) -> Callable:
    """Add every settings option to a click command (as keyword arguments)."""
    for option in reversed(_OPTIONS):
        command = option(command)
    return command


def _fit_range(text: str) -> Any:
    if text.strip().lower() == "auto":
        return "auto"
    lo, sep, hi = text.partition(":")
    try:
        return [float(lo), float(hi)] if sep else None
    except ValueError:
        return None


def _cycle(text: str) -> Any:
    try:
        return int(text)
    except ValueError:
        return text


def settings_overrides(options: dict[str, Any]) -> dict[str, Any]:
    """The ``[analysis]`` keys the given options set, checked (``options`` holds them by
    their parameter name, None where left out).

    Raises
    ------
    StretchcapError
        A value the manifest would refuse too, naming the option.
    """
    out = {}
    for name, key in OPTION_KEYS.items():
        text = options.get(name)
        if text is None:
            continue
        value = {"fit_range": _fit_range, "cycle": _cycle}.get(name, lambda v: v)(text)
        flag = "--" + name.replace("_", "-")
        if name == "fit_range" and value is None:
            raise StretchcapError(f"{flag} {text!r}: expected LO:HI (strain, e.g. 0:1) or auto")
        out[key] = _checked(flag, text, analysis_value, key, value)
    return out


def _checked(flag: str, text: Any, check: Callable[..., Any], *args: Any) -> Any:
    """``check(*args)``, its ``key = value: why`` worded as ``FLAG TEXT: why``."""
    try:
        return check(*args)
    except StretchcapError as exc:
        raise StretchcapError(f"{flag} {text}: {str(exc).partition(': ')[2]}") from None


def gauge_window(
    view: str,
    roi_mm: float | None,
    roi_centre_mm: float | None,
    table: Mapping[str, Any] | None = None,
) -> tuple[float, float]:
    """``measure``'s window for ``view``: its length and its centre from the frame's
    centre [mm], resolved as ``analyze`` resolves a sample's
    (:meth:`stretchcap.pipeline.AnalysisSettings.resolve`): the options (None: left out)
    over the manifest's ``[analysis]`` ``table`` (None: no manifest, the defaults of
    :data:`~stretchcap.io.analysis_table.ANALYSIS_KEYS` only) over the defaults.
    A width view takes ``width_roi_mm`` and ``width_roi_centre_mm``; a thickness view
    ``thickness_roi_mm`` and no centre (:func:`stretchcap.io.analysis_table.roi_centre`).

    Raises
    ------
    StretchcapError
        A value the manifest would refuse too, naming the option.
    """
    length_key = f"{view}_roi_mm"
    given = {}
    if roi_mm is not None:
        given[length_key] = _checked("--roi-mm", roi_mm, analysis_value, length_key, roi_mm)
    if roi_centre_mm is not None:
        centre = _checked("--roi-centre-mm", roi_centre_mm, roi_centre, view, roi_centre_mm)
        if view == "width":
            given["width_roi_centre_mm"] = centre
    if table is None:  # no manifest: the defaults, which are AnalysisSettings' own
        keys = (length_key, "width_roi_centre_mm")  # (tests/test_io_analysis_table.py)
        values = {key: ANALYSIS_KEYS[key].default for key in keys} | given
    else:  # the workflow's import costs ≈ 0.25 s a command: only with a manifest
        from stretchcap.pipeline.results import AnalysisSettings

        values = AnalysisSettings.resolve(table, given).to_dict()
    centre = values["width_roi_centre_mm"] if view == "width" else 0.0
    return float(values[length_key]), float(centre)
