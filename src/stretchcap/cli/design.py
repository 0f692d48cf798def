"""``stretchcap design``: requirements in, the Pareto front of sensor dimensions out."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from stretchcap import paper
from stretchcap.cli._common import EPS_R, FORMAT, cli, emit, positive, within
from stretchcap.errors import StretchcapError

MM, PF = 1e-3, 1e-12
DEFAULT_THICKNESS_MM = "0.36,0.6,1.1"  # the paper's three dielectric thicknesses
DEFAULT_ELECTRODE_MM = "0.2"  # the paper's electrodes

_COLUMNS = (
    "length_mm",
    "width_mm",
    "thickness_mm",
    "electrode_thickness_mm",
    "active_area_mm2",
    "c0_pf",
    "gauge_factor",
    "sensitivity_pf",
    "strain_error_linear",
)
_HEADERS = {  # the table's labels, short enough for 80 columns (CSV and JSON keep the keys)
    "length_mm": "L\nmm",
    "width_mm": "W\nmm",
    "thickness_mm": "t\nmm",
    "electrode_thickness_mm": "t_el\nmm",
    "active_area_mm2": "area\nmm²",
    "c0_pf": "C0\npF",
    "gauge_factor": "GF",
    "sensitivity_pf": "ΔC/ε\npF",
    "strain_error_linear": "ε error\nlinear",
}


def _range(text: str, name: str, scale: float, high: float, unit: str) -> tuple[float, float]:
    """``LOW:HIGH`` (or one number) in the option's unit, each in (0, ``high``], scaled to SI;
    a refusal shows the value as the user wrote it."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise StretchcapError(f"{name} {text!r}: expected LOW:HIGH (or one number)") from None
    if len(values) == 1:
        values = values * 2
    if len(values) != 2 or not values[0] <= values[1]:
        raise StretchcapError(f"{name} {text!r}: expected LOW:HIGH with LOW <= HIGH")
    low = 0.0 if unit == "pF" else None  # C0 may start at 0; a length may not
    if not all((v >= 0 if low is not None else v > 0) and v <= high for v in values):
        bounds = f"[0, {high:g}]" if low is not None else f"(0, {high:g}]"
        raise StretchcapError(f"{name} {text}: expected values in {bounds} {unit}")
    return values[0] * scale, values[1] * scale


def _list(text: str, name: str) -> tuple[float, ...]:
    """Comma-separated thicknesses [mm], each in (0, MAX_OPTION_LENGTH_MM]; an empty entry
    (``0.5,,1``) is refused, not dropped."""
    parts = text.split(",")
    values = []
    for i, part in enumerate(parts, 1):
        if not part.strip():
            raise StretchcapError(f"{name} {text}: entry {i} of {len(parts)} is empty")
        try:
            value = float(part)
        except ValueError:
            raise StretchcapError(
                f"{name} {text}: entry {i} {part.strip()!r} is not a number [mm]"
            ) from None
        if not 0 < value <= paper.MAX_OPTION_LENGTH_MM:
            raise StretchcapError(
                f"{name} {text}: entry {i} {part.strip()} mm: expected a value in "
                f"(0, {paper.MAX_OPTION_LENGTH_MM:g}] mm"
            )
        values.append(value * MM)
    return tuple(values)


def _prediction(cand: Any, requirements: dict[str, Any], ratios: str) -> dict[str, Any]:
    """The candidate's prediction as the manifest's ``prediction`` table (field units);
    ``ratios`` is ``laminate``, ``measured`` or ``paper``."""
    laminate = ratios == "laminate"
    out: dict[str, Any] = {
        "c0_pf": cand.c0 / PF,
        "gauge_factor": cand.gauge_factor,
        "sensitivity_strain": requirements["sensitivity_strain"],
        "strain_error_linear": cand.strain_error_linear,
        "ratios": ratios,
        "source": "stretchcap design",
        "strain": [round(float(e), 6) for e in cand.strain],
        "capacitance_pf": [round(float(c) / PF, 6) for c in cand.capacitance],
    }
    if laminate:
        out["stack"] = "STACK.toml"
    return out


