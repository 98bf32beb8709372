"""An envelope result folder: run the border movements, run (or resume) the envelope's
movements in refinement rounds, mesh the settled stopping points, measure the envelope as a
clinician would, and write every output with the manifest that made it.

``build_result`` is what ``envelope run`` does; ``envelope sweep`` calls it once per config.
"""

from __future__ import annotations

from collections import Counter
from concurrent.futures import Future
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np
import pandas as pd

from ..analysis import clinical, hull
from ..analysis.determinants import border_limits
from ..config.parameters import JawConfig
from ..control.movement import prepare
from ..explore import lock, manifest, ownership
from ..explore.record import MOVEMENTS_FILE, RUN_KEY_FILE, is_settled, is_valid, run_owner
from ..explore.directions import first_directions
from ..explore.rounds import hull_rows, points_of, run_rounds, stop_points
from ..explore.run import (Shipped, has_pool, load_model, results, start_workers,
                           stopped_on_error, submit)
from ..explore.settings import RunError, RunSettings
from ..files import now, read_json, versions, write_bytes, write_json
from ..frame import FRAME
from ..model.jaw import JawModel
from ..outputs.movements import border_files
from ..outputs.projection_figures import (draw_gothic_arch, draw_posselt, gothic_arch_parts,
                                          posselt_parts)
from ..outputs.style import by_format, draw, rendered, save, write_rendered
from ..outputs.stl import write_stl
from ..outputs.tables import write_csv
from .border import border_result, border_result_of

if TYPE_CHECKING:  # the uncertainty population builds on this module
    from .uncertainty import Uncertainty

#: --hull: which envelopes to mesh, as (output name, method, of the path samples or not); the
#: static envelope of the stopping points as an alpha shape, a convex hull or both, and with
#: "path" also the dynamic envelope of every path sample (an alpha shape: where the moving jaw
#: went)
HULLS = {"alpha": (("alpha", "alpha", False),), "convex": (("convex", "convex", False),),
         "both": (("alpha", "alpha", False), ("convex", "convex", False)),
         "path": (("alpha", "alpha", False), ("convex", "convex", False),
                  ("path", "alpha", True))}
HULL_CHOICES = tuple(HULLS)
CONVERGENCE_FILE = "convergence.csv"
#: sweeps and populations keep each config's envelope in ``runs/<first 12 hex of its hash>``
RUNS = "runs"
HASH_DIGITS = 12
#: what the workers of a run that draws import before the border movements' figures (this
#: process imports them before it forks its workers; loky's import them while this process
#: loads the compiled model): the figure modules (numpy and matplotlib only: the hull's
#: outlines and the envelope's tables are made here, border.csv in the pool's border job),
#: matplotlib and the backends of the PNG and the SVG, which the figure modules import only
#: where a figure is drawn
DRAWING = ("envelope.outputs.style", "envelope.outputs.movement_figures",
           "envelope.outputs.condylar_figures", "envelope.outputs.projection_figures",
           "matplotlib.figure", "matplotlib.backends.backend_agg",
           "matplotlib.backends.backend_svg")


def run_subfolder(cfg: JawConfig) -> str:
    """Where a sweep or a population keeps the envelope of ``cfg``, relative to its folder:
    ``runs/<first 12 hex digits of the config hash>``."""
    return f"{RUNS}/{cfg.hash[:HASH_DIGITS]}"


class NoHullError(RunError):
    """Too few usable stopping points for a hull; the movements are kept."""


def overbite_and_edge_mm(cfg: JawConfig) -> tuple[float, float]:
    """(travel, overbite) [mm] of the edge-to-edge position on the config's incisal guidance."""
    p = cfg.incisor_profile
    return clinical.incisal_edge_mm(np.array(p.anterior_m) * 1000, np.array(p.height_m) * 1000)


