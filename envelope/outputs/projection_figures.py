"""Posselt's figures of an envelope: the sagittal, frontal and horizontal projections side by
side (with the midsagittal section, the landmarks and the extents) and the gothic arch, in mm
in the skull frame (x anterior, y left, z superior; displacements of the lower incisor from
the intercuspal position).

The figures of a run are drawn on its workers from plain arrays: ``draw_posselt`` and
``draw_gothic_arch`` need numpy and matplotlib only, and ``posselt_parts`` and
``gothic_arch_parts`` make what they draw (outlines, sections) from the meshes where the run
holds them, importing the hull code there (:func:`plot_posselt` and :func:`plot_gothic_arch`
do both)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..files import make_folder
from ..frame import INCISOR_COLUMNS, PLANES
from .style import FORMATS, save

if TYPE_CHECKING:  # the meshes are built in the driver; the figures are drawn from arrays
    import trimesh


#: the axis labels of each projection, one wording for every figure
PROJECTION_LABELS: dict[str, tuple[str, str]] = {
    "sagittal": ("x: posterior ← → anterior (mm)", "z: inferior ← → superior (mm)"),
    "frontal": ("y: subject's right ← → left (mm)", "z: inferior ← → superior (mm)"),
    "horizontal": ("x: posterior ← → anterior (mm)", "y: subject's right ← → left (mm)"),
}


#: the clinical measures of the Posselt figure's box, first: (metrics key, label), mm
CLINICAL_LABELS: tuple[tuple[str, str], ...] = (
    ("interincisal_opening_mm", "interincisal opening"),
    ("protrusion_contact_mm", "protrusion, teeth in contact"),
    ("laterotrusion_contact_left_mm", "laterotrusion L, in contact"),
    ("laterotrusion_contact_right_mm", "laterotrusion R, in contact"),
    ("retruded_contact_mm", "retruded contact (RCP)"),
    ("hinge_opening_mm", "hinge opening"),
)


#: the hull's extremes, second and named as extremes: (metrics key, label, unit)
_EXTENT_LABELS: tuple[tuple[str, str, str], ...] = (
    ("max_opening_mm", "lowest point", "mm"),
    ("max_opening_distance_mm", "farthest point", "mm"),
    ("protrusion_mm", "most anterior", "mm"),
    ("retrusion_mm", "most posterior", "mm"),
    ("laterotrusion_left_mm", "farthest left", "mm"),
    ("laterotrusion_right_mm", "farthest right", "mm"),
    ("volume_cm3", "volume", "cm³"),
    ("area_cm2", "area", "cm²"),
)


def _number(row: dict | None, key: str) -> float | None:
    value = None if row is None else row.get(key)
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if np.isfinite(value) else None


def measures_box(extents: dict, border: dict | None = None) -> list[str]:
    """The lines of the Posselt figure's box: the clinical measures (mm) of the envelope, of
    the border movements alone (``border``, the ``border_movements`` row of metrics.csv) and
    the 5th-95th percentile band where ``extents`` has ``<measure>_p05``/``_p95``; then the
    hull's extremes, labelled as extremes."""
    band = any(_number(extents, f"{k}_p05") is not None for k, _ in CLINICAL_LABELS)
    width = max(len(label) for _, label in CLINICAL_LABELS)
    head = f"{'clinical measures, mm':<{width}} {'envelope':>8}"
    head += f" {'border':>6}" if border is not None else ""
    head += f" {'p05-p95':>11}" if band else ""
    lines = []
    for key, label in CLINICAL_LABELS:
        value = _number(extents, key)
        if value is None and _number(border, key) is None:
            continue
        line = f"{label:<{width}} {'-' if value is None else f'{value:.1f}':>8}"
        if border is not None:
            b = _number(border, key)
            line += f" {'-' if b is None else f'{b:.1f}':>6}"
        if band:
            lo, hi = _number(extents, f"{key}_p05"), _number(extents, f"{key}_p95")
            line += f" {'' if lo is None or hi is None else f'{lo:.1f}-{hi:.1f}':>11}"
        lines.append(line)
    extremes = [f"{label}: {_number(extents, key):.1f} {unit}"
                for key, label, unit in _EXTENT_LABELS if _number(extents, key) is not None]
    if border is not None:
        lines.append("(border: of the border movements alone)")
    out = [head, *lines] if lines else []
    if extremes:
        out += [*([""] if out else []), "hull extremes (stopping points)", *extremes]
    return out


