"""``stretchcap design``: requirements in, the Pareto front of sensor dimensions out."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from stretchcap.cli._common import FORMAT, cli, emit
from stretchcap.errors import StretchcapError

MM, PF = 1e-3, 1e-12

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


def _range(text: str, name: str, scale: float) -> tuple[float, float]:
    parts = text.split(":")
    try:
        values = [float(p) * scale for p in parts]
    except ValueError:
        raise StretchcapError(f"{name} {text!r}: expected LOW:HIGH (or one number)") from None
    if len(values) == 1:
        values = values * 2
    if len(values) != 2 or not values[0] <= values[1]:
        raise StretchcapError(f"{name} {text!r}: expected LOW:HIGH with LOW <= HIGH")
    return values[0], values[1]


def _list(text: str, name: str) -> tuple[float, ...]:
    try:
        values = tuple(float(p) * MM for p in text.split(",") if p.strip())
    except ValueError:
        raise StretchcapError(f"{name} {text!r}: expected comma-separated numbers [mm]") from None
    if not values:
        raise StretchcapError(f"{name} {text!r}: no value given")
    return values


def _stack_toml(stack: Any) -> str:
    """STACK.toml text (DESIGN.md) of ``stack``: keys and units from the materials registry."""
    from stretchcap.materials import MATERIALS

    lines = []
    for layer in stack.layers:
        spec = MATERIALS[layer.material.name]
        lines += ["[[layer]]", f"name = {json.dumps(layer.name)}"]
        lines.append(f"thickness_mm = {layer.thickness / MM!r}")
        lines.append(f"material = {json.dumps(layer.material.name)}")
        for key, value in layer.material.parameters.items():
            declared = spec.parameter(key)
            if declared is None:
                raise StretchcapError(f"layer {layer.name!r}: parameter {key!r} has no file key")
            if isinstance(value, tuple):
                converted = [declared.to_file(v) for v in value]
                text = repr(converted[0]) if len(converted) == 1 else repr(converted)
            else:
                text = repr(declared.to_file(value))
            lines.append(f"{declared.key} = {text}")
        if layer.dielectric:
            lines.append("dielectric = true")
        lines.append("")
    return "\n".join(lines)


def _prediction(cand: Any, requirements: dict[str, Any], laminate: bool) -> dict[str, Any]:
    """The candidate's prediction as the manifest's ``prediction`` table (field units)."""
    out: dict[str, Any] = {
        "c0_pf": cand.c0 / PF,
        "gauge_factor": cand.gauge_factor,
        "sensitivity_strain": requirements["sensitivity_strain"],
        "strain_error_linear": cand.strain_error_linear,
        "ratios": "laminate" if laminate else "paper",
        "source": "stretchcap design",
        "strain": [round(float(e), 6) for e in cand.strain],
        "capacitance_pf": [round(float(c) / PF, 6) for c in cand.capacitance],
    }
    if laminate:
        out["stack"] = "STACK.toml"
    return out


def _design_block(
    name: str, cand: Any, requirements: dict[str, Any], laminate: bool, root: Path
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
        "prediction": _prediction(cand, requirements, laminate),
    }
    header = [
        " designed by stretchcap design; the prediction below is not a measurement:",
        " add it to an experiment with `stretchcap design ... --into experiment.toml`",
    ]
    return design_block(name, table, header, root)


def _write_out(out: str, name: str, cand: Any, stack: Any, result: Any) -> Path:
    from stretchcap._output import jsonable, write_text_atomic
    from stretchcap.laminate import standard_stack

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    base = stack if stack is not None else standard_stack()
    picked = _restack(base, cand.thickness, cand.electrode_thickness)
    reqs = result.requirements.to_dict()
    write_text_atomic(folder / "STACK.toml", _stack_toml(picked))
    laminate = stack is not None
    block = _design_block(name, cand, reqs, laminate, folder)
    write_text_atomic(folder / "design.toml", block)
    record = {"requirements": reqs, "design": name, **cand.to_dict()}
    record.update(ratios="laminate" if laminate else "paper", source="stretchcap design")
    if laminate:
        record["stack"] = "STACK.toml"
    write_text_atomic(folder / "design.json", json.dumps(jsonable(record), indent=1))
    return folder / "design.toml"


def _restack(stack: Any, thickness: float, electrode: float) -> Any:
    from stretchcap.laminate import Layer, Stack

    return Stack(
        tuple(
            Layer(
                layer.name,
                thickness if layer.dielectric else electrode,
                layer.material,
                layer.dielectric,
            )  # fmt: skip
            for layer in stack.layers
        )
    )


def _emit_candidates(cands: Any, fmt: str, reqs: dict[str, Any], extra: dict[str, Any]) -> None:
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
    if any(r["violations"] for r in rows):
        columns["violations"] = ["; ".join(r["violations"]) for r in rows]
    emit(columns, fmt, {"title": extra.get("title")} if fmt == "table" else None)


def _page(req: Any, serve: bool, port: int | None, snapshot: str | None) -> None:
    from stretchcap.design import page

    if snapshot:
        page.snapshot(snapshot, req)
        click.echo(f"wrote {snapshot}", err=True)
    if serve:

        def ready(server: Any) -> None:
            click.echo(f"serving http://127.0.0.1:{server.port}/ (Ctrl-C stops)", err=True)

        try:
            page.serve(req, port, ready)
        except KeyboardInterrupt:
            pass


@cli.command("design")
@click.option("--c0-pf", "c0", help="Allowed C0 [pF], LOW:HIGH.")
@click.option("--max-strain", type=float, default=1.5, show_default=True, help="Full scale [-].")
@click.option("--length-mm", "length", default="20:120", show_default=True, help="LOW:HIGH.")
@click.option("--width-mm", "width", default="3:15", show_default=True, help="LOW:HIGH.")
@click.option("--thickness-mm", "thickness", default="0.36,0.6,1.1", show_default=True)
@click.option("--electrode-thickness-mm", "electrode", default="0.2", show_default=True)
@click.option("--min-sensitivity-pf", "min_s", type=float, help="ΔC per unit strain [pF].")
@click.option("--min-gauge-factor", "min_gf", type=float)
@click.option("--max-linearity-error", "max_lin", type=float, help="Fraction of full scale.")
@click.option("--eps-r", type=float, help="Default: the paper's standard sensor at 50 pF.")
@click.option("--no-fringe", is_flag=True, help="Leave out Palmer's fringe factor.")
@click.option("--stack", "stack_file", type=click.Path(dir_okay=False), help="STACK.toml.")
@click.option("--pick", type=int, default=1, show_default=True, help="Candidate to write.")
@click.option("--name", default="designed", show_default=True, help="Design name for --out.")
@click.option("--out", type=click.Path(file_okay=False), help="Write design.toml, STACK.toml.")
@click.option(
    "--into",
    type=click.Path(dir_okay=False, exists=True),
    help="Add the picked design (with its prediction) to this experiment.toml (needs --out).",
)
@click.option("--limit", type=int, default=20, show_default=True, help="Rows shown (0: all).")
@click.option("--serve", is_flag=True, help="Serve the interactive page on 127.0.0.1.")
@click.option("--port", type=int, help="Port for --serve (default: a free one).")
@click.option("--snapshot", type=click.Path(dir_okay=False), help="Save the page as HTML.")
@FORMAT
def design_cmd(c0, max_strain, length, width, thickness, electrode, min_s, min_gf, max_lin,
               eps_r, no_fringe, stack_file, pick, name, out, into, limit, serve, port,
               snapshot, fmt) -> None:  # fmt: skip
    """Sensor dimensions from requirements: the Pareto front (area, ΔC per strain, linearity)."""
    from stretchcap.design import InfeasibleDesign, Requirements, design
    from stretchcap.laminate import Stack

    if c0 is None and (serve or snapshot):
        c0 = "40:60"  # the page draws the requirements; these are only its default band
    if c0 is None:
        raise StretchcapError("--c0-pf LOW:HIGH is required")
    req = Requirements(
        c0_range=_range(c0, "--c0-pf", PF),
        max_strain=max_strain,
        length_range=_range(length, "--length-mm", MM),
        width_range=_range(width, "--width-mm", MM),
        thicknesses=_list(thickness, "--thickness-mm"),
        electrode_thicknesses=_list(electrode, "--electrode-thickness-mm"),
        min_sensitivity=None if min_s is None else min_s * PF,
        min_gauge_factor=min_gf,
        max_linearity_error=max_lin,
        eps_r=eps_r,
        fringe=not no_fringe,
    )
    if serve or snapshot:
        _page(req, serve, port, snapshot)
        return
    stack = Stack.from_toml(stack_file) if stack_file else None
    source = "laminate" if stack is not None else "empirical (the paper's ratios)"
    reqs = {**req.to_dict(), "ratios": source}
    try:
        result = design(req, stack)
    except InfeasibleDesign as exc:
        _emit_candidates(exc.nearest, fmt, reqs, {"feasible": False, "title": "nearest"})
        raise
    cands = result.candidates
    if not 1 <= pick <= len(cands):
        raise StretchcapError(f"--pick {pick}: the front has {len(cands)} candidates")
    shown = cands if limit <= 0 or fmt != "table" else cands[:limit]
    title = (
        f"Pareto front: {len(cands)} of {result.n_feasible} feasible "
        f"({result.n_geometries} geometries; ratios: {source})"
    )
    extra = {"n_geometries": result.n_geometries, "n_feasible": result.n_feasible}
    _emit_candidates(shown, fmt, reqs, {**extra, "title": title})
    if into and not out:
        raise StretchcapError("--into needs --out (the folder of design.toml and STACK.toml)")
    if out:
        block = _write_out(out, name, cands[pick - 1], stack, result)
        if into:
            from stretchcap.io.manifest_writer import add_designs

            add_designs(into, block, [name])
            click.echo(f"added design {name!r} to {into}", err=True)