def _design_block(
    name: str, cand: Any, requirements: dict[str, Any], ratios: str, root: Path
) -> str:
    """A ``[designs.NAME]`` table for ``experiment.toml`` with its ``prediction`` table."""
    from stretchcap.io.manifest_writer import design_block

    table = {
        "length_mm": round(cand.length / MM, 6),
        "width_mm": round(cand.width / MM, 6),
        "thickness_mm": round(cand.thickness / MM, 6),
        "electrode_thickness_mm": round(cand.electrode_thickness / MM, 6),
        "eps_r": cand.eps_r,
        "tab_length_mm": round(cand.tab_length / MM, 6),
        "transition_length_mm": round(cand.transition_length / MM, 6),
        "measure_poisson": True,
        "prediction": _prediction(cand, requirements, ratios),
    }
    header = [
        " designed by stretchcap design; the prediction below is not a measurement:",
        " add it to an experiment with `stretchcap design ... --into experiment.toml`",
    ]
    return design_block(name, table, header, root)


def _write_out(out: str, name: str, cand: Any, source: Any, result: Any) -> Path:
    """design.toml, design.json and (except from measured ratios) STACK.toml in ``out``.

    Every text is made (and checked) before the folder is created or a file written, so a
    refused name or design leaves nothing behind."""
    from stretchcap._output import jsonable, write_text_atomic
    from stretchcap.design import MeasuredRatios
    from stretchcap.io._common import check_name
    from stretchcap.laminate import Stack, standard_stack

    check_name(name, "--name")
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise StretchcapError(f"--out {out}: exists and is not a folder")
    measured = isinstance(source, MeasuredRatios)
    ratios = "measured" if measured else "laminate" if isinstance(source, Stack) else "paper"
    reqs = result.requirements.to_dict()
    texts: dict[str, str] = {}
    if not measured:  # measured ratios have no stack: the design they came from stands for it
        base = source if isinstance(source, Stack) else standard_stack()
        picked = _restack(base, cand.thickness, cand.electrode_thickness)
        texts["STACK.toml"] = picked.to_toml()
    texts["design.toml"] = _design_block(name, cand, reqs, ratios, folder)
    record = {"requirements": reqs, "design": name, **cand.to_dict()}
    record.update(ratios=ratios, source="stretchcap design", notes=list(result.notes))
    if ratios == "laminate":
        record["stack"] = "STACK.toml"
    if measured:
        record["ratios_design"] = source.design
    texts["design.json"] = json.dumps(jsonable(record), indent=1)
    folder.mkdir(parents=True, exist_ok=True)
    for file, text in texts.items():
        write_text_atomic(folder / file, text)
    return folder / "design.toml"


def _restack(stack: Any, thickness: float, electrode: float) -> Any:
    """``stack`` with the candidate's dielectric and electrode thicknesses [m]; every other
    field of each layer (material, sheet resistance, ε_r, tan δ) kept as given."""
    import dataclasses

    from stretchcap.laminate import Stack

    return Stack(
        tuple(
            dataclasses.replace(layer, thickness=thickness if layer.dielectric else electrode)
            for layer in stack.layers
        )
    )


_BANDED = ("c0_pf", "gauge_factor", "sensitivity_pf", "strain_error_linear")


def _band_columns(rows: list[dict[str, Any]], columns: dict[str, Any], fmt: str) -> None:
    """The bands of ``rows`` into ``columns``: ``value`` over ``lower–upper`` in a table, two more
    columns in CSV."""
    for key in _BANDED:
        if not any(f"{key}_lower" in r for r in rows):
            continue
        low = [r.get(f"{key}_lower", float("nan")) for r in rows]
        high = [r.get(f"{key}_upper", float("nan")) for r in rows]
        if fmt == "csv":
            columns[f"{key}_lower"], columns[f"{key}_upper"] = low, high
        else:
            columns[key] = [
                f"{r[key]:.3g}\n{lo:.3g}–{hi:.3g}"
                for r, lo, hi in zip(rows, low, high, strict=True)
            ]


def _emit_candidates(cands: Any, fmt: str, reqs: dict[str, Any], extra: dict[str, Any]) -> None:
    for note in extra.get("notes", ()):
        click.echo(f"stretchcap: note: {note}", err=True)
    if fmt == "json":
        click.echo(
            json.dumps(
                {
                    "requirements": reqs,
                    **{k: v for k, v in extra.items() if k != "title"},
                    "candidates": [c.to_dict() for c in cands],
                },
                allow_nan=False,
            )
        )
        return
    rows = [c.to_dict() for c in cands]
    columns: dict[str, Any] = {"rank": list(range(1, len(rows) + 1))}
    columns.update({k: [r[k] for r in rows] for k in _COLUMNS})
    _band_columns(rows, columns, fmt)
    if any(r["violations"] for r in rows):
        columns["violations"] = ["; ".join(r["violations"]) for r in rows]
    emit(columns, fmt, {"title": extra.get("title")} if fmt == "table" else None, _HEADERS)


