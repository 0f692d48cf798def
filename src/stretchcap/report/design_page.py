"""The interactive design page: a Bokeh document, served locally or saved as one HTML file.

Sliders set the gauge length, width, dielectric and electrode thickness and the electrodes'
material (one-term hyperfoam: shear modulus μ, Poisson's ratio ν); the plots show the
laminate model's C(ε), ν_w(ε), ν_t(ε) and GF(ε) of that sensor (the same prediction as
:func:`stretchcap.design.predict_candidate`), the paper's models beside it (isotropic, Eq 6;
empirical with the paper's ratios, Eq 5 with ν(ε)) and the requirements as shaded regions
(the C0 range at rest, the working strain, the smallest GF). A Div named ``c_at_max`` shows
the laminate's C at the working strain.

Bokeh is an optional dependency (the ``design`` extra), imported inside the functions.
"""

from __future__ import annotations

import functools
import socket
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from stretchcap.design import Requirements, predict_candidate
from stretchcap.errors import StretchcapError

__all__ = ["build_document", "snapshot", "serve", "free_port", "page_prediction"]

MM, PF, MPA = 1e-3, 1e-12, 1e6

_SLIDERS = (  # name, title, start, end, step, default (field units)
    ("length", "gauge length [mm]", 20.0, 120.0, 1.0, 100.0),
    ("width", "width [mm]", 3.0, 15.0, 0.25, 10.0),
    ("thickness", "dielectric thickness [mm]", 0.2, 1.5, 0.02, 0.6),
    ("electrode_thickness", "electrode thickness [mm]", 0.05, 0.6, 0.01, 0.2),
    ("electrode_mu", "electrode shear modulus μ [MPa]", 0.05, 2.0, 0.01, None),
    ("electrode_nu", "electrode Poisson's ratio ν [-]", 0.0, 0.45, 0.01, 0.25),
)


def _bokeh() -> Any:
    try:
        import bokeh
    except ImportError:
        raise StretchcapError(
            "the design page needs Bokeh: pip install 'stretchcap[design]'"
        ) from None
    return bokeh


def _stack(values: dict[str, float]) -> Any:
    """The standard stack with the sliders' electrode material and thicknesses."""
    from stretchcap.laminate import Layer, Stack, standard_stack
    from stretchcap.materials import Hyperfoam

    base = standard_stack()
    electrode = Hyperfoam(values["electrode_mu"] * MPA, 2.0, values["electrode_nu"])
    return Stack(
        tuple(
            layer
            if layer.dielectric
            else Layer(layer.name, values["electrode_thickness"] * MM, electrode)
            for layer in base.layers
        )
    )


def default_values() -> dict[str, float]:
    """The sliders' start: the paper's standard sensor and our standard stack (field units)."""
    from stretchcap.laminate import standard_stack

    mu = float(np.atleast_1d(standard_stack().layers[0].material.parameters["mu"])[0]) / MPA
    return {name: (mu if d is None else d) for name, _, _, _, _, d in _SLIDERS}


def page_prediction(requirements: Requirements, values: dict[str, float]) -> dict[str, Any]:
    """What the page plots for slider ``values`` (field units): curves in pF and ratios."""
    from stretchcap import capacitance
    from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W

    cand = predict_candidate(
        requirements,
        values["length"] * MM,
        values["width"] * MM,
        values["thickness"] * MM,
        values["electrode_thickness"] * MM,
        ratios=_stack(values),
    )
    eps = cand.strain
    paper_ratio = capacitance.transition_area(
        eps, 1.0, cand.length, cand.transition_length, model="empirical",
        nu_w=PAPER_NU_W, nu_t=PAPER_NU_T,
    )  # fmt: skip
    with np.errstate(divide="ignore", invalid="ignore"):
        gf = np.where(eps > 0, (cand.capacitance / cand.c0 - 1) / eps, np.nan)
        gf_paper = np.where(eps > 0, (paper_ratio - 1) / eps, np.nan)
    return {
        "strain": eps,
        "laminate": cand.capacitance / PF,
        "isotropic": cand.c0 * (1 + eps) / PF,
        "empirical": cand.c0 * paper_ratio / PF,
        "nu_w": cand.nu_w,
        "nu_t": cand.nu_t,
        "nu_w_paper": np.asarray(PAPER_NU_W(eps)),
        "nu_t_paper": np.asarray(PAPER_NU_T(eps)),
        "gf": gf,
        "gf_paper": gf_paper,
        "gf_isotropic": np.where(eps > 0, 1.0, np.nan),
        "c0_pf": cand.c0 / PF,
        "c_at_max_pf": float(cand.capacitance[-1] / PF),
        "gauge_factor": cand.gauge_factor,
        "strain_error_linear": cand.strain_error_linear,
        "violations": cand.violations,
    }


def _summary(req: Requirements, p: dict[str, Any]) -> str:
    broken = "; ".join(p["violations"]) or "all requirements met"
    return (
        f"C at {100 * req.max_strain:g} %: <b>{p['c_at_max_pf']:.3f}</b> pF · "
        f"C0 {p['c0_pf']:.2f} pF · GF {p['gauge_factor']:.3f} · linear readout's strain "
        f"error {100 * p['strain_error_linear']:.2f} % FS · {broken}"
    )


