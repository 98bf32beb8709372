"""Figures of movements: incisor and condyle paths in three views, activations as small
multiples by muscle group, and the per-muscle bars of a border movement. Written as PNG and
SVG; matplotlib's object API (no global state), so workers and tests can draw concurrently.
Each ``*_figure`` function builds the figure, and ``plot_paths`` and ``plot_activations``
write theirs (the border bars are written with the border movements' other figures:
:func:`envelope.outputs.movements.border_figures`); colours and panels are
:mod:`envelope.outputs.style`'s."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..control.movement import Trajectory
from .style import (OTHER_PANEL, PANELS, SIDE_STYLES, muscle_colour, muscle_words, panel_of, save,
                    split_name)

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

VIEWS = (("lateral", 0, 2, "x anterior [mm]", "z superior [mm]"),
         ("frontal", 1, 2, "y left [mm]", "z superior [mm]"),
         ("superior", 0, 1, "x anterior [mm]", "y left [mm]"))


def paths_figure(m: Trajectory) -> Figure:
    """Incisor and condyle paths (displacement from the intercuspal position) in lateral, frontal, superior view."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4), layout="constrained")
    series = [("incisor", (m.incisor - m.rest_incisor) * 1000, "C0"),
              ("condyle left", (m.condyles[:, 0] - m.rest_condyles[0]) * 1000, "C1"),
              ("condyle right", (m.condyles[:, 1] - m.rest_condyles[1]) * 1000, "C2")]
    goal = m.goal * 1000
    for k, (view, i, j, xl, yl) in enumerate(VIEWS):
        ax = fig.add_subplot(1, 3, k + 1)
        for label, xyz, color in series:
            ax.plot(xyz[:, i], xyz[:, j], color=color, label=label)
            ax.plot(xyz[-1, i], xyz[-1, j], "o", color=color, ms=4)
        if np.linalg.norm(goal) < 40:
            ax.plot(goal[i], goal[j], "k+", ms=10, label="goal")
        ax.set_title(view)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    fig.axes[0].legend(fontsize=9)
    fig.suptitle(f"goal {np.round(goal, 1).tolist()} mm: {m.status.value}")
    return fig


def plot_paths(m: Trajectory, stem: Path) -> list[Path]:
    """:func:`paths_figure` as ``stem``.png and .svg."""
    return save(paths_figure(m), stem)


def activations_figure(m: Trajectory) -> Figure:
    """Activation against time of every muscle, one panel per muscle group (:data:`PANELS`,
    those the jaw has), left solid and right dashed, each line named in words in its panel's legend."""
    from matplotlib.figure import Figure

    panels: dict[str, list[int]] = {}
    for j, name in enumerate(m.muscle_names):
        panels.setdefault(panel_of(name), []).append(j)
    order = [p for p in (*PANELS, OTHER_PANEL) if p in panels]
    fig = Figure(figsize=(10, 2.3 * len(order) + 0.6), layout="constrained")
    axes = fig.subplots(len(order), 1, sharex=True, squeeze=False)[:, 0]
    for ax, panel in zip(axes, order):
        for j in panels[panel]:
            name = m.muscle_names[j]
            ax.plot(m.time, m.activation[:, j], color=muscle_colour(name),
                    ls=SIDE_STYLES[split_name(name)[1]], lw=1.4, label=muscle_words(name))
        ax.set_title(panel, fontsize=10, loc="left")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("activation [0-1]")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5),
                  ncols=2 if len(panels[panel]) > 6 else 1)
    fig.suptitle(f"activations (left solid, right dashed): {m.status.value}")
    return fig


def plot_activations(m: Trajectory, stem: Path) -> list[Path]:
    """:func:`activations_figure` as ``stem``.png and .svg."""
    return save(activations_figure(m), stem)


#: the three bars of a muscle: (label, filled with the muscle's colour, hatch, opacity)
BAR_STYLES = (("activation", True, "", 1.0), ("active force / max", True, "////", 0.55),
              ("passive force / max", False, "\\\\\\\\", 1.0))
#: and a fourth when it is known: the least effort that holds the end posture
HOLDING_BAR = ("holding activation (least effort)", False, "xx", 1.0)  # dots: 4.7 MB SVGs


def border_bars_figure(m: Trajectory, max_force_n: np.ndarray, title: str,
                       holding: np.ndarray | None = None) -> Figure:
    """Activation, active and passive force relative to maximum of every muscle at the end of
    the movement, in the muscle's colour, and beside them (``holding``) the activations of
    the least effort that holds the end posture statically; the legend (the kinds of bar)
    beside the axes."""
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    fig = Figure(figsize=(11, 4.8), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(m.muscle_names))
    colours = [muscle_colour(n) for n in m.muscle_names]
    values = (m.activation[-1], m.muscle_active[-1] / max_force_n,
              m.muscle_passive[-1] / max_force_n)
    styles = BAR_STYLES
    if holding is not None and np.all(np.isfinite(holding)):
        values += (np.asarray(holding, float),)
        styles += (HOLDING_BAR,)
    wdt = 0.8 / len(values)
    for k, ((_, filled, hatch, alpha), v) in enumerate(zip(styles, values)):
        # one collection per kind of bar (96 patches took a quarter of the figure's time)
        left = x + (k - len(values) / 2) * wdt
        boxes = [((a, 0.0), (a, h), (a + wdt, h), (a + wdt, 0.0)) for a, h in zip(left, v)]
        ax.add_collection(PolyCollection(
            boxes, facecolors=colours if filled else "white", edgecolors=colours,
            hatch=hatch or None, alpha=alpha, linewidths=0.8))
    ax.set_xlim(-0.6, len(x) - 0.4)
    ax.set_xticks(x, [muscle_words(n) for n in m.muscle_names], rotation=75, ha="right", fontsize=8)
    for tick, colour in zip(ax.get_xticklabels(), colours):
        tick.set_color(colour)
    ax.set_xlabel("muscle")
    ax.set_ylabel("fraction of maximum [-]")
    ax.set_ylim(0, max(1.05, 1.05 * float(np.max(values))))
    handles = [Patch(facecolor="0.45" if filled else "white", edgecolor="0.3", hatch=hatch,
                     alpha=alpha, label=label) for label, filled, hatch, alpha in styles]
    ax.legend(handles=handles, fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              title="bar (in the muscle's colour)", title_fontsize=8)
    ax.set_title(title)
    return fig
