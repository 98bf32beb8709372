"""The population envelope: ``envelope population``, one envelope per sampled jaw.

The samples (:mod:`envelope.studies.sampling`) are derived configs, each run in
``DIR/runs/<first 12 hex of its config hash>/`` as ``envelope run`` would with the same fixed
directions and no refinement (so that direction d is the same goal in every sample). Two
phases, both resumable:

1. every movement of every sample that is not yet recorded, as **one flat list of tasks**
   (samples x directions) on local processes or a dask cluster (no nested pools); the driver
   appends each result to its sample's ``movements.jsonl`` (the record of ``envelope run``);
2. each sample's result folder (:func:`envelope.studies.envelope.build_result`, which only reuses the
   recorded movements and adds the border movements, hulls, clinical measures and manifest;
   no figures: they were four fifths of a sample's build time), on ``workers`` processes of
   this machine. A sample with a complete manifest of its run is reused as it is.

Then the population's own outputs (:func:`write_outputs`): ``population.csv``,
``summary.csv``, ``sensitivity.csv``, ``percentile_envelopes.csv``, the percentile hulls
``envelope_p05/p50/p95.stl`` and ``reach_probability.npz`` (:mod:`envelope.analysis.reach`), the
figures (:mod:`envelope.outputs.population_figures`; drawn on the local workers, as a run's
are), ``config.json``, ``population.json`` (the
settings and samples) and ``manifest.json`` (written last). A sample that fails is a row
with its message; the others go on.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..analysis import hull, reach
from ..analysis.clinical import XYZ
from ..config.loader import parse_config
from ..config.parameters import JawConfig
from ..control.movement import prepare
from ..config.parameters import config_hash
from ..explore import lock, manifest, ownership
from ..explore.directions import first_directions
from ..explore.record import MOVEMENTS_FILE, append_movement, is_valid, open_record
from ..explore.run import (Shipped, has_pool, parallel_map, run_direction, stopped_on_error,
                           submit)
from ..explore.settings import RunSettings, run_key
from ..files import now, versions, write_json
from ..files import open_record as open_record_file
from ..frame import FRAME
from ..model.jaw import JawModel
from ..outputs import population_figures
from ..outputs.stl import write_stl
from ..outputs.style import draw as draw_figure
from ..outputs.tables import write_csv
from . import compare
from .envelope import RUNS, build_result, directions_words, drawn, run_subfolder
from .sampling import Design, Factor, Vary, draw, factors, sample_config
from .sensitivity import sensitivity_descriptions, sensitivity_table
from .sweep import RUN_COLUMNS

POPULATION_FILE = "population.json"
#: the files of a population's folder besides its stamp and the common ones
#: (envelope.explore.ownership)
POPULATION_FILES = tuple(f"{name}{ext}" for name in ("population", "summary", "sensitivity",
                                                     "percentile_envelopes")
                         for ext in (".csv", ".columns.json")) + (
    "envelope_p*.stl", "reach_probability.npz", "tornado.png", "tornado.svg", "histograms.png",
    "histograms.svg", "posselt_percentiles.png", "posselt_percentiles.svg", "config.json",
    "runs/**")
KIND = "population"
#: the measures of the figures (every measure is in the tables)
HEADLINE = ("volume_cm3", "max_opening_mm", "interincisal_opening_mm", "protrusion_contact_mm",
            "retruded_contact_mm", "laterotrusion_contact_left_mm",
            "laterotrusion_contact_right_mm", "hinge_opening_mm", "protrusion_mm",
            "laterotrusion_left_mm", "laterotrusion_right_mm", "retrusion_mm")
COUNT_COLUMNS = {
    "movements_settled": "envelope movements that came to rest (their stopping points make "
                         "the sample's hull)",
    "movements_not_settled": "envelope movements still moving at the end (left out of the hull)",
    "movements_failed": "envelope movements that diverged or whose LP failed",
}
#: a sample's envelope falls short of its border movements by more than this [mm]: its
#: directions missed the border (a sampling artefact, not the jaw); 2 mm is four times the
#: refinement tolerance of envelope run (0.5 mm) and ten times the contacts' sinking
SHORT_OF_BORDER_MM = 2.0
FLAG_COLUMNS = {
    "protrusion_short_of_border_mm": "the protrusion border movement's excursion less the "
                                     "envelope's most anterior stopping point (protrusion_mm),"
                                     " mm: > 0 where the sample's goals missed the border",
    "laterotrusion_short_of_border_mm": "the larger, of the two sides, of the laterotrusion "
                                        "border movement's excursion less the envelope's "
                                        "farthest stopping point to that side "
                                        "(laterotrusion_<side>_mm), mm: > 0 where the sample's "
                                        "goals missed the border",
    "short_of_border": f"true when the envelope's protrusion or laterotrusion falls more than "
                       f"{SHORT_OF_BORDER_MM:g} mm short of its border movement's: its measures "
                       f"are a sampling artefact of the directions (more --directions or "
                       f"--midline-directions), not the jaw's",
}
SAMPLE_COLUMNS = {
    "sample": "index of the sample in the design (its row; Saltelli blocks of k + 2 rows)",
    **{k: RUN_COLUMNS[k] for k in ("run_dir", "config_name", "config_hash", "run_status",
                                   "message")},
}
SUMMARY_COLUMNS = {
    "measure": "the measure (a population.csv column)",
    "samples": "samples with a value of the measure",
    "mean": "mean over the samples, in the measure's unit",
    "sd": "standard deviation over the samples (n - 1), in the measure's unit",
    "p05": "5th percentile over the samples, in the measure's unit",
    "p50": "median over the samples, in the measure's unit",
    "p95": "95th percentile over the samples, in the measure's unit",
}


class PopulationError(ValueError):
    """A population folder of other settings, or a population without a usable sample."""


@dataclass(frozen=True)
class PopulationSettings:
    """What decides a population's samples and movements besides the config."""

    samples: int
    design: Design
    seed: int
    paired_sides: bool
    run: RunSettings  # refinement off: every sample runs the same directions