#: short labels of Posselt's landmarks in the figures
LANDMARK_LABELS = {"intercuspal_position": "ICP", "retruded_contact_position": "RCP",
                   "edge_to_edge": "E-E", "maximum_protrusion": "MP",
                   "maximum_laterotrusion_left": "L", "maximum_laterotrusion_right": "R",
                   "end_of_hinge_rotation": "H", "maximum_opening": "MO"}


#: the landmarks each figure panel marks
_PANEL_LANDMARKS = {
    "sagittal": ("intercuspal_position", "retruded_contact_position", "edge_to_edge",
                 "maximum_protrusion", "end_of_hinge_rotation", "maximum_opening"),
    "frontal": ("intercuspal_position", "maximum_laterotrusion_left",
                "maximum_laterotrusion_right", "maximum_opening"),
    "horizontal": ("intercuspal_position", "retruded_contact_position", "maximum_protrusion",
                   "maximum_laterotrusion_left", "maximum_laterotrusion_right"),
}


def landmark_points(landmarks) -> dict[str, np.ndarray] | None:
    """The landmarks of a ``landmarks.csv`` table as {landmark: incisor (x, y, z) [mm]}, those
    a point defines (finite); None for no table."""
    if landmarks is None:
        return None
    xyz = landmarks[list(INCISOR_COLUMNS)].to_numpy(float)
    return {name: p for name, p in zip(landmarks["landmark"], xyz) if np.all(np.isfinite(p))}


def _mark_landmarks(ax, landmarks: dict[str, np.ndarray] | None, plane: str) -> None:
    """Posselt's landmarks (:func:`landmark_points`) on a panel: a black dot and its short
    label."""
    i, j = PLANES[plane]
    for name in _PANEL_LANDMARKS[plane]:
        if landmarks and name in landmarks:
            xyz = landmarks[name]
            ax.plot([xyz[i]], [xyz[j]], "o", color="k", ms=4, zorder=5)
            ax.annotate(LANDMARK_LABELS[name], (xyz[i], xyz[j]), textcoords="offset points",
                        xytext=(4, 4), fontsize=8, zorder=6)


