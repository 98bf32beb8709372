"""The jobs over many movements from Python, as the command line runs them: an envelope, a
comparison, a sweep, a population and the HTML report, each checking its arguments first
(:class:`InputError` naming the argument, before anything is computed or written)."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

import pandas as pd

from ..analysis.hull import DEFAULT_ALPHA_MM
from ..config.parameters import JawConfig
from ..explore.run import BACKENDS, backend_problem
from ..explore.settings import RunError, RunSettings
from ..explore import lock
from ..explore.record import claim
from ..studies import parameters, population, uncertainty as uncertainty_study
from ..studies.compare import (CompareError, check_frames, compare_folders, comparison_table,
                               load_folder, with_labels)
from ..studies.envelope import HULL_CHOICES, build_result
from ..studies.sampling import Design, SamplingError, Vary, parse_vary
from ..studies.sweep import Axis, write_sweep
from .checks import (ALPHA, DIRECTIONS, DISTANCE, DURATION, EXTRA_DIRECTIONS, REFINE_TOLERANCE,
                     WORKERS, InputError, Range, as_config, check_callback, check_choice,
                     check_duration, check_flag, check_path, default_out, folder_refusals,
                     writable_folder)
from .results import Envelope, Population


def run_envelope(config: str | os.PathLike | JawConfig, *, directions: int = 400,
                 workers: int = 2, out: str | os.PathLike | None = None,
                 distance_mm: float = 60.0, duration_s: float = 0.5, hull: str = "both",
                 alpha_mm: float = DEFAULT_ALPHA_MM, backend: str = "loky",
                 scheduler: str | None = None, refine_tolerance_mm: float = 0.5,
                 refine_budget: int | None = None, midline_directions: int = 72,
                 include_unsettled: bool = False, uncertainty: int = 0,
                 figures: bool = True,
                 progress: Callable[[int, int, int], None] | None = None,
                 uncertainty_progress: Callable[[str, int, int, int], None] | None = None
                 ) -> Envelope:
    """The envelope of motion, as ``envelope run``: ``directions`` goals ``distance_mm``
    [mm] away, evenly spread over the sphere, each a movement of at most ``duration_s``
    [s], on ``workers`` local processes (or a dask cluster: ``backend="dask"`` and
    ``scheduler="tcp://HOST:PORT"``); besides them ``midline_directions`` goals round the
    midsagittal circle, and refinement rounds add up to ``refine_budget`` directions (default
    half of ``directions`` less the midline ones) where neighbouring stopping points lie far
    apart, until the envelope changes by less than ``refine_tolerance_mm`` [mm] (0: no
    refinement). The settled stopping points (with ``include_unsettled`` also those still
    moving at the end) are meshed by ``hull`` (``alpha``, ``convex``, ``both`` or ``path``,
    the first primary; alpha radius ``alpha_mm`` [mm]); the border movements and clinical
    measures come with them. With ``uncertainty`` = N (0: none) N jaws are drawn over the
    config's stated ranges and run with the same goals (no refinement) in
    ``out/uncertainty/`` (a population folder), and metrics.csv gains every measure's 5th and
    95th percentile over them (``<measure>_p05``, ``_p95``), the Posselt figure their band.
    With ``figures`` false no figure is drawn (the tables, meshes and report are the same;
    figures are most of a small run's time). Written into ``out`` (default
    ``results/<config name>``) and resumed there if interrupted. ``progress(done, total,
    failed)`` is called after each movement of the run,
    ``uncertainty_progress(stage, done, total, failed)`` after each movement (stage
    ``movements``) and sample folder (``samples``) of the uncertainty population."""
    cfg = as_config(config)
    settings = _settings(directions, distance_mm, check_duration(cfg, duration_s),
                         refine_tolerance_mm, refine_budget, midline_directions)
    workers = WORKERS.check("workers", workers)
    alpha_mm = ALPHA.check("alpha_mm", alpha_mm)
    check_choice("hull", hull, HULL_CHOICES)
    _check_backend(backend, scheduler)
    include_unsettled = check_flag("include_unsettled", include_unsettled)
    figures = check_flag("figures", figures)
    check_callback("progress", progress)
    check_callback("uncertainty_progress", uncertainty_progress)
    samples = UNCERTAINTY.check("uncertainty", uncertainty)
    if samples == 1:
        raise InputError("uncertainty: expected 0 (none) or at least 2 jaws, got 1")
    if samples:
        try:
            uncertainty_study.plan(cfg, settings, samples)  # every sample checked first
        except uncertainty_study.UncertaintyError as exc:
            raise InputError(f"uncertainty: {exc}") from None
    folder = writable_folder(default_out(cfg) if out is None else out)
    with folder_refusals():
        spread = None
        if samples:
            stage = (lambda name: (lambda *n: uncertainty_progress(name, *n))) \
                if uncertainty_progress else (lambda name: None)
            with lock.writing(folder):
                claim(folder, cfg, settings)  # the run's, before its population is written
                spread = uncertainty_study.run(cfg, settings, folder, samples, workers,
                                               backend, scheduler, stage("movements"),
                                               stage("samples"))
        info = build_result(cfg, settings, folder, workers, backend, scheduler, hull, alpha_mm,
                            progress, include_unsettled=include_unsettled, figures=figures,
                            uncertainty=spread)
    return Envelope(folder, info)


def _check_backend(backend, scheduler) -> None:
    check_choice("backend", backend, BACKENDS)
    if scheduler is not None and not isinstance(scheduler, str):
        raise InputError(f"scheduler: expected an address tcp://HOST:PORT or None, got "
                         f"{scheduler!r}")
    if problem := backend_problem(backend, scheduler):
        raise InputError(problem.replace("--", ""))


def check_parameters(config: str | os.PathLike | JawConfig, *,
                     out: str | os.PathLike | None = None, workers: int = 2,
                     distance_mm: float = 60.0,
                     progress: Callable[[int, int], None] | None = None) -> pd.DataFrame:
    """What each stated range (``[[assumed]]``) does to the borders, as ``envelope check
    --parameters``: the border movements with each value at both ends of its range, on
    ``workers`` local processes; returns the table of ``parameters.csv`` (path, value, unit,
    source or ``assumed``, range, reason, each border measure at both ends and its change
    [mm]), written with config.json and a manifest into ``out`` (default
    ``results/<config name>-parameters``). ``progress(done, total)`` after each config."""
    cfg = as_config(config)
    workers = WORKERS.check("workers", workers)
    distance_mm = DISTANCE.check("distance_mm", distance_mm)
    if not cfg.assumed:
        raise InputError(f"config {cfg.path}: no stated ranges ([[assumed]]) to check; each "
                         "value that is not in the data needs one (docs/parameters.md)")
    folder = writable_folder(Path("results") / f"{cfg.name}-parameters" if out is None else out)
    with folder_refusals():
        parameters.write_parameters(cfg, folder, workers, distance_mm, progress)
    return pd.read_csv(folder / parameters.FILE)


def _settings(directions, distance_mm, duration_s: float, refine_tolerance_mm,
              refine_budget, midline_directions) -> RunSettings:
    """The checked settings of an envelope run."""
    settings = RunSettings(
        DIRECTIONS.check("directions", directions), DISTANCE.check("distance_mm", distance_mm),
        duration_s, REFINE_TOLERANCE.check("refine_tolerance_mm", refine_tolerance_mm),
        None if refine_budget is None else EXTRA_DIRECTIONS.check("refine_budget",
                                                                  refine_budget),
        EXTRA_DIRECTIONS.check("midline_directions", midline_directions))
    try:
        settings.validate()  # the sums of directions
    except RunError as exc:
        raise InputError(str(exc)) from None
    return settings


def load_result(folder: str | os.PathLike) -> Envelope:
    """The envelope result folder ``folder`` (written by :func:`run_envelope` or
    ``envelope run``) after checking it is complete and unaltered (its manifest's sha256 of
    every file, a closed mesh, a metrics row for its hull); :class:`InputError` otherwise."""
    path = check_path("folder", folder)
    try:
        return Envelope(path, load_folder(path).manifest)
    except CompareError as exc:
        raise InputError(f"folder {exc}") from None


def _folder(result, name: str) -> Path:
    return result.folder if isinstance(result, (Envelope, Population)) else check_path(
        name, result)


def compare_envelopes(results: Iterable[Envelope | str | os.PathLike], *,
                      out: str | os.PathLike | None = None,
                      labels: Sequence[str] | None = None) -> pd.DataFrame:
    """Envelopes side by side: the table of ``comparison.csv`` (rows ``kind = envelope``
    with every envelope's metrics, rows ``kind = pair`` with differences b - a, intersection,
    union and one-sided volumes [cm3], Jaccard index and Hausdorff distance [mm]).
    ``results`` are :class:`Envelope` objects or result folders (two or more); with ``out``
    the outputs of ``envelope compare`` are written there. ``labels`` (one per envelope, in
    order) print them in the figure, ``table.md`` and ``table.tex`` (columns ``label_a``,
    ``label_b``); default each config's ``meta.label``, else its ``meta.name``."""
    if labels is not None and (isinstance(labels, (str, bytes)) or not isinstance(
            labels, Iterable)):
        raise InputError(f"labels: expected a list of one label per envelope, got {labels!r}")
    labels = None if labels is None else [str(x) if not isinstance(x, str) else x
                                          for x in labels]
    if isinstance(results, (str, bytes, os.PathLike)) or not isinstance(results, Iterable):
        raise InputError(f"results: expected a list of envelopes or result folders (two or "
                         f"more), got {results!r}")
    folders = [_folder(r, "results") for r in results]
    if len(folders) < 2:
        raise InputError(f"results: expected at least two envelopes, got {len(folders)}")
    if out is None:
        envelopes = with_labels([load_folder(f) for f in folders], labels)
        check_frames(envelopes)
        return comparison_table(envelopes)
    with folder_refusals():
        return compare_folders(folders, writable_folder(out), labels)


