"""Figures of the force envelope: the largest bite force against incisal gape (one panel per
tooth), the force polytopes in three projections, and the envelope's stopping points coloured
by the largest incisal force. PNG and SVG through :func:`envelope.outputs.style.save`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy.spatial import ConvexHull, QhullError

from ..frame import INCISOR_COLUMNS
from .style import save

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

#: line style of each side of a bite
SIDE_LINES = {"midline": ("-", "k"), "left": ("-", "C0"), "right": ("--", "C3"),
              "both": (":", "C2")}
#: the projections of a polytope or of the stopping points: (name, axis, axis, labels)
PROJECTIONS = (("sagittal", 0, 2, "x anterior", "z superior"),
               ("frontal", 1, 2, "y left", "z superior"),
               ("horizontal", 0, 1, "x anterior", "y left"))


def force_gape_figure(table: pd.DataFrame, title: str) -> Figure:
    """The largest bite force along the occlusal normal [N] against incisal gape [mm], one
    panel per tooth, one line per side."""
    from matplotlib.figure import Figure

    teeth = list(dict.fromkeys(table["tooth"])) if len(table) else []
    fig = Figure(figsize=(3.4 * max(len(teeth), 1) + 1.6, 3.8), layout="constrained")
    axes = fig.subplots(1, max(len(teeth), 1), sharey=True, squeeze=False)[0]
    for ax, tooth in zip(axes, teeth):
        rows = table[table["tooth"] == tooth]
        for side, part in rows.groupby("side", sort=False):
            ls, colour = SIDE_LINES.get(side, ("-", "0.3"))
            part = part.sort_values("gape_mm")
            ax.plot(part["gape_mm"], part["vertical_force_n"], ls=ls, color=colour, marker="o",
                    ms=3, label=side)
        ax.set_title(tooth)
        ax.set_xlabel("incisal gape [mm]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("largest bite force [N]")
    if teeth:
        handles = {h.get_label(): h for ax in axes for h in ax.get_lines()}
        axes[-1].legend(handles.values(), handles.keys(), title="side", fontsize=8,
                        loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.suptitle(title)
    return fig


def plot_force_gape(table: pd.DataFrame, stem: Path, title: str) -> list[Path]:
    """:func:`force_gape_figure` as ``stem``.png and .svg."""
    return save(force_gape_figure(table, title), stem)


def _outline(points: np.ndarray) -> np.ndarray:
    """The closed outline of a 2-D point set (its convex hull), or the points if flat."""
    try:
        hull = ConvexHull(points)
    except QhullError:
        return points
    ring = points[hull.vertices]
    return np.vstack([ring, ring[:1]])


def polytopes_figure(polytopes: list[dict], title: str) -> Figure:
    """Force polytopes [N] in the three projections: one row per tooth, one outline per side
    (line style) and gape (colour)."""
    from matplotlib import colormaps
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    teeth = list(dict.fromkeys(p["tooth"] for p in polytopes))
    gapes = [p["gape_mm"] for p in polytopes]
    norm = Normalize(min(gapes), max(max(gapes), min(gapes) + 1e-9))
    cmap = colormaps["viridis"]
    fig = Figure(figsize=(11, 3.2 * len(teeth) + 0.8), layout="constrained")
    axes = fig.subplots(len(teeth), 3, squeeze=False)
    for r, tooth in enumerate(teeth):
        for c, (name, i, j, xl, yl) in enumerate(PROJECTIONS):
            ax = axes[r, c]
            for p in (p for p in polytopes if p["tooth"] == tooth):
                ring = _outline(p["polytope"].vertices[:, [i, j]])
                ax.plot(ring[:, 0], ring[:, 1], color=cmap(norm(p["gape_mm"])), lw=1.1,
                        ls=SIDE_LINES.get(p["side"], ("-", ""))[0])
            ax.axhline(0, color="0.8", lw=0.6)
            ax.axvline(0, color="0.8", lw=0.6)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(f"{tooth}: {name}", fontsize=10)
            ax.set_xlabel(f"{xl} [N]")
            ax.set_ylabel(f"{yl} [N]")
            ax.grid(alpha=0.3)
        sides = dict.fromkeys(p["side"] for p in polytopes if p["tooth"] == tooth)
        axes[r, 0].legend([Line2D([], [], color="0.3", ls=SIDE_LINES.get(side, ("-", ""))[0])
                           for side in sides], list(sides), title="side (line)", fontsize=7,
                          title_fontsize=7, loc="upper left")
    fig.colorbar(_mappable(norm, cmap), ax=axes[:, -1].tolist(),
                 label="incisal gape (colour) [mm]")
    fig.suptitle(title)
    return fig


def plot_polytopes(polytopes: list[dict], stem: Path, title: str) -> list[Path]:
    """:func:`polytopes_figure` as ``stem``.png and .svg."""
    return save(polytopes_figure(polytopes, title), stem)


def _mappable(norm, cmap):
    from matplotlib.cm import ScalarMappable

    return ScalarMappable(norm=norm, cmap=cmap)


def envelope_force_figure(stops: pd.DataFrame, title: str) -> Figure:
    """The stopping points of an envelope [mm] in three projections, coloured by the largest
    bite force along the occlusal normal of the first bite in the table (the incisor when
    computed) [N]."""
    from matplotlib import colormaps
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    first = stops[["tooth", "side"]].iloc[0]
    rows = stops[(stops["tooth"] == first["tooth"]) & (stops["side"] == first["side"])]
    xyz = rows[list(INCISOR_COLUMNS)].to_numpy(float)
    force = rows["vertical_force_n"].to_numpy(float)
    finite = np.isfinite(force)
    norm = Normalize(np.min(force[finite], initial=0.0), np.max(force[finite], initial=1.0))
    cmap = colormaps["magma"]
    fig = Figure(figsize=(12, 4.2), layout="constrained")
    axes = fig.subplots(1, 3)
    for ax, (name, i, j, xl, yl) in zip(axes, PROJECTIONS):
        order = np.argsort(force[finite])  # strongest drawn last
        ax.scatter(xyz[finite][order, i], xyz[finite][order, j], c=force[finite][order],
                   cmap=cmap, norm=norm, s=10)
        ax.scatter(xyz[~finite, i], xyz[~finite, j], facecolors="none", edgecolors="0.6", s=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(name)
        ax.set_xlabel(f"{xl} [mm]")
        ax.set_ylabel(f"{yl} [mm]")
        ax.grid(alpha=0.3)
    fig.colorbar(_mappable(norm, cmap), ax=axes.tolist(),
                 label=f"largest {first['tooth']} bite force ({first['side']}) [N]")
    fig.suptitle(title)
    return fig


def plot_envelope_force(stops: pd.DataFrame, stem: Path, title: str) -> list[Path]:
    """:func:`envelope_force_figure` as ``stem``.png and .svg."""
    return save(envelope_force_figure(stops, title), stem)