def _page(
    req: Any, serve: bool, port: int | None, snapshot: str | None, hosts: tuple[str, ...]
) -> None:
    from stretchcap.cli._signals import Interrupted
    from stretchcap.report import design_page as page
    from stretchcap.report.design_serving import check_host

    hosts = tuple(check_host(h) for h in hosts)  # before the page is made: exit 2 at once

    if snapshot:
        page.snapshot(snapshot, req)
        click.echo(f"wrote {snapshot}", err=True)
    if serve:

        def ready(server: Any) -> None:
            click.echo(f"serving http://127.0.0.1:{server.port}/ (Ctrl-C stops)", err=True)

        stopped = page.serve(req, port, ready, allow_hosts=hosts)
        if stopped is not None:
            raise Interrupted(stopped)  # exit 130 or 143, as every command


def _ratio_source(stack_file: Any, ratios_file: Any, design: Any, page: bool) -> tuple[Any, str]:
    """The ratios the search uses (a Stack, MeasuredRatios or None) and their description."""
    if stack_file and ratios_file:
        raise StretchcapError("--stack and --ratios: give one source of the ratios")
    if design is not None and ratios_file is None:
        raise StretchcapError("--ratios-design needs --ratios RESULTS.json")
    if page and ratios_file:
        raise StretchcapError("--ratios: the page (--serve, --snapshot) uses the laminate model")
    if stack_file:
        from stretchcap.laminate import Stack

        return Stack.from_toml(stack_file), "laminate"
    if ratios_file:
        from stretchcap.io.results_file import read_measured_ratios

        m = read_measured_ratios(ratios_file, design)
        return m, f"measured (design {m.design!r} of {Path(ratios_file).name})"
    return None, "empirical (the paper's ratios)"