@dataclass(frozen=True)
class Sample:
    """One jaw of the population: its config and the drawn numbers (column -> value)."""

    index: int
    config: JawConfig
    values: dict[str, float]

    @property
    def run_dir(self) -> str:
        return run_subfolder(self.config)


@dataclass(frozen=True)
class Plan:
    """A population ready to run: the base config, the factors and the samples."""

    base: JawConfig
    varies: tuple[Vary, ...]
    factors: tuple[Factor, ...]
    settings: PopulationSettings
    samples: tuple[Sample, ...]

    def record(self) -> dict:
        """population.json without times: the arguments and each sample's folder."""
        s = self.settings
        return {"config": self.base.path, "config_hash": self.base.hash,
                "settings": {"samples": s.samples, "design": s.design.value, "seed": s.seed,
                             "paired_sides": s.paired_sides, "run": asdict(s.run),
                             "vary": [{"path": v.path, "distribution": v.text,
                                       "source": v.source} for v in self.varies]},
                "factors": [{"label": f.label, "column": f.column, "targets": list(f.targets)}
                            for f in self.factors],
                "samples": [{"sample": m.index, "run_dir": m.run_dir,
                             "config_hash": m.config.hash, **m.values} for m in self.samples]}


def plan(base: JawConfig, varies: list[Vary], settings: PopulationSettings) -> Plan:
    """Draw the samples of a population and validate every sample's config (a drawn value a
    config refuses raises :class:`envelope.studies.sampling.SamplingError` before anything runs)."""
    fs = factors(base.raw, varies, settings.paired_sides)
    values = draw(settings.design, settings.samples, [f.vary.distribution for f in fs],
                  settings.seed)
    width = len(str(settings.samples - 1))
    samples = tuple(
        Sample(k, sample_config(base.raw, base.path, fs, values[k],
                                f"{base.name}-sample-{k:0{width}d}"),
               {f.column: float(x) for f, x in zip(fs, values[k])})
        for k in range(settings.samples))
    return Plan(base, tuple(varies), tuple(fs), settings, samples)


def run_sample_direction(sample: int, raw: Shipped, path: str, settings: RunSettings,
                         direction_id: int, direction: tuple[float, float, float]
                         ) -> tuple[int, dict]:
    """One movement of one sample (top level, picklable): (sample, its record row)."""
    return sample, run_direction(raw, path, settings, direction_id, direction)


def build_sample(sample: int, raw: dict, path: str, settings: RunSettings,
                 folder: str) -> tuple[int, str]:
    """The result folder of one sample (top level, picklable; its movements recorded):
    (sample, '' or why it failed)."""
    try:
        build_result(parse_config(raw, path), settings, Path(folder), workers=1,
                     figures=False)
    except Exception as exc:  # a failed sample is a row of population.csv; the others go on
        return sample, f"{type(exc).__name__}: {exc}"
    return sample, ""