def _axis(key: str, values) -> Axis:
    kind, _, path = str(key).partition(":")
    if kind not in ("set", "scale") or not path:
        raise InputError(f"axes: {key!r}: expected 'set:PATH' or 'scale:PATH' (a config path, "
                         "e.g. 'scale:muscles.all.max_force')")
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable) or not (
            items := [str(v) for v in values]):
        raise InputError(f"axes: {key}: expected a list of one or more values, got {values!r}")
    return Axis(path, tuple(items), kind == "scale")


def run_sweep(config: str | os.PathLike,
              axes: Mapping[str, Sequence] | Iterable[tuple[str, Sequence]], *,
              out: str | os.PathLike, directions: int = 400, workers: int = 2,
              duration_s: float = 0.5, distance_mm: float = 60.0,
              refine_tolerance_mm: float = 0.5, refine_budget: int | None = None,
              midline_directions: int = 72, figures: bool = True,
              progress: Callable[[str, int, int, int], None] | None = None) -> pd.DataFrame:
    """One envelope per parameter value, as ``envelope sweep``: ``axes`` maps ``set:PATH``
    (set the config value) or ``scale:PATH`` (multiply it) to its values, e.g.
    ``{"scale:muscles.inferior_lateral_pterygoid.max_force": [0.5, 1.0, 1.5]}`` (paths as in
    the README; several axes give every combination, in their order). Runs go to
    ``out/runs/<config hash>/`` (reused when finished), their comparison and ``sweep.csv``
    into ``out``; returns the table of ``sweep.csv``. ``config`` is a TOML file; the run
    settings are those of :func:`run_envelope`; with ``figures`` false the runs draw no
    figures (the sweep's figure and comparison are drawn); ``progress(run, done, total,
    failed)`` is called after each movement, ``run`` naming the run."""
    check_path("config", config)
    if isinstance(axes, Mapping):
        items = list(axes.items())
    elif isinstance(axes, Iterable) and not isinstance(axes, (str, bytes)):
        items = list(axes)
    else:
        items = None
    if items is None or not all(isinstance(i, tuple) and len(i) == 2 for i in items):
        raise InputError(f"axes: expected a mapping 'set:PATH' or 'scale:PATH' -> values, or "
                         f"such pairs, one or more, got {axes!r}")
    parsed = [_axis(key, values) for key, values in items]
    check_callback("progress", progress)
    figures = check_flag("figures", figures)
    settings = _settings(directions, distance_mm, DURATION.check("duration_s", duration_s),
                         refine_tolerance_mm, refine_budget, midline_directions)
    workers = WORKERS.check("workers", workers)
    folder = writable_folder(out)
    with folder_refusals():
        return write_sweep(config, parsed, settings, folder, workers, progress, figures)