@cli.command("design")
@click.option("--c0-pf", "c0", help="Allowed C0 [pF], LOW:HIGH.")
@click.option(
    "--max-strain",
    type=positive(paper.MAX_PLAUSIBLE_STRAIN),
    default=1.5,
    show_default=True,
    help="Full scale [-].",
)
@click.option("--length-mm", "length", default="20:120", show_default=True, help="LOW:HIGH.")
@click.option("--width-mm", "width", default="3:15", show_default=True, help="LOW:HIGH.")
@click.option(
    "--thickness-mm",
    "thickness",
    help=f"Dielectric thicknesses [mm], A,B,... (default {DEFAULT_THICKNESS_MM}; with "
    "--ratios the measured design's, the only one its ratios hold for).",
)
@click.option(
    "--electrode-thickness-mm",
    "electrode",
    help=f"Electrode thicknesses [mm] (default {DEFAULT_ELECTRODE_MM}; with --ratios the "
    "measured design's).",
)
@click.option(
    "--min-sensitivity-pf",
    "min_s",
    type=within(0.0, paper.MAX_OPTION_CAPACITANCE_PF),
    help="ΔC per unit strain [pF].",
)
@click.option("--min-gauge-factor", "min_gf", type=within(0.0, 1e3))
@click.option(
    "--max-linearity-error", "max_lin", type=positive(10.0), help="Fraction of full scale."
)
@click.option("--eps-r", type=EPS_R, help="Default: the paper's standard sensor at 50 pF.")
@click.option("--no-fringe", is_flag=True, help="Leave out Palmer's fringe factor.")
@click.option("--stack", "stack_file", type=click.Path(dir_okay=False), help="STACK.toml.")
@click.option(
    "--ratios",
    "ratios_file",
    type=click.Path(exists=True),
    help="Measured ratios: an analysis' results.json (or its folder); bands from its draws.",
)
@click.option("--ratios-design", help="The design of --ratios (needed when it holds several).")
@click.option(
    "--pick",
    type=click.IntRange(1, 10**6),
    default=1,
    show_default=True,
    help="Candidate to write.",
)
@click.option("--name", default="designed", show_default=True, help="Design name for --out.")
@click.option("--out", type=click.Path(file_okay=False), help="Write design.toml, STACK.toml.")
@click.option(
    "--into",
    type=click.Path(dir_okay=False, exists=True),
    help="Add the picked design (with its prediction) to this experiment.toml (needs --out).",
)
@click.option(
    "--limit",
    type=click.IntRange(0, 10**6),
    default=20,
    show_default=True,
    help="Rows shown (0: all).",
)
@click.option("--serve", is_flag=True, help="Serve the interactive page on 127.0.0.1.")
@click.option(
    "--port", type=click.IntRange(1, 65535), help="Port for --serve (default: a free one)."
)
@click.option(
    "--allow-host",
    "allow_hosts",
    multiple=True,
    metavar="H",
    help="A Host name --serve also answers (repeatable; 127.0.0.1 and localhost always).",
)
@click.option("--snapshot", type=click.Path(dir_okay=False), help="Save the page as HTML.")
@FORMAT
def design_cmd(c0, max_strain, length, width, thickness, electrode, min_s, min_gf, max_lin,
               eps_r, no_fringe, stack_file, ratios_file, ratios_design, pick, name, out, into,
               limit, serve, port, allow_hosts, snapshot, fmt) -> None:  # fmt: skip
    """Sensor dimensions from requirements: the Pareto front (area, ΔC per strain, linearity)."""
    from stretchcap.design import InfeasibleDesign, Requirements, design

    if c0 is None and (serve or snapshot):
        c0 = "40:60"  # the page draws the requirements; these are only its default band
    if c0 is None:
        raise StretchcapError("--c0-pf LOW:HIGH is required")
    source, source_text = _ratio_source(stack_file, ratios_file, ratios_design, serve or snapshot)
    if ratios_file is not None:
        thickness = thickness or f"{source.thickness / MM:g}"
        electrode = electrode or f"{source.electrode_thickness / MM:g}"
    req = Requirements(
        c0_range=_range(c0, "--c0-pf", PF, paper.MAX_OPTION_CAPACITANCE_PF, "pF"),
        max_strain=max_strain,
        length_range=_range(length, "--length-mm", MM, paper.MAX_OPTION_LENGTH_MM, "mm"),
        width_range=_range(width, "--width-mm", MM, paper.MAX_OPTION_LENGTH_MM, "mm"),
        thicknesses=_list(thickness or DEFAULT_THICKNESS_MM, "--thickness-mm"),
        electrode_thicknesses=_list(electrode or DEFAULT_ELECTRODE_MM, "--electrode-thickness-mm"),
        min_sensitivity=None if min_s is None else min_s * PF,
        min_gauge_factor=min_gf,
        max_linearity_error=max_lin,
        eps_r=eps_r,
        fringe=not no_fringe,
    )
    if into and not out:
        raise StretchcapError("--into needs --out (the folder of design.toml and STACK.toml)")
    if out:
        from stretchcap.io._common import check_name

        check_name(name, "--name")  # before the search: a refused name costs nothing
    if serve or snapshot:
        _page(req, serve, port, snapshot, allow_hosts)
        return
    reqs = {**req.to_dict(), "ratios": source_text}
    try:
        result = design(req, source)
    except InfeasibleDesign as exc:
        extra = {"feasible": False, "title": "nearest", "notes": list(exc.notes)}
        _emit_candidates(exc.nearest, fmt, {**reqs, "eps_r": exc.nearest[0].eps_r}, extra)
        raise
    reqs["eps_r"] = result.requirements.permittivity
    cands = result.candidates
    if not 1 <= pick <= len(cands):
        raise StretchcapError(f"--pick {pick}: the front has {len(cands)} candidates")
    shown = cands if limit <= 0 or fmt != "table" else cands[:limit]
    title = (
        f"Pareto front: {len(cands)} of {result.n_feasible} feasible "
        f"({result.n_geometries} geometries; ratios: {source_text})"
    )
    extra = {
        "n_geometries": result.n_geometries,
        "n_feasible": result.n_feasible,
        "notes": list(result.notes),
    }
    _emit_candidates(shown, fmt, reqs, {**extra, "title": title})
    if out:
        block = _write_out(out, name, cands[pick - 1], source, result)
        if into:
            from stretchcap.io.manifest_writer import add_designs

            add_designs(into, block, [name])
            click.echo(f"added design {name!r} to {into}", err=True)
