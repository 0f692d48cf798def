"""The virtual lab's writers: lab files in the formats the readers of :mod:`stretchcap.io` read.

An Instron Bluehill raw-data CSV (:func:`write_bluehill`, read by
:func:`stretchcap.io.read_bluehill`), plain CSVs such as the host-timestamped E4980A Cp-D
log and ``frame_times.csv`` (:func:`write_csv`), the frames as 8-bit PNGs
(:func:`write_frames`) and ``experiment.toml`` (:func:`manifest_text`, read by
:func:`stretchcap.io.read_manifest`, fields as ``docs/manifest.md`` lists them).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from stretchcap.errors import StretchcapError
from stretchcap.virtual_lab.physics import VIEWS, Design, Pull, Sample
from stretchcap.virtual_lab.render import Renderer

__all__ = [
    "write_bluehill",
    "write_csv",
    "write_frames",
    "toml_document",
    "design_table",
    "manifest_text",
]


def write_bluehill(path: Path, sample: Sample, pull: Pull, log: Mapping[str, np.ndarray]) -> None:
    """Instron Bluehill raw-data CSV in the English layout of the pymechtest fixtures (CRLF)."""
    g = sample.geometry

    def q(v: float) -> str:
        return f'"{v:.5f}"'

    meta = [
        "Specimen number (included),1",
        f'Specimen ID,"{sample.id}"',
        f"Length,{q(round(g.stretchable_length * 1e3, 1))},mm",
        f"Width,{q(sample.design_spec.width * 1e3)},mm",
        f"Thickness,{q((sample.design_spec.thickness + 2 * g.electrode_thickness) * 1e3)},mm",
        f"Rate 1,{q(pull.speed * 1e3)},mm/s",
        f"Maximum Load,{q(float(np.max(log['load'])))},N",
        "",
        "Time,Extension,Load",
        "(s),(mm),(N)",
    ]
    rows = np.column_stack([log["time"], log["extension"] * 1e3, log["load"]])
    body = "\r\n".join(",".join(f'"{v:.5f}"' for v in row) for row in rows)
    path.write_bytes(("\r\n".join(meta) + "\r\n" + body + "\r\n").encode("ascii"))


def write_csv(
    path: Path, columns: Mapping[str, Sequence[Any] | np.ndarray], formats: Mapping[str, str]
) -> None:
    """A plain comma-separated file, one format per column, LF line ends."""
    names = list(columns)
    lines = [",".join(names)]
    for row in zip(*(columns[n] for n in names), strict=True):
        lines.append(
            ",".join(_fmt(v, formats.get(n, ".10g")) for n, v in zip(names, row, strict=True))
        )
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


def _fmt(v: Any, spec: str) -> str:
    if isinstance(v, str):
        return v
    return "" if not np.isfinite(v) else format(v, spec)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(round(v, 10))
    return json.dumps(str(v))


def toml_document(
    tables: Sequence[tuple[str, Mapping[str, Any]]], header: Mapping[str, Any]
) -> str:
    """A TOML document of top-level keys and (array-of-)tables of scalars; ``[[x]]`` names repeat."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in header.items()]
    for name, table in tables:
        lines += ["", name] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def write_frames(
    sample: Sample, folder: Path, states: Mapping[str, np.ndarray], rng: np.random.Generator
) -> tuple[list[str], np.ndarray]:
    """Render and write a sample's frames as ``frame_NNNN.png`` into the new ``folder``.

    Parameters
    ----------
    sample : Sample
    folder : pathlib.Path
        Folder to create.
    states : mapping of str to ndarray
        The true state at each frame's time, as :func:`~.physics.true_state` returns it [SI].
    rng : numpy.random.Generator
        The sample's generator (texture and noise).

    Returns
    -------
    (list of str, ndarray)
        The frames' file names and what each images: the width, or the mean local
        dielectric thickness along the centre column [m].
    """
    renderer = Renderer(sample, rng)
    if sample.view == "thickness":
        return write_rendered(folder, states, renderer.render, renderer.mean_thickness)
    return write_rendered(folder, states, renderer.render, lambda state: state["width"])


def write_rendered(
    folder: Path,
    states: Mapping[str, np.ndarray],
    render: Callable[[dict[str, float]], np.ndarray],
    imaged: Callable[[dict[str, float]], float],
) -> tuple[list[str], np.ndarray]:
    """Write ``render(state)`` of each frame's state as ``frame_NNNN.png`` into the new
    ``folder``; return the names and ``imaged(state)`` of each (what the frame shows)."""
    folder.mkdir()
    names, shown = [], []
    for i in range(states["gauge_strain"].size):
        state = {k: float(v[i]) for k, v in states.items()}
        name = f"frame_{i:04d}.png"
        if not cv2.imwrite(str(folder / name), render(state)):
            raise StretchcapError(f"could not write frame {folder / name}")
        names.append(name)
        shown.append(imaged(state))
    return names, np.asarray(shown)


def design_table(design: Design, eps_r: float) -> dict[str, Any]:
    """A design as ``experiment.toml`` states it (field units)."""
    g = design.geometry(eps_r)
    return {
        "length_mm": g.length * 1e3,
        "width_mm": g.width * 1e3,
        "thickness_mm": g.thickness * 1e3,
        "electrode_thickness_mm": g.electrode_thickness * 1e3,
        "eps_r": eps_r,
        "tab_length_mm": g.tab_length * 1e3,
        "transition_length_mm": g.transition_length * 1e3,
        "measure_poisson": design.measure_poisson,
    }


def manifest_text(
    plan: Sequence[Sample],
    entries: Sequence[dict],
    seed: int,
    frame_scale: float,
    physics: tuple[str, str] | None = None,
) -> str:
    """``experiment.toml`` of a campaign: camera, designs, and one ``[[samples]]`` per entry;
    ``physics``, the FE lab's (stack name, in words), is named in the campaign's name and
    described in a comment."""
    tables: list[tuple[str, Mapping[str, Any]]] = [
        ("[camera]", {"px_per_mm": VIEWS["width"]["px_per_mm"] * frame_scale})
    ]
    for name in dict.fromkeys(s.design for s in plan):
        first = next(s for s in plan if s.design == name)
        spec, eps_r = first.design_spec, first.geometry.eps_r
        tables.append((f"[designs.{name}]", design_table(spec, eps_r)))
    tables += [("[[samples]]", e) for e in entries]
    if physics is None:
        header = {"schema_version": 1, "name": f"stretchcap virtual campaign (seed {seed})"}
        return toml_document(tables, header)
    stack, text = physics
    name = f"stretchcap physical-lab campaign (seed {seed}, physics fe, stack {stack})"
    comment = f"# physics: fe (the solved sensor); stack {stack}: {text}\n"
    return comment + toml_document(tables, {"schema_version": 1, "name": name})