def population_owner(record: dict) -> ownership.Owner:
    """Whose folder a population's is: ``envelope population`` of this config and settings
    (the samples' design, factors and run settings: :meth:`Plan.record`)."""
    key = config_hash({"config_hash": record["config_hash"], "settings": record["settings"]})
    return ownership.Owner("population", key, POPULATION_FILES, stamp=POPULATION_FILE)


def run_movements(plan_: Plan, out: Path, todo: list[Sample], workers: int, backend: str,
                  scheduler: str | None,
                  progress: Callable[[int, int, int], None] | None) -> int:
    """Phase 1: every movement of ``todo`` not yet recorded, as one flat task list; returns
    how many were computed."""
    settings = plan_.settings.run
    dirs = first_directions(settings)
    keys, jobs, done = {}, [], 0
    for m in todo:
        folder = out / m.run_dir
        with lock.writing(folder):
            keys[m.index], recorded = open_record(folder, m.config, settings, dirs)
        done += len(recorded)
        shipped = Shipped(m.config.raw)
        jobs += [(m.index, shipped, m.config.path, settings, i, tuple(map(float, d)))
                 for i, d in enumerate(dirs) if i not in recorded]
    total, failed = done + len(jobs), 0
    if jobs:  # compiled here first (the notice shows), so the workers load it from the cache
        prepare(JawModel(todo[0].config))
    if progress and jobs:
        progress(done, total, failed)
    folders = {m.index: out / m.run_dir for m in todo}
    for sample, row in parallel_map(run_sample_direction, jobs, workers, backend, scheduler):
        with open_record_file(folders[sample] / MOVEMENTS_FILE) as f:
            append_movement(f, keys[sample], row)
        done += 1
        failed += not is_valid(row)
        if progress:
            progress(done, total, failed)
    return len(jobs)


def build_samples(plan_: Plan, out: Path, todo: list[Sample], workers: int,
                  progress: Callable[[int, int, int], None] | None) -> dict[int, str]:
    """Phase 2: the result folder of every sample of ``todo`` on ``workers`` local processes;
    returns why each one that failed did."""
    jobs = [(m.index, m.config.raw, m.config.path, plan_.settings.run, str(out / m.run_dir))
            for m in todo]
    failures: dict[int, str] = {}
    if progress and jobs:
        progress(0, len(jobs), 0)
    for k, (sample, message) in enumerate(parallel_map(build_sample, jobs, workers, "loky",
                                                       None), 1):
        if message:
            failures[sample] = message
        if progress:
            progress(k, len(jobs), len(failures))
    return failures


def write_population(plan_: Plan, out: Path, workers: int = 2, backend: str = "loky",
                   scheduler: str | None = None,
                   progress: Callable[[int, int, int], None] | None = None,
                   sample_progress: Callable[[int, int, int], None] | None = None) -> dict:
    """Run (or resume) the population ``plan_`` into ``out`` (holding its lock) and write its
    outputs; returns the manifest. ``progress(done, total, failed)`` is called per movement,
    ``sample_progress(built, total, failed)`` per sample result folder."""
    out = Path(out)
    record = plan_.record()
    owner = population_owner(record)
    ownership.check(out, owner)
    started = now()
    pool = workers if has_pool(backend, workers) else 0  # draws the figures
    # the pool stopped on any error before the lock is let go: no figure of this folder is
    # drawn on after it
    with lock.writing(out), stopped_on_error(bool(pool)):
        ownership.check(out, owner)
        manifest.remove(out)
        write_json(out / POPULATION_FILE, {"key": owner.key, **record, "started": started})
        run = plan_.settings.run
        todo = [m for m in plan_.samples
                if not manifest.holds_run(out / m.run_dir, run_key(m.config, run))]
        computed = run_movements(plan_, out, todo, workers, backend, scheduler, progress)
        failures = build_samples(plan_, out, todo, workers, sample_progress)
        ran = {m.index for m in todo}
        status = {m.index: "failed" if m.index in failures else
                  "computed" if m.index in ran else "reused" for m in plan_.samples}
        info = write_outputs(plan_, out, status, failures, pool)
        return manifest.write(out, owner.command, owner.key, {
            "kind": KIND, "config": plan_.base.path,
            "config_name": f"population of {plan_.base.name}", "config_hash": plan_.base.hash,
            **{k: v for k, v in record["settings"].items() if k != "run"},
            "settings": record["settings"]["run"], "factors": record["factors"],
            "frame": FRAME, "length_unit": "mm", "workers": workers, "backend": backend,
            "started": started, "finished": now(),
            "computed_samples": len(todo), "computed_movements": computed,
            **info["manifest"], "versions": versions()}, info["files"])