def build_result(cfg: JawConfig, settings: RunSettings, out: Path, workers: int = 2,
                 backend: str = "loky", scheduler: str | None = None, hull_choice: str = "both",
                 alpha_mm: float = hull.DEFAULT_ALPHA_MM,
                 progress: Callable[[int, int, int], None] | None = None,
                 include_unsettled: bool = False, figures: bool = True,
                 uncertainty: Uncertainty | None = None) -> dict:
    """Run or resume the envelope of ``cfg`` into ``out`` (holding its lock) and write the
    border movements, endpoints.csv, the STL meshes, metrics.csv (with the force measures of
    the opening border: :func:`envelope.analysis.bite.force_measures`), landmarks.csv,
    convergence.csv, the Posselt, gothic-arch and border-bar figures (unless ``figures`` is
    false: 12 of the 15 s a 24-direction result takes) and manifest.json (removed first,
    written last with the size and sha256 of every file: a folder with a manifest is complete).
    The hull is made of the settled stopping points (with ``include_unsettled`` also of those
    still moving at the end). With ``uncertainty`` (:mod:`envelope.studies.uncertainty`, its
    population already run) metrics.csv gains each measure's 5th and 95th percentile over the
    drawn jaws and the Posselt figure their band. Returns the manifest. Too few usable
    movements for a hull raise :class:`NoHullError` after endpoints.csv, with no manifest. A
    folder that is not this run's (:func:`envelope.explore.ownership.check`) is refused before
    anything in it changes.

    On a pool (several local workers) this process compiles the model once or loads it from
    the cache, and then starts the workers (:func:`envelope.explore.run.load_model`: forked,
    they are copies of this process that hold the compiled model; loky's, started at the
    beginning, import the code meanwhile and now load the model from the cache). The border
    movements, their table and the force measures are the pool's first job, ahead of the
    envelope's movements; the workers draw the border movements' figures while the envelope's
    movements run, and the Posselt and gothic-arch figures (which need the hull) while this
    process writes the tables."""
    started = now()
    hulls = HULLS[hull_choice]
    edge = overbite_and_edge_mm(cfg)
    owner = run_owner(cfg, settings)
    ownership.check(out, owner)
    pooled = has_pool(backend, workers)  # else every figure is drawn in this process
    # the pool stopped on any error before the lock is let go: no figure of this folder is
    # drawn on after it
    with lock.writing(out), stopped_on_error(pooled):
        ownership.check(out, owner)  # again, now that no other process can write it
        earlier, record = _earlier(out, owner.key)  # before the manifest goes
        manifest.remove(out)
        primary, primary_method = hulls[0][0], hull.HullMethod(hulls[0][1])
        early = figures and pooled
        if pooled:  # the workers import the movements' (and figures') code meanwhile
            start_workers(workers, DRAWING if early else ())
        jaw = JawModel(cfg)
        if pooled:  # the model compiled (or loaded) here, then the workers get it
            prepare(jaw)
            load_model(jaw, workers)
        # the border movements, their table and the force measures: on a pool, one job
        # ahead of the envelope's movements
        args = (settings.goal_distance_mm, edge[1], out / "border", figures)
        border = (submit(border_result_of, [(Shipped(cfg.raw), cfg.path, *args)], workers)[0]
                  if pooled else _done(border_result, jaw, *args))
        rendering: list = []  # their figures, spread over the first round's movements
        spread = _Spread(rendering, border, early, len(first_directions(settings)), workers,
                         progress)
        rows, rounds = run_rounds(cfg, settings, out, workers, backend, scheduler, spread,
                                  primary_method, alpha_mm, include_unsettled,
                                  lambda: border.result().points, edge[1])
        movements, border_points, btable, bjobs, force, border_row = border.result()
        spread.submit_rest()
        endpoints = pd.DataFrame(rows).drop(columns="path_mm", errors="ignore")
        usable = hull_rows(rows, include_unsettled)
        points = points_of(usable)
        counts = movement_counts(rows)
        stops = pd.concat([stop_points(usable), border_points], ignore_index=True)
        measures = clinical.measures(stops, edge[1])
        limits = border_limits(usable)
        metric_rows, meshes = [], {}
        for name, method, of_paths in hulls:
            cloud = _path_points(rows) if of_paths else points
            try:
                mesh = hull.envelope_mesh(cloud, hull.HullMethod(method), alpha_mm)
            except ValueError as exc:  # too few distinct points, or all in one plane
                write_csv(out / "endpoints.csv", endpoints)
                raise NoHullError(_no_hull(out, rows, len(cloud), exc)) from None
            meshes[name] = mesh
            metric_rows.append({"source": f"envelope_{name}", **hull.metrics(mesh),
                                **measures, **force, **limits})
        metric_rows.append(border_row)
        if uncertainty is not None:
            metric_rows = [{**row, **uncertainty.columns(row, k == 0, k == len(hulls))}
                           for k, row in enumerate(metric_rows)]
        marks = clinical.landmarks(stops, edge)
        unsettled = points_of([r for r in rows if is_valid(r) and not is_settled(r)])
        jobs = []  # their outlines and sections made here: the workers import no mesh code
        if figures:
            posselt = (draw_posselt, posselt_parts(
                points, meshes[primary], out / "posselt",
                f"{cfg.label}: {len(points)} stopping points, {primary} hull"
                + (f"; band: {uncertainty.samples} jaws over the stated ranges"
                   if uncertainty else ""),
                metric_rows[0], unsettled, marks, uncertainty.band if uncertainty else None,
                metric_rows[-1]))
            # on the pool its PNG and SVG are drawn at once: the run's end waits for them
            jobs = [*(by_format(*posselt) if early else [posselt]),
                    (draw_gothic_arch, gothic_arch_parts(
                        clinical.in_contact(stops)[clinical.XYZ].to_numpy(), marks,
                        out / "gothic_arch", f"{cfg.label}: tooth-contact border (gothic arch)"))]
        drawing = submit(draw, jobs, workers) if early else []  # while this process writes on
        files = [out / MOVEMENTS_FILE, out / RUN_KEY_FILE,
                 *write_csv(out / "endpoints.csv", endpoints)]
        for name, mesh in meshes.items():
            files.append(write_stl(mesh, out / f"envelope_{name}.stl"))
        write_bytes(out / "envelope.stl", (out / f"envelope_{primary}.stl").read_bytes())
        _, bfiles = border_files(jaw, out / "border", settings.goal_distance_mm, subfolders=False,
                                 movements=movements, figures=False, table=btable)
        if uncertainty is not None:
            files += uncertainty.files()
        files += write_csv(out / "metrics.csv", pd.DataFrame(metric_rows))
        files += write_csv(out / "landmarks.csv", marks)
        files += write_csv(out / CONVERGENCE_FILE, pd.DataFrame(rounds))
        write_json(out / "config.json", cfg.raw)
        if early:
            list(results(rendering))  # every border figure drawn (or the workers stopped)
            for (_, _, stem), future in zip(bjobs, rendering):
                bfiles += write_rendered(stem, future.result())
        else:
            for make, args, stem in bjobs:
                bfiles += save(make(*args), stem)
        files += drawn(jobs, drawing)
        files += [out / "envelope.stl", out / "config.json", *bfiles]
        return manifest.write(out, "run", owner.key, {
            "config": cfg.path, "config_name": cfg.name, "config_label": cfg.label,
            "config_hash": cfg.hash, "run_key": owner.key, "settings": asdict(settings),
            "hull": {"methods": [name for name, _, _ in hulls], "primary": primary,
                     "alpha_mm": alpha_mm,
                     "alpha_used_mm": meshes[primary].metadata.get("alpha_mm"),
                     "points": len(points), "include_unsettled": include_unsettled},
            "frame": FRAME, "length_unit": "mm", "figures": figures,
            "workers": workers, "backend": backend,
            **_times(started, earlier, record == _record_size(out), len(rows)),
            "directions": len(rows),
            "done": counts["settled"] + counts["not_settled"], **counts,
            "refinement": {"tolerance_mm": settings.refine_tolerance_mm,
                           "budget": settings.budget,
                           "rounds": [{k: r[k] for k in ("round", "directions", "change_mm")}
                                      for r in rounds]},
            **({"uncertainty": uncertainty.record(out)} if uncertainty else {}),
            "versions": versions(),
        }, files)