def projection_panels(height_in: float = 5.6):
    """A figure of the sagittal, frontal and horizontal projections side by side (mm, equal
    aspect, gridded, titled): ``(figure, {plane: axes})``; draw, then
    :func:`finish_projections`."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(15.0, height_in), layout="constrained")
    axes = dict(zip(PROJECTION_LABELS, fig.subplots(1, 3)))
    for plane, ax in axes.items():
        _label_projection(ax, plane)
        ax.set_title(plane.capitalize(), fontsize=11)
        ax.tick_params(labelsize=9)
    return fig, axes


def _label_projection(ax, plane: str) -> None:
    xlabel, ylabel = PROJECTION_LABELS[plane]
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(xlabel, fontsize=10)
    ax.set_ylabel(ylabel, fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)


def finish_projections(fig, axes: dict, title: str, ncols: int | None = None) -> None:
    """Mark the intercuspal position (the origin) on every panel, put the sagittal panel's
    legend under the panels (``ncols`` columns, default one row) and the title above."""
    for ax in axes.values():
        ax.plot([0.0], [0.0], marker="+", color="k", ms=10, mew=1.5, ls="none",
                label="intercuspal position")
    handles, names = axes["sagittal"].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncols=ncols or len(names),
               fontsize=9)
    fig.suptitle(title, fontsize=12)


def plot_posselt(
    points_mm: np.ndarray,
    mesh: trimesh.Trimesh,
    path_stem: Path,
    title: str,
    extents: dict | None = None,
    unsettled_mm: np.ndarray | None = None,
    landmarks=None,
    band: dict[int, trimesh.Trimesh] | None = None,
    border: dict | None = None,
) -> list[Path]:
    """Three-view envelope (Posselt) figure saved as PNG (150 dpi) and SVG.

    Panels: sagittal (x anterior to the right, z up), frontal (y with the
    subject's left on the right, z up) and horizontal (x anterior to the right,
    y left up). Each shows the stopping points (mm), those of movements still moving at the
    end (``unsettled_mm``, crosses: left out of the hull unless asked for), the outline of
    the mesh's projection (:func:`envelope.analysis.hull.projection_outline` of the mesh
    vertices; convex for a convex mesh, otherwise an alpha outline with the mesh's alpha), on
    the sagittal panel the midsagittal section
    (:func:`envelope.analysis.hull.midsagittal_section`: Posselt's figure), the intercuspal
    position and Posselt's ``landmarks`` (a ``landmarks.csv`` table, :data:`LANDMARK_LABELS`)
    and, with ``band`` ({5: mesh, 95: mesh}, the percentile reach of jaws drawn within the
    stated ranges), the band between them: the 95th percentile's outline shaded, both outlines
    drawn. The box beside the panels (:func:`measures_box`) leads with the clinical measures
    of ``extents`` (a metrics.csv row; the hull's extents of ``mesh`` when ``None``), of the
    border movements (``border``, their metrics.csv row) and the band's percentiles, then the
    hull's extremes.

    Returns
    -------
    list[Path]
        ``[path_stem.png, path_stem.svg]``.
    """
    return draw_posselt(*posselt_parts(points_mm, mesh, path_stem, title, extents,
                                       unsettled_mm, landmarks, band, border))


@dataclass(frozen=True)
class ProjectionLines:
    """What the Posselt figure draws of an envelope mesh, in mm: its outline on each plane
    (planes where the projection is flat have none), on the sagittal panel its midsagittal
    section (None where y = 0 misses it), and the band's outlines {percentile: {plane:
    outline}}."""

    outline: dict[str, np.ndarray]
    section: np.ndarray | None
    band: dict[int, dict[str, np.ndarray]]


def posselt_parts(points_mm, mesh, path_stem, title, extents=None, unsettled_mm=None,
                  landmarks=None, band=None, border=None) -> tuple:
    """:func:`draw_posselt`'s arguments for :func:`plot_posselt`'s: the outlines and the
    section of the meshes and the extents computed here, the landmarks as points, so that
    what draws them imports only numpy and matplotlib (a run's workers, which then need no
    mesh and table code)."""
    from ..analysis.hull import (OUTLINE_ALPHA_MM, HullMethod, metrics, midsagittal_section,
                                 projection_outlines)

    is_convex = mesh.metadata.get("method") == HullMethod.CONVEX.value or mesh.metadata.get(
        "convex_fallback", False
    )
    lines = ProjectionLines(
        projection_outlines(np.asarray(mesh.vertices), None if is_convex
                            else mesh.metadata.get("alpha_mm") or OUTLINE_ALPHA_MM),
        midsagittal_section(mesh),
        {p: projection_outlines(np.asarray(m.vertices),
                                m.metadata.get("alpha_mm") or OUTLINE_ALPHA_MM)
         for p, m in sorted((band or {}).items())})
    loose = np.zeros((0, 3)) if unsettled_mm is None else unsettled_mm
    return (np.asarray(points_mm, dtype=float).reshape(-1, 3),
            np.asarray(loose, dtype=float).reshape(-1, 3), lines, Path(path_stem), title,
            metrics(mesh) if extents is None else extents, landmark_points(landmarks), border)


def draw_posselt(points_mm: np.ndarray, unsettled_mm: np.ndarray, lines: ProjectionLines,
                 path_stem: Path, title: str, extents: dict,
                 landmarks: dict[str, np.ndarray] | None, border: dict | None,
                 formats: tuple[str, ...] = FORMATS) -> list[Path]:
    """The Posselt figure of :func:`plot_posselt` from its parts (:func:`posselt_parts`):
    stopping points and unsettled points (n, 3) [mm], the lines, the extents and border rows,
    the landmarks' points; saved as ``path_stem``.png and .svg (or those of ``formats``)."""
    make_folder(path_stem.parent)
    fig, axes = projection_panels()
    for plane, ax in axes.items():
        i, j = PLANES[plane]
        if len(points_mm):
            ax.scatter(points_mm[:, i], points_mm[:, j], s=6, c="tab:blue", alpha=0.5,
                       linewidths=0, label="stopping points", rasterized=len(points_mm) > 2000)
        if len(unsettled_mm):
            ax.scatter(unsettled_mm[:, i], unsettled_mm[:, j], s=14, c="tab:orange",
                       marker="x", linewidths=0.8, label="not settled (not in the hull)")
        _draw_band(ax, lines.band, plane)
        if plane in lines.outline:
            outline = lines.outline[plane]
            ax.plot(outline[:, 0], outline[:, 1], color="tab:red", lw=1.5, label="envelope outline")
        if plane == "sagittal" and lines.section is not None:
            ax.plot(lines.section[:, 0], lines.section[:, 1], color="0.15", lw=1.2, ls="--",
                    label="midsagittal section (y = 0)")
        _mark_landmarks(ax, landmarks, plane)
    finish_projections(fig, axes, title)

    box = measures_box(extents, border)
    if landmarks is not None:
        box += ["", *(f"{short}: {name.replace('_', ' ')}"
                      for name, short in LANDMARK_LABELS.items())]
    if box:
        axes["horizontal"].text(
            1.02, 1.0, "\n".join(box), transform=axes["horizontal"].transAxes, fontsize=9,
            va="top", ha="left", family="monospace",
            bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.85, "edgecolor": "0.6"},
        )
    return save(fig, path_stem, formats)