def write_report(folder: Envelope | str | os.PathLike) -> Path:
    """Write ``report.html`` (one self-contained page: figures, tables, the 3-D envelope) into
    a complete result folder and return its path."""
    from ..outputs.report import ReportError, write_html

    path = _folder(folder, "folder")
    if path.exists():  # the page is written into it
        writable_folder(path, "folder")
    try:
        return write_html(path)
    except ReportError as exc:
        raise InputError(f"folder {exc}") from None


# -- populations -------------------------------------------------------------------------------

#: most samples of one population: 100 000 envelopes are weeks of movements on a cluster
MAX_POPULATION_SAMPLES = 100_000
SAMPLES = Range(2, MAX_POPULATION_SAMPLES, integer=True)
#: jaws drawn over the stated ranges by ``run --uncertainty`` (0: none)
UNCERTAINTY = Range(0, MAX_POPULATION_SAMPLES, integer=True)
SEED = Range(0, 2 ** 32 - 1, integer=True)
DESIGNS = tuple(d.value for d in Design)


def _varies(vary, raw: dict, stated: bool = False) -> list[Vary]:
    """``vary`` (PATH -> DIST[@SOURCE], or 'PATH=DIST[@SOURCE]' strings) as checked varies;
    none needed when ``stated`` (the stated ranges are varied)."""
    if stated and not vary:
        return []
    items = ([f"{k}={v}" for k, v in vary.items()] if isinstance(vary, Mapping) else
             None if isinstance(vary, (str, bytes)) or not isinstance(vary, Iterable)
             else [str(v) for v in vary])
    if not items:
        raise InputError("vary: expected a mapping PATH -> DIST or strings 'PATH=DIST' (e.g. "
                         "{'muscles.all.max_force': 'lognormal:0.25'}), one or more, got "
                         f"{vary!r}")
    try:
        return [parse_vary(text, raw) for text in items]
    except SamplingError as exc:
        raise InputError(f"vary: {str(exc).removeprefix('--vary ')}") from None