def _done(fn: Callable, *args) -> Future:
    """``fn(*args)`` called here, as a finished future."""
    future: Future = Future()
    future.set_result(fn(*args))
    return future


class _Spread:
    """A run's progress callback that also submits the border movements' figure jobs to the
    pool one by one (``early``), spread over the rest of the first round's movements once the
    ``border`` (a future of :class:`envelope.studies.border.Border`) is ready (each job waits
    behind the few movements already submitted; the bar keeps moving while they are drawn)."""

    def __init__(self, futures: list, border: Future, early: bool, first_round: int,
                 workers: int, progress: Callable[[int, int, int], None] | None):
        self.futures, self.border, self.workers, self.progress = futures, border, workers, progress
        self.jobs: list[tuple] | None = None if early else []
        self.first_round, self.computed, self.last, self.start, self.step = (
            first_round, 0, None, 0, 1)

    def __call__(self, done: int, total: int, failed: int) -> None:
        if self.progress:
            self.progress(done, total, failed)
        if self.last is not None and done > self.last:
            self.computed += done - self.last
        self.last = done
        if self.jobs is None and self.border.done():
            self._take()
        while self.jobs and self.computed - self.start >= self.step * (len(self.futures) + 1):
            self.futures += submit(rendered, [self.jobs.pop(0)], self.workers)

    def submit_rest(self) -> None:
        """Submit the jobs not yet submitted (a run that computed few movements)."""
        if self.jobs is None:
            self._take()
        self.futures += submit(rendered, self.jobs, self.workers)
        self.jobs = []

    def _take(self) -> None:
        """The border's figure jobs, spread from now on over the rest of the first round."""
        self.jobs = [(make, args) for make, args, _ in self.border.result().figures]
        self.start = self.computed
        self.step = max(1, (self.first_round - self.computed) // (len(self.jobs) + 1))


def drawn(jobs: list[tuple], futures: list[Future]) -> list[Path]:
    """The files of the figure ``jobs`` (:func:`draw`'s arguments): collected from their
    ``futures`` where they were submitted to the pool (each drawn, or the workers stopped),
    drawn here one after the other where none were."""
    if futures:
        list(results(futures))
        return [path for future in futures for path in future.result()]
    return [path for job in jobs for path in draw(*job)]


def movement_counts(rows: list[dict]) -> dict[str, int]:
    """How many movements settled, were still moving at the end, failed."""
    settled = sum(map(is_settled, rows))
    valid = sum(map(is_valid, rows))
    return {"settled": settled, "not_settled": valid - settled, "failed": len(rows) - valid}


def directions_words(directions: int, midline: int, refinement: int | None) -> str:
    """How a run's goals were made: '60 directions + 72 midline + 30 refinement' (refinement
    None: 'no refinement')."""
    more = "no refinement" if refinement is None else f"{refinement} refinement"
    return f"{directions} directions + {midline} midline + {more}"


def counts_line(manifest_: dict) -> str:
    """One line for the end of a run: '532 movements (400 directions + 72 midline + 60
    refinement): 513 settled, 19 not settled (left out of the hull), 0 failed'."""
    left_out = "in the hull" if manifest_["hull"]["include_unsettled"] else "left out of the hull"
    total, run = manifest_["directions"], manifest_.get("settings", {})
    how = ""
    if "directions" in run and "midline_directions" in run:
        first, midline = run["directions"], run["midline_directions"]
        how = f" ({directions_words(first, midline, total - first - midline)})"
    return (f"{total} movements{how}: {manifest_['settled']} settled, "
            f"{manifest_['not_settled']} not settled ({left_out}), {manifest_['failed']} failed")


def _record_size(out: Path) -> int:
    """Bytes of ``out``'s movement record (-1 without one): unchanged when no movement ran."""
    path = out / MOVEMENTS_FILE
    return path.stat().st_size if path.is_file() else -1


def _earlier(out: Path, key: str) -> tuple[dict | None, int]:
    """The manifest of run ``key`` already in ``out`` (None if none) and the record's size."""
    try:
        old = read_json(out / manifest.MANIFEST)
    except ValueError:  # missing or unreadable
        old = None
    return (old if old and old.get("run_key") == key else None), _record_size(out)


def _times(started: str, earlier: dict | None, reused: bool, movements: int) -> dict:
    """``started``/``finished`` of the computation: the earlier manifest's when this run only
    reused its finished movements (recorded then as ``reused``), else this run's."""
    finished = now()
    if reused and earlier and {"started", "finished"} <= earlier.keys():
        return {"started": earlier["started"], "finished": earlier["finished"],
                "reused": {"started": started, "finished": finished, "movements": movements}}
    return {"started": started, "finished": finished}


def _path_points(rows: list[dict]) -> np.ndarray:
    """Every recorded path sample of the movements that did not fail [mm]."""
    paths = [np.asarray(r["path_mm"], dtype=float) for r in rows
             if is_valid(r) and r.get("path_mm")]
    return np.vstack(paths) if paths else np.zeros((0, 3))


def _no_hull(out: Path, rows: list[dict], usable: int, reason: Exception) -> str:
    """Why ``out`` gets no envelope, and where its movements are."""
    statuses = ", ".join(f"{n} {s}" for s, n in sorted(Counter(r["status"] for r in rows).items()))
    return (f"{out}: no envelope: {usable} of {len(rows)} movements are usable for a hull "
            f"({statuses}): {reason}. The movements are kept in {out / MOVEMENTS_FILE} and "
            f"{out / 'endpoints.csv'}; no manifest was written")