def build_document(doc: Any, requirements: Requirements, live: bool = True) -> None:
    """Fill the Bokeh document ``doc``; with ``live`` the sliders recompute on the server."""
    _bokeh()
    from bokeh.layouts import column, gridplot, row
    from bokeh.models.annotations import BoxAnnotation, Span
    from bokeh.models.sources import ColumnDataSource
    from bokeh.models.widgets import Div, Slider

    req = requirements
    values = default_values()
    p = page_prediction(req, values)
    source = ColumnDataSource({k: v for k, v in p.items() if isinstance(v, np.ndarray)})
    div = Div(text=_summary(req, p), name="c_at_max", width=900)
    sliders = {
        name: Slider(title=title, start=a, end=b, step=s, value=values[name], name=name)
        for name, title, a, b, s, _ in _SLIDERS
    }
    figs = _figures(req, source)
    lo, hi = req.c0_range
    figs[0].add_layout(BoxAnnotation(bottom=lo / PF, top=hi / PF, right=0.03, fill_alpha=0.2))
    for f in figs:
        f.add_layout(BoxAnnotation(left=req.max_strain, fill_color="grey", fill_alpha=0.15))
        f.add_layout(Span(location=req.max_strain, dimension="height", line_dash="dashed"))
    if req.min_gauge_factor is not None:
        figs[3].add_layout(
            BoxAnnotation(top=req.min_gauge_factor, fill_color="red", fill_alpha=0.1)
        )

    def update(attr: str, old: Any, new: Any) -> None:
        current = {k: float(s.value) for k, s in sliders.items()}
        try:
            q = page_prediction(req, current)
        except StretchcapError as exc:
            div.text = f"cannot predict this sensor: {exc}"
            return
        source.data = {k: v for k, v in q.items() if isinstance(v, np.ndarray)}
        div.text = _summary(req, q)

    if live:
        for s in sliders.values():
            s.on_change("value", update)
    flat = _flat_front_note(req)
    doc.add_root(
        column(
            div,
            *([Div(text=f"note: {flat}", name="front_note", width=900)] if flat else []),
            row(column(*sliders.values()), gridplot([figs[:2], figs[2:]], width=380, height=280)),
        )
    )
    doc.title = "stretchcap design"


@functools.cache
def _flat_front_note(req: Requirements) -> str | None:
    """The design front's note that it spans less than 1 % in every objective, or None;
    one design search per requirements (:func:`serve` makes it before it listens, so no
    page load waits for it and a Ctrl-C is not held up by it)."""
    from stretchcap.design import FLAT_FRONT, design

    try:
        notes = design(req).notes
    except StretchcapError:
        return None
    return next((n for n in notes if FLAT_FRONT in n), None)


def _figures(req: Requirements, source: Any) -> list[Any]:
    from bokeh.plotting import figure

    c = figure(title="C(ε) [pF]", x_axis_label="strain ε [-]")
    for key, color, label in (
        ("laminate", "navy", "laminate (this stack)"),
        ("empirical", "orange", "empirical (paper's ratios)"),
        ("isotropic", "grey", "isotropic (Eq 6)"),
    ):
        c.line("strain", key, source=source, color=color, legend_label=label, line_width=2)
    c.legend.location = "top_left"
    nw = figure(title="ν_w(ε) (Hencky)", x_axis_label="strain ε [-]")
    nt = figure(title="ν_t(ε) of the dielectric", x_axis_label="strain ε [-]")
    for f, key in ((nw, "nu_w"), (nt, "nu_t")):
        f.line("strain", key, source=source, color="navy", legend_label="laminate", line_width=2)
        f.line("strain", f"{key}_paper", source=source, color="orange", legend_label="paper")
    gf = figure(title="gauge factor (ΔC/C0)/ε", x_axis_label="strain ε [-]")
    gf.line("strain", "gf", source=source, color="navy", legend_label="laminate", line_width=2)
    gf.line("strain", "gf_paper", source=source, color="orange", legend_label="empirical")
    gf.line("strain", "gf_isotropic", source=source, color="grey", legend_label="isotropic")
    return [c, nw, nt, gf]


def snapshot(path: Any, requirements: Requirements) -> None:
    """Save the page at its current (default) values as one self-contained HTML file."""
    _bokeh()
    from bokeh.document import Document
    from bokeh.embed import file_html
    from bokeh.resources import INLINE

    from stretchcap._output import write_text_atomic

    doc = Document()
    build_document(doc, requirements, live=False)
    write_text_atomic(path, file_html(doc, INLINE, "stretchcap design"))


def free_port() -> int:
    """A free TCP port on 127.0.0.1."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def serve(
    requirements: Requirements,
    port: int | None = None,
    ready: Callable[[Any], None] | None = None,
    *,
    allow_hosts: Iterable[str] = (),
    **gate: Any,
) -> int | None:
    """Serve the page on http://127.0.0.1:PORT/ until stopped (blocks).

    ``ready(server)`` is called once the server listens (the server's ``port`` and
    ``io_loop``: stop it with ``server.io_loop.add_callback(server.io_loop.stop)``). Only
    127.0.0.1, localhost and ``allow_hosts`` are answered, at most
    :data:`stretchcap.paper.PAGE_MAX_SESSIONS` sessions at once (``gate``: the keywords of
    :func:`stretchcap.report.design_serving.serve_app`). Returns the signal that stopped it, if one
    did (SIGINT or SIGTERM, in the main thread)."""
    _bokeh()
    from stretchcap.report.design_serving import serve_app

    _flat_front_note(requirements)  # the design search, before the first page load
    return serve_app(
        lambda doc: build_document(doc, requirements), port, ready, allow_hosts=allow_hosts, **gate
    )