#: how the uncertainty band draws each percentile's outline: (line style, label)
_BAND_STYLES = {5: (":", "p05 reach of the jaws within the stated ranges"),
                95: ("--", "p95 reach of the jaws within the stated ranges")}


def _draw_band(ax, band: dict[int, dict[str, np.ndarray]], plane: str) -> None:
    """The outlines of the band's percentile hulls on a panel, the outer one shaded."""
    for p, outlines in sorted(band.items()):
        if plane not in outlines:  # a flat projection: nothing to draw
            continue
        line = outlines[plane]
        style, label = _BAND_STYLES.get(p, ("-.", f"p{p:02d} reach"))
        if p == max(band):
            ax.fill(line[:, 0], line[:, 1], color="tab:purple", alpha=0.10, lw=0,
                    label="uncertainty band (p05-p95 reach)")
        ax.plot(line[:, 0], line[:, 1], color="tab:purple", ls=style, lw=1.2, label=label)


def plot_gothic_arch(contact_mm: np.ndarray, landmarks, path_stem: Path,
                     title: str) -> list[Path]:
    """The horizontal tracing at tooth level (the gothic arch), PNG (150 dpi) and SVG: the
    points with the teeth in contact (mm, x anterior to the right, y left up), their outline
    and the landmarks of its corners (retruded contact, protrusion, both laterotrusions)."""
    return draw_gothic_arch(*gothic_arch_parts(contact_mm, landmarks, path_stem, title))


def gothic_arch_parts(contact_mm, landmarks, path_stem, title) -> tuple:
    """:func:`draw_gothic_arch`'s arguments for :func:`plot_gothic_arch`'s: the outline of the
    points in contact (None for fewer than three distinct ones) and the landmarks' points
    computed here (as :func:`posselt_parts`)."""
    from ..analysis.hull import projection_outline

    pts = np.asarray(contact_mm, dtype=float).reshape(-1, 3)
    try:
        outline = projection_outline(pts, "horizontal", alpha_mm=None)
    except ValueError:  # fewer than three distinct points in contact: draw what there is
        outline = None
    return pts, outline, landmark_points(landmarks), Path(path_stem), title


def draw_gothic_arch(contact_mm: np.ndarray, outline: np.ndarray | None,
                     landmarks: dict[str, np.ndarray] | None, path_stem: Path,
                     title: str) -> list[Path]:
    """The gothic-arch figure of :func:`plot_gothic_arch` from its parts
    (:func:`gothic_arch_parts`)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 6.0), layout="constrained")
    ax = fig.subplots()
    if len(contact_mm):
        ax.scatter(contact_mm[:, 0], contact_mm[:, 1], s=5, c="tab:blue", alpha=0.4,
                   linewidths=0, label="points with the teeth in contact",
                   rasterized=len(contact_mm) > 2000)
    if outline is not None:
        ax.plot(outline[:, 0], outline[:, 1], color="tab:red", lw=1.5,
                label="tooth-contact border")
    _mark_landmarks(ax, landmarks, "horizontal")
    _label_projection(ax, "horizontal")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title, fontsize=11)
    return save(fig, path_stem)
