"""The opt-in free-edge correction of the measured ν_t (``analyze --free-edge-correction``).

A side camera sees the dielectric's thickness at the free face, whose Hencky ν_t lies above
the width average that sets the capacitance (docs/physical-truth.md, "Free-edge against
mean ν"). Given a design's layer stack (a STACK.toml: layers and materials), the section of
the design's width and dielectric thickness is solved by finite elements over the measured
strain range (:func:`stretchcap.fem.free_edge_nu_t`, three meshes, the finest
:data:`stretchcap.fem.FREE_EDGE_MESH` unless ``--free-edge-mesh`` gives another) and its
Δν_t = ν_t,mean − ν_t,face is added to every side-view frame's ν_t (Hencky; the Cauchy ν_t
follows from the corrected thickness) before the design's ratio fit, Eq
:eq:`free-edge-corrected` with the design's gauge strain per nominal strain.

:func:`free_edge_plan` checks the request against the manifest before any sample is read
(the ``fem`` extra, the design names, a stack for every design that measures ν_t, each
STACK.toml readable); :func:`apply_free_edge` corrects copies of the samples (the cached
originals are left as they are) and returns what it applied, per design, which
``results.json`` holds as ``designs.NAME.free_edge_correction``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap.errors import StretchcapError
from stretchcap.io.manifest import Campaign, Design
from stretchcap.laminate import Stack
from stretchcap.pipeline.results import AnalysisSettings, SampleResult
from stretchcap.poisson import cauchy

__all__ = ["ALL_DESIGNS", "FreeEdgePlan", "free_edge_plan", "apply_free_edge"]

ALL_DESIGNS = "*"
"""The key of a stack given for every design (``--free-edge-correction STACK.toml``)."""

_REPORT_STRAINS = (0.5, 1.0, 1.5)  # the correction's values listed in results.json (ours)


@dataclass(frozen=True)
class FreeEdgePlan:
    """The stack of each design to correct (its dielectric the design's thickness), the
    file it came from, and the finest mesh of the solves (None:
    :data:`stretchcap.fem.FREE_EDGE_MESH`)."""

    stacks: Mapping[str, Stack]
    sources: Mapping[str, str]
    mesh: Mapping[str, int] | None = None


def _fem_available() -> None:
    try:
        import felupe  # noqa: F401
    except ImportError:
        raise StretchcapError(
            "--free-edge-correction needs the fem extra (felupe not installed): "
            "pip install 'stretchcap[fem]'"
        ) from None


def free_edge_plan(
    campaign: Campaign,
    spec: Mapping[str, str | os.PathLike | Stack] | None,
    mesh: Mapping[str, int] | None = None,
) -> FreeEdgePlan | None:
    """The checked request, or None when none was made.

    Parameters
    ----------
    campaign : Campaign
        The manifest read.
    spec : mapping, optional
        Design name (or :data:`ALL_DESIGNS`) → its STACK.toml (or a :class:`Stack`); a
        design's own entry wins over the one for all.
    mesh : mapping, optional
        The finest mesh of the solves, ``n_width`` and ``n_layer`` (``--free-edge-mesh``;
        None: :data:`stretchcap.fem.FREE_EDGE_MESH`), checked by
        :func:`stretchcap.fem.free_edge.free_edge_meshes`.

    Raises
    ------
    StretchcapError
        A mesh without a correction or one that cannot be halved twice, a design name the
        manifest does not have, a STACK.toml that cannot be read (every one given is read),
        a design with side-view samples and no stack, or, with a correction to make, the
        ``fem`` extra missing.
    """
    if mesh is not None:
        from stretchcap.fem.free_edge import free_edge_meshes

        label = "--free-edge-mesh " + ",".join(str(mesh.get(k)) for k in ("n_width", "n_layer"))
        if not spec:
            raise StretchcapError(f"{label}: needs --free-edge-correction")
        free_edge_meshes(mesh, label)
        mesh = dict(mesh)
    if not spec:
        return None
    unknown = sorted(set(spec) - set(campaign.designs) - {ALL_DESIGNS})
    if unknown:
        raise StretchcapError(
            f"--free-edge-correction: no design {unknown[0]!r} in the manifest "
            f"(designs: {', '.join(campaign.designs)})"
        )
    # every file given is read, also one for a design that needs none: a bad file is refused
    read = {key: given if isinstance(given, Stack) else Stack.from_toml(given)
            for key, given in spec.items()}  # fmt: skip
    stacks: dict[str, Stack] = {}
    sources: dict[str, str] = {}
    for name, design in campaign.designs.items():
        side = any(s.view == "thickness" for s in campaign.samples_of(name))
        if not (design.measure_poisson and side):
            continue
        key = name if name in spec else ALL_DESIGNS
        if key not in spec:
            raise StretchcapError(
                f"--free-edge-correction: design {name!r} measures nu_t but has no stack "
                f"(give {name}=STACK.toml, or STACK.toml for every design)"
            )
        given = spec[key]
        stacks[name] = read[key].with_dielectric_thickness(design.thickness)
        sources[name] = "(a Stack)" if isinstance(given, Stack) else str(Path(given))
    if stacks:
        _fem_available()  # after the input's own checks: those need no extra
    return FreeEdgePlan(stacks, sources, mesh)


def gauge_per_nominal(design: Design, transition_factor: float) -> float:
    """The gauge's strain per nominal strain, (L + 2L_t)/(L + 2kL_t) [-]."""
    length, lt = design.length, design.transition_length
    return (length + 2 * lt) / (length + 2 * transition_factor * lt)


def _corrected_frames(r: SampleResult, correction: Any, g: float) -> SampleResult:
    """A copy of a side-view sample with its frames' ν_t corrected (Hencky, then Cauchy
    from the corrected thickness)."""
    assert r.frames is not None
    frames = r.frames.copy()
    strain = frames["strain"].to_numpy(float)
    nu = frames["nu_hencky"].to_numpy(float)
    ok = np.isfinite(nu) & (strain > 0)
    nu_h = np.full(nu.shape, np.nan)
    nu_h[ok] = correction.corrected(nu[ok], strain[ok], g)
    nu_c = np.full(nu.shape, np.nan)
    nu_c[ok] = cauchy(strain[ok], np.expm1(-nu_h[ok] * np.log1p(strain[ok])))
    frames["nu_hencky"], frames["nu_cauchy"] = nu_h, nu_c
    return replace(r, frames=frames, notes=list(r.notes), suspect=list(r.suspect))


def _record(
    correction: Any, plan: FreeEdgePlan, name: str, stack: Stack, g: float, top: float
) -> dict[str, Any]:
    """``designs.NAME.free_edge_correction`` of results.json (fractions, mm)."""
    at = {f"{e:g}": float(correction.corrected(0.0, e, g)) for e in _REPORT_STRAINS if e <= top}
    return {
        "applied": True,
        "stack": plan.sources[name],
        "mesh": dict(correction.meshes[-1]),
        "mesh_default": plan.mesh is None,
        "width_mm": correction.width * 1e3,
        "dielectric_thickness_mm": stack.dielectric.thickness * 1e3,
        "gauge_per_nominal": g,
        "max_nominal_strain": top,
        "delta_nu_t_at": at,
        "max_mesh_error": float(np.nanmax(correction.error)),
        "solve": correction.to_dict(),
    }


def apply_free_edge(
    plan: FreeEdgePlan | None,
    campaign: Campaign,
    samples: Sequence[SampleResult],
    settings: AnalysisSettings,
) -> tuple[list[SampleResult], dict[str, dict[str, Any]]]:
    """The samples with every planned design's side-view ν_t corrected, and per design what
    was applied (``mesh``: the finest of the solves' three, ``mesh_default`` whether it is
    :data:`stretchcap.fem.FREE_EDGE_MESH`; ``delta_nu_t_at``: the Δν_t added at a few
    nominal strains; ``solve``: the
    section's Δν_t over its strains with Richardson's ``error``, ``extrapolated`` and the
    meshes; :class:`stretchcap.fem.FreeEdgeCorrection`). One solve per distinct (stack,
    width, strain range), in this process."""
    out = list(samples)
    if plan is None:
        return out, {}
    from stretchcap.fem import free_edge_nu_t
    from stretchcap.fem.free_edge import free_edge_grid

    solved: dict[tuple[str, float, tuple[float, ...]], Any] = {}
    applied: dict[str, dict[str, Any]] = {}
    for name, stack in plan.stacks.items():
        design = campaign.designs[name]
        picked = [
            k
            for k, r in enumerate(out)
            if r.ok and r.design == name and r.view == "thickness" and r.frames is not None
        ]
        strains = [out[k].frames["strain"].to_numpy(float) for k in picked]  # type: ignore[index]
        top = max((float(np.nanmax(s)) for s in strains if s.size), default=0.0)
        if top <= 0:
            applied[name] = {"applied": False, "reason": "no usable side-view sample"}
            continue
        g = gauge_per_nominal(design, settings.transition_factor)
        key = (repr(stack), design.width, tuple(free_edge_grid(g * top)))
        if key not in solved:
            solved[key] = free_edge_nu_t(stack, design.width, g * top, mesh=plan.mesh)
        correction = solved[key]
        for k in picked:
            out[k] = _corrected_frames(out[k], correction, g)
        applied[name] = _record(correction, plan, name, stack, g, top)
    return out, applied