def _sample_tables(plan_: Plan, out: Path, status: dict[int, str],
                   failures: dict[int, str]):
    """(population table rows, each usable sample's envelope, its stopping points (D, 3))."""
    rows, envelopes, stops = [], {}, {}
    n_dirs = len(first_directions(plan_.settings.run))
    for m in plan_.samples:
        row = {"sample": m.index, "run_dir": m.run_dir, "config_name": m.config.name,
               "config_hash": m.config.hash, "run_status": status[m.index],
               "message": failures.get(m.index, ""), **m.values}
        try:
            env = compare.load_folder(out / m.run_dir) if m.index not in failures else None
        except compare.CompareError as exc:
            env, row["run_status"], row["message"] = None, "failed", str(exc)
        if env is not None:
            envelopes[m.index] = env
            row.update(env.metrics)
            row.update({f"movements_{k}": env.manifest.get(k)
                        for k in ("settled", "not_settled", "failed")})
            ends = pd.read_csv(out / m.run_dir / "endpoints.csv")
            points = np.full((n_dirs, 3), np.nan)
            ok = ends[ends["status"].isin(["reached", "stopped"])]
            points[ok["direction_id"].to_numpy(int)] = ok[XYZ].to_numpy(float)
            stops[m.index] = points
        rows.append(row)
    return rows, envelopes, stops


def sampling_line(manifest_: dict) -> str:
    """How each sample's measures were sampled, against ``envelope run``'s defaults: 'each
    sample: 200 directions + 0 midline + no refinement (envelope run: 400 directions + 72
    midline + refinement; fewer goals reach less of the border: 3 samples short of it)'."""
    run, default = manifest_.get("settings", {}), RunSettings()
    mine = directions_words(run.get("directions"), run.get("midline_directions"), None)
    same = (run.get("directions"), run.get("midline_directions")) == (
        default.directions, default.midline_directions)
    short = manifest_.get("samples_short_of_border", 0)
    return (f"each sample: {mine} (envelope run: {default.directions} directions + "
            f"{default.midline_directions} midline + refinement{'' if same else '; fewer goals'}"
            f"); {short} of {manifest_.get('samples_with_envelope', 0)} samples fall more than "
            f"{SHORT_OF_BORDER_MM:g} mm short of their border movements (population.csv "
            "short_of_border)")


def short_of_border(table: pd.DataFrame) -> pd.DataFrame:
    """:data:`FLAG_COLUMNS` of each row of ``table`` (a sample's metrics, the border
    movements' as ``border_*``): how far the envelope's protrusion and laterotrusion fall
    short of the border movements' [mm], and the flag (empty for a sample without an
    envelope)."""
    def col(name):
        return (pd.to_numeric(table[name], errors="coerce") if name in table
                else pd.Series(np.nan, index=table.index))

    protrusion = col("border_protrusion_mm") - col("protrusion_mm")
    sides = pd.concat([col(f"border_laterotrusion_{s}_mm") - col(f"laterotrusion_{s}_mm")
                       for s in ("left", "right")], axis=1)
    laterotrusion = sides.max(axis=1, skipna=False)
    known = protrusion.notna() & laterotrusion.notna()
    flag = (protrusion > SHORT_OF_BORDER_MM) | (laterotrusion > SHORT_OF_BORDER_MM)
    return pd.DataFrame({"protrusion_short_of_border_mm": protrusion,
                         "laterotrusion_short_of_border_mm": laterotrusion,
                         "short_of_border": flag.astype(object).where(known, None)})


def summary_table(table: pd.DataFrame, measures: list[str]) -> pd.DataFrame:
    """Per measure: samples, mean, SD, 5th/50th/95th percentiles."""
    rows = []
    for c in measures:
        v = table[c].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        p = np.percentile(v, [5, 50, 95]) if len(v) else [np.nan] * 3
        rows.append({"measure": c, "samples": len(v), "mean": v.mean() if len(v) else np.nan,
                     "sd": v.std(ddof=1) if len(v) > 1 else np.nan,
                     "p05": p[0], "p50": p[1], "p95": p[2]})
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))