def plan_population(config: str | os.PathLike | JawConfig, vary=None, *, samples: int,
                    design: str = "lhs", seed: int = 0, paired_sides: bool = False,
                    directions: int = 200, distance_mm: float = 60.0, duration_s: float = 0.5,
                    midline_directions: int = 0, vary_stated: bool = False) -> population.Plan:
    """The samples of a population, drawn and each config checked, without running anything
    (:func:`run_population` takes the same arguments)."""
    cfg = as_config(config)
    settings = _settings(directions, distance_mm, check_duration(cfg, duration_s), 0.0, 0,
                         midline_directions)
    check_choice("design", design, DESIGNS)
    vary_stated = check_flag("vary_stated", vary_stated)
    varies = _varies(vary, cfg.raw, vary_stated)
    if vary_stated:
        if not cfg.assumed:
            raise InputError(f"vary_stated: config {cfg.path} has no stated ranges "
                             "([[assumed]])")
        given = {v.path for v in varies}  # a --vary of the same path replaces its range
        varies += [v for v in uncertainty_study.stated_varies(cfg) if v.path not in given]
    pop = population.PopulationSettings(SAMPLES.check("samples", samples), Design(design),
                                        SEED.check("seed", seed),
                                        check_flag("paired_sides", paired_sides),
                                        settings)
    try:
        return population.plan(cfg, varies, pop)
    except SamplingError as exc:
        raise InputError(str(exc).replace("--samples", "samples").replace("--vary", "vary")
                         ) from None


def run_population(config: str | os.PathLike | JawConfig, vary=None, *, samples: int,
                   out: str | os.PathLike, design: str = "lhs", seed: int = 0,
                   paired_sides: bool = False, directions: int = 200, distance_mm: float = 60.0,
                   duration_s: float = 0.5, midline_directions: int = 0,
                   vary_stated: bool = False, workers: int = 2,
                   backend: str = "loky", scheduler: str | None = None,
                   progress: Callable[[int, int, int], None] | None = None,
                   sample_progress: Callable[[int, int, int], None] | None = None
                   ) -> Population:
    """The population envelope, as ``envelope population``: ``samples`` jaws drawn from
    ``config`` with the parameters of ``vary`` spread (``{PATH: DIST}``, paths as in
    :func:`run_sweep`, ``DIST`` ``normal:SD``, ``lognormal:CV``, ``uniform:LO,HI`` with
    ``rel``, ``%``, ``deg`` or the key's unit, and ``@SOURCE``: README), left and right drawn
    independently unless ``paired_sides``; with ``vary_stated`` every stated range of the
    config (``[[assumed]]``) is varied too, uniformly over its range (a ``vary`` of the same
    path replaces it); ``design`` ``lhs`` (Latin hypercube, rank
    correlations) or ``saltelli`` (Sobol' indices: ``samples`` = N (k + 2), N a power of
    two); the same ``seed``, the same samples. Each sample is an envelope of ``directions``
    goals ``distance_mm`` [mm] away (and ``midline_directions`` round the midsagittal
    circle), movements of at most ``duration_s`` [s], the same directions for every sample
    and no refinement (fewer goals than :func:`run_envelope`'s 400 + 72 midline + refinement:
    the measures can fall short of a run's; ``population.csv`` flags each sample whose
    envelope falls more than 2 mm short of its border movements, ``short_of_border``, and
    ``manifest["samples_short_of_border"]`` counts them); all movements run as one flat task list on ``workers`` local
    processes or a dask cluster (``backend="dask"``, ``scheduler="tcp://HOST:PORT"``), the
    samples' result folders are built on ``workers`` local processes. Written into ``out``
    and resumed there. ``progress(done, total, failed)`` is called per movement,
    ``sample_progress`` per sample result folder."""
    plan = plan_population(config, vary, samples=samples, design=design, seed=seed,
                           paired_sides=paired_sides, directions=directions,
                           distance_mm=distance_mm, duration_s=duration_s,
                           midline_directions=midline_directions, vary_stated=vary_stated)
    workers = WORKERS.check("workers", workers)
    _check_backend(backend, scheduler)
    check_callback("progress", progress)
    check_callback("sample_progress", sample_progress)
    folder = writable_folder(out)
    with folder_refusals():
        info = population.write_population(plan, folder, workers, backend, scheduler, progress,
                                           sample_progress)
    return Population(folder, info)
