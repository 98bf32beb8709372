"""What a result takes from its border movements: the movements, their points, border.csv's
table, their figures' jobs, the force and condylar measures and metrics.csv's
``border_movements`` row, computed in the run's process or as the first job of its pool
(:func:`border_result_of`: its module imports pandas but no mesh code, so that a fresh worker
which takes the job imports no more than it needs)."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import pandas as pd

from ..analysis import clinical
from ..analysis.bite import force_measures
from ..analysis.condylar import condylar_measures
from ..control.movement import Trajectory
from ..explore.border import border_extents, border_limits_of, border_table, run_border
from ..explore.run import Shipped, worker_model
from ..model.jaw import JawModel
from ..outputs.movements import border_figures


class Border(NamedTuple):
    """What a result takes from its border movements."""

    movements: dict[str, Trajectory]
    points: pd.DataFrame  #: their paths' points (:func:`clinical.movement_points`)
    table: pd.DataFrame  #: border.csv
    figures: list[tuple]  #: their figures' jobs (:func:`border_figures`)
    force: dict[str, float]  #: the force and condylar measures
    row: dict  #: metrics.csv's ``border_movements`` row


def border_result(jaw: JawModel, distance_mm: float, overbite_mm: float, out: Path,
                  figures: bool) -> Border:
    """The border movements of ``jaw`` toward goals ``distance_mm`` away and what a result
    takes from them, with the overbite ``overbite_mm`` of its edge-to-edge position (the
    figures' jobs, to draw into ``out``, only with ``figures``)."""
    movements = run_border(jaw, distance_mm)
    points = pd.concat([clinical.movement_points(m, name) for name, m in movements.items()],
                       ignore_index=True)
    table = border_table(movements, jaw.kernel)
    jobs = border_figures(table, movements, jaw, out) if figures else []
    force = {**force_measures(jaw, movements["opening"], overbite_mm),
             **condylar_measures(movements)}
    row = {"source": "border_movements", **border_extents(table),
           **clinical.measures(points, overbite_mm), **force, **border_limits_of(table)}
    return Border(movements, points, table, jobs, force, row)


def border_result_of(raw: Shipped, path: str, *args) -> Border:
    """:func:`border_result` on a worker, of its model of the config ``raw`` (read from
    ``path``)."""
    return border_result(worker_model(raw, path), *args)
