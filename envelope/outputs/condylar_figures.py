"""The condylar-path figure of the border movements: each condyle centre's path (displacement
from rest, mm) in the sagittal view (protrusion: the sagittal condylar inclination) and seen
from above (laterotrusion: the Bennett angle of the orbiting condyle), the chord the angle is
read over drawn on each path. PNG and SVG; matplotlib's object API."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..analysis import condylar
from ..control.movement import Trajectory

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

SIDE_COLOURS = {"left": "C1", "right": "C2"}


def _path(m: Trajectory, k: int) -> np.ndarray:
    return (m.condyles[:, k] - m.rest_condyles[k]) * 1000.0


def _chord(ax, path: np.ndarray, i: int, j: int, colour: str) -> None:
    chord = condylar.condylar_chord(path)
    if chord is not None:
        ax.plot([path[0, i], path[0, i] + chord[i]], [path[0, j], path[0, j] + chord[j]],
                color=colour, lw=3, alpha=0.35, solid_capstyle="round")


def _angle(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.1f}°"


def condylar_figure(movements: dict[str, Trajectory], title: str) -> Figure:
    """Left: the condyles' paths in protrusion, sagittal view (x anterior, z superior);
    right: in laterotrusion to either side, from above (x anterior, y left); the measured
    angles (:data:`envelope.analysis.condylar.CONDYLAR_MEASURES`) in the legends."""
    from matplotlib.figure import Figure

    values = condylar.condylar_measures(movements)
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    sagittal, above = fig.subplots(1, 2)
    protrusion = movements.get("protrusion")
    if protrusion is not None:
        for k, side in enumerate(("left", "right")):
            p, c = _path(protrusion, k), SIDE_COLOURS[side]
            sagittal.plot(p[:, 0], p[:, 2], color=c, label=f"{side} condyle: inclination "
                          f"{_angle(values[f'condylar_inclination_{side}_deg'])}")
            _chord(sagittal, p, 0, 2, c)
    sagittal.axhline(0.0, color="0.5", lw=0.8, ls=":", label="horizontal (skull x-y plane)")
    sagittal.set(title="protrusion: sagittal condylar inclination",
                 xlabel="condyle centre, anterior [mm]", ylabel="condyle centre, superior [mm]")
    for side, movement in (("left", "laterotrusion_right"), ("right", "laterotrusion_left")):
        m = movements.get(movement)
        if m is None:
            continue
        k = 0 if side == "left" else 1
        p, c = _path(m, k), SIDE_COLOURS[side]
        above.plot(p[:, 0], p[:, 1], color=c, label=f"{side} condyle orbiting "
                   f"({movement.replace('_', ' ')}): Bennett angle "
                   f"{_angle(values[f'bennett_angle_{side}_deg'])}")
        _chord(above, p, 0, 1, c)
        other = "right" if side == "left" else "left"
        working = _path(m, 1 - k)
        above.plot(working[:, 0], working[:, 1], color=SIDE_COLOURS[other], ls=":", lw=1,
                   label=f"{other} condyle working ({movement.replace('_', ' ')})")
    above.axhline(0.0, color="0.5", lw=0.8, ls=":")
    above.set(title="laterotrusion: Bennett angle (seen from above)",
              xlabel="condyle centre, anterior [mm]", ylabel="condyle centre, left [mm]")
    for ax in (sagittal, above):
        ax.plot(0, 0, "k+", ms=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(f"{title}\nangles over the chord of each path's first "
                 f"{condylar.CONDYLAR_PATH_MM:g} mm (thick line); + the intercuspal position",
                 fontsize=10)
    return fig