def percentile_meshes(stops: dict[int, np.ndarray]) -> dict[int, object]:
    """The alpha-shape hulls (default alpha, as a run's primary hull) of the percentile reach
    points (:func:`envelope.analysis.reach.percentile_points`), by percentile."""
    points = reach.percentile_points(np.stack(list(stops.values())))
    return {p: hull.envelope_mesh(pts, hull.HullMethod.ALPHA, hull.DEFAULT_ALPHA_MM)
            for p, pts in zip(reach.PERCENTILES, points)}


def write_outputs(plan_: Plan, out: Path, status: dict[int, str],
                  failures: dict[int, str], pool: int = 0) -> dict:
    """Every population output in ``out``, the figures drawn on the run's ``pool`` of loky
    workers while this process writes the rest (0: here, one after the other); returns the
    files and the manifest's counts."""
    rows, envelopes, stops = _sample_tables(plan_, out, status, failures)
    if not envelopes:
        listing = "; ".join(f"sample {r['sample']}: {r['message']}" for r in rows[:3])
        raise PopulationError(f"no sample of the population has an envelope ({listing}); the "
                              f"samples' movements are kept in {out / RUNS}")
    params = [f.column for f in plan_.factors]
    measures = list(dict.fromkeys(k for r in rows for k in r
                                  if k not in SAMPLE_COLUMNS and k not in params
                                  and k not in COUNT_COLUMNS))
    table = pd.DataFrame(rows).reindex(columns=[*SAMPLE_COLUMNS, *params, *measures,
                                                *COUNT_COLUMNS])
    table = pd.concat([table, short_of_border(table)], axis=1)
    raw = plan_.base.raw
    names = {**SAMPLE_COLUMNS, **COUNT_COLUMNS, **FLAG_COLUMNS,
             **{f.column: f.describe(raw) for f in plan_.factors},
             **{c: compare.metric_description(c) for c in measures}}
    about = f"population of {plan_.base.path}: one row per sample"
    files = write_csv(out / "population.csv", table, names, about=about)
    summary = summary_table(table, measures)
    files += write_csv(out / "summary.csv", summary, SUMMARY_COLUMNS,
                              about="per measure: mean, SD and percentiles over the samples")
    sens = sensitivity_table(plan_.settings.design, table[params], table[measures],
                             plan_.settings.seed)
    headline = [m for m in HEADLINE if m in measures]
    # the figures that need no hull, drawn while this process makes them
    early = [(population_figures.tornado, (sens, headline, out / "tornado")),
             (population_figures.histograms, (table, headline, out / "histograms"))]
    drawing = submit(draw_figure, early, pool) if pool else []
    files += write_csv(out / "sensitivity.csv", sens, sensitivity_descriptions(),
                              about="per measure and varied parameter: "
                                    + ("Sobol' indices" if plan_.settings.design is
                                       Design.SALTELLI else "rank correlations"))
    meshes = percentile_meshes(stops)
    prows = []
    for p, mesh in meshes.items():
        files.append(write_stl(mesh, out / f"envelope_p{p:02d}.stl"))
        prows.append({"percentile": p, **hull.metrics(mesh)})
    files += write_csv(out / "percentile_envelopes.csv", pd.DataFrame(prows),
                              {"percentile": "percentile of the per-direction reach over the "
                                             "samples (5: reached by 95 % of them)"},
                              about="the percentile hulls envelope_pXX.stl and their extents")
    field = reach.reach_probability([e.mesh for e in envelopes.values()])
    files.append(reach.save_reach_probability(field, out / reach.REACH_FILE))
    late = [(population_figures.percentile_posselt, (
        meshes, out / "posselt_percentiles",
        f"{plan_.base.name}: population of {len(envelopes)} samples"))]
    if pool:
        drawing += submit(draw_figure, late, pool)
    files += drawn(early + late, drawing)
    write_json(out / "config.json", raw)
    files += [out / "config.json", out / POPULATION_FILE]
    counts = {k: int(np.nansum(table[f"movements_{k}"].to_numpy(dtype=float)))
              for k in ("settled", "not_settled", "failed")}
    return {"files": files, "manifest": {
        "samples": len(rows), "samples_with_envelope": len(envelopes),
        "samples_failed": len(rows) - len(envelopes), "movements": counts,
        "samples_short_of_border": int((table["short_of_border"] == True).sum()),  # noqa: E712
        "directions": len(first_directions(plan_.settings.run)),
        "percentile_hulls": {"method": "alpha", "alpha_mm": hull.DEFAULT_ALPHA_MM,
                             "percentiles": list(reach.PERCENTILES)},
        "reach_probability": {"voxel_mm": reach.VOXEL_MM, "samples": field.samples}}}
