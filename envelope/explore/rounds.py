"""The directions of an envelope in rounds: the first sphere and midsagittal circle, then
refinement rounds (:mod:`envelope.explore.refine`) until the envelope and every clinical measure
change by less than the refinement tolerance, or the budget is spent."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..analysis import clinical, hull
from ..config.parameters import JawConfig
from . import refine
from .directions import first_directions
from .record import is_settled, is_valid
from .run import run_directions
from .settings import RunSettings


#: a refinement round adds the halfway direction of neighbours whose stopping points lie
#: farther apart than this many refinement tolerances
EDGE_TOLERANCES = 4.0


#: the budget is spent over at least this many rounds, so that each round's choice sees the
#: stopping points of the round before
ROUNDS = 4


def stop_points(rows: list[dict]) -> pd.DataFrame:
    """Stopping points of envelope rows as clinical points."""
    table = pd.DataFrame(rows, columns=clinical.POINT_COLUMNS).astype(float)
    return table.assign(kind=clinical.STOP)


def _summary(points_mm: np.ndarray, clinical_points: pd.DataFrame, method: hull.HullMethod,
             alpha_mm: float, overbite_mm: float) -> dict[str, float]:
    """Volume, area, hull extremes and clinical measures of one refinement round."""
    mesh = hull.envelope_mesh(points_mm, method, alpha_mm)
    return {**hull.metrics(mesh), **clinical.measures(clinical_points, overbite_mm)}


def hull_rows(rows: list[dict], include_unsettled: bool) -> list[dict]:
    """The rows whose stopping points make the hull: settled ones, and with
    ``include_unsettled`` also those still moving at the end."""
    return [r for r in rows if is_settled(r) or (include_unsettled and is_valid(r))]


def points_of(rows: list[dict]) -> np.ndarray:
    return np.array([[r[c] for c in clinical.XYZ] for r in rows], dtype=float).reshape(-1, 3)


def run_rounds(cfg: JawConfig, settings: RunSettings, out: Path, workers: int, backend: str,
               scheduler: str | None, progress, method: hull.HullMethod, alpha_mm: float,
               include_unsettled: bool, border_points: Callable[[], pd.DataFrame],
               overbite_mm: float) -> tuple[list[dict], list[dict]]:
    """The first sphere of directions, then refinement rounds until the envelope changes by
    less than the refinement tolerance or the budget is spent. Returns all rows and one
    record per round (the convergence table). ``border_points()`` gives the border movements'
    points, which each round's clinical measures take (asked for at the end of the first
    round: they may still be computed meanwhile)."""
    dirs = first_directions(settings)
    rounds: list[dict] = []
    before: dict[str, float] | None = None
    while True:
        rows = run_directions(cfg, settings, out, workers, backend, scheduler, progress, dirs,
                              announce=not rounds)
        usable = hull_rows(rows, include_unsettled)
        try:
            now = _summary(points_of(usable), pd.concat([stop_points(usable), border_points()],
                                                      ignore_index=True),
                           method, alpha_mm, overbite_mm)
        except ValueError:  # too few points for a hull yet: nothing to refine against
            return rows, rounds
        change = float("inf") if before is None else refine.change_mm(before, now)
        rounds.append({"round": len(rounds), "directions": len(dirs),
                       "hull_points": len(usable), **now, "change_mm": change})
        spent = len(dirs) - settings.directions - settings.midline_directions
        # converged: two rounds in a row within the tolerance (one may add nothing new by luck)
        calm = len(rounds) >= 3 and max(r["change_mm"] for r in rounds[-2:]) <= (
            settings.refine_tolerance_mm)
        if settings.refine_tolerance_mm <= 0 or calm or spent >= settings.budget:
            return rows, rounds
        # where every movement ended, settled or not, tells where the border is sampled
        stops = np.full((len(dirs), 3), np.nan)
        for r in filter(is_valid, rows):
            stops[r["direction_id"]] = [r[c] for c in clinical.XYZ]
        batch = min(settings.budget - spent, max(2, -(-settings.budget // ROUNDS)))
        new = refine.candidates(dirs, stops, EDGE_TOLERANCES * settings.refine_tolerance_mm,
                                batch)
        if len(new) == 0:
            return rows, rounds
        dirs = np.vstack([dirs, new])
        before = now
