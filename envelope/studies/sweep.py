"""Parameter sweeps: ``envelope sweep``, one envelope per value (or combination of values).

Each ``--set PATH=V1,V2`` / ``--scale PATH=F1,F2`` is an axis (paths: :mod:`envelope.config.overrides`);
the runs are their Cartesian product, in the order the options were given. Every derived config
is named after its changes (``meta.name``) and runs in ``DIR/runs/<first 12 hex of its config
hash>/`` exactly as ``envelope run`` would (same resume rule; a folder with a complete manifest
of the same run key is reused as it is). A failed run does not stop the others; the sweep fails
at the end naming it. Then the finished runs are compared into ``DIR`` (:mod:`envelope.studies.compare`)
and ``DIR/sweep.csv`` gets one row per run: parameter values, run folder and metrics.
"""

from __future__ import annotations

import copy
import functools
import itertools
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import pandas as pd

from ..analysis.clinical import MEASURES
from ..config import overrides
from ..config.loader import duration_problem, parse_config, read_toml
from ..config.parameters import JawConfig
from ..config.schema import MAX_LABEL_CHARS, MAX_NAME_BYTES, ConfigError
from ..config.parameters import config_hash
from ..explore import lock, manifest, ownership
from ..explore.settings import RunSettings, run_key
from ..files import now, versions, write_json
from ..outputs.style import change_words, path_words
from ..outputs.sweep_figures import plot_sweep
from ..outputs.tables import write_csv
from . import compare
from .envelope import HASH_DIGITS, build_result, run_subfolder

#: sweep.csv columns besides the parameters and the metrics
SWEEP_FILE = "sweep.json"
#: the files of a sweep's folder besides its stamp and the common ones
#: (envelope.explore.ownership): its tables and figure, the comparison of its runs, the runs
SWEEP_FILES = ("sweep.csv", "sweep.columns.json", "sweep.png", "sweep.svg",
               *compare.COMPARE_FILES, "runs/**")
RUN_COLUMNS = {
    "run_dir": "result folder of the run (envelope run outputs)",
    "config_name": "meta.name of the derived config: the base name and the changes",
    "label": "meta.label of the derived config (printed in figures and tables): the base "
             "config's label (or name) and the changes in words",
    "config_hash": "sha256 of the derived config (its first 12 hex digits name the run folder)",
    "run_status": "computed (in this invocation), reused (finished before) or failed",
    "message": "why the run failed (empty otherwise)",
    "movements_done": "movements that ran to their end (settled or not)",
    "movements_settled": "movements that came to rest: their stopping points make the hull",
    "movements_not_settled": "movements still moving at the end (left out of the hull unless "
                             "the run included them)",
    "movements_failed": "movements that diverged or whose LP failed (not in the hull)",
}
#: the panels of the sweep figure: the envelope's volume and the clinical measures
FIGURE_METRICS = ("volume_cm3", *MEASURES)


class SweepError(ValueError):
    """Bad sweep arguments, a sweep folder of other settings, or runs that failed."""


@dataclass(frozen=True)
class Axis:
    """One ``--set``/``--scale`` option: a config path and the values it takes."""

    path: str
    values: tuple[str, ...]
    scale: bool = False

    @property
    def flag(self) -> str:
        return "--scale" if self.scale else "--set"

    def column(self) -> str:
        """The sweep.csv column: ``scale:PATH`` (a factor) or ``set:PATH`` (plus the unit of a
        derived key, ``set:muscles.all.max_force_n``)."""
        key = self.path.rsplit(".", 1)[-1]
        units = {k: u for table in overrides.DERIVED.values() for k, (_, _, u) in table.items()}
        suffix = f"_{units[key].lower()}" if key in units and not self.scale else ""
        return f"{'scale' if self.scale else 'set'}:{self.path}{suffix}"


def axis_words(axis: Axis) -> str:
    """An axis in words with its unit, for the sweep figure: ``lateral pterygoid: max force
    [factor]``, ``controller weight x``."""
    unit = "factor" if axis.scale else change_words(axis.path, "", False).rpartition("= ")[2]
    return path_words(axis.path) + (f" [{unit.strip()}]" if unit.strip() else "")


def parse_axis(text: str, scale: bool = False) -> Axis:
    """``PATH=V1,V2,...`` -> :class:`Axis`."""
    flag = "--scale" if scale else "--set"
    path, eq, values = text.partition("=")
    items = tuple(v.strip() for v in values.split(","))
    if not eq or not path.strip() or not all(items):
        raise SweepError(f"{flag} {text}: expected KEY=V1,V2,... (a dotted config path, then "
                         "one or more comma-separated values)")
    return Axis(path.strip(), items, scale)


def _canonical(value: str) -> str:
    """A value as written in run names: numbers in shortest form (1.0 and 1 name one run)."""
    try:
        return repr(float(value))
    except ValueError:
        return value


def _cell(value: str) -> float | str:
    """A parameter value as a sweep.csv cell: a number where it is one."""
    try:
        return float(value)
    except ValueError:
        return value


def _slug(path: str) -> str:
    return path.replace("[", "_").replace("]", "").replace(".", "_")


def _name(base: str, changes: list[str]) -> str:
    """A derived config's name: the base name and its changes, or where that is too long for
    a name (:data:`~envelope.config.schema.MAX_NAME_BYTES`) the base and a digest of them."""
    name = "-".join([base, *changes])
    if len(name.encode("utf-8")) <= MAX_NAME_BYTES:
        return name
    digest = config_hash({"changes": changes})[:HASH_DIGITS]
    return f"{base.encode('utf-8')[:MAX_NAME_BYTES - 30].decode('utf-8', 'ignore')}-changes-{digest}"


def _shown(value: str) -> str:
    """A value as printed in a label: numbers as given, without a trailing ``.0``."""
    try:
        return f"{float(value):g}"
    except ValueError:
        return value


def _label(base: str, changes: list[str]) -> str:
    """A derived config's printable label: the base's label and its changes in words
    (``default: lateral pterygoid: max force ×0.5``), cut to
    :data:`~envelope.config.schema.MAX_LABEL_CHARS` with an ellipsis."""
    text = f"{base}: {'; '.join(changes)}"
    return text if len(text) <= MAX_LABEL_CHARS else text[:MAX_LABEL_CHARS - 1] + "…"


def derived_configs(raw: dict, source: str, axes: list[Axis]) -> list[tuple[dict, JawConfig]]:
    """Every combination of the axes' values: (parameter cells, validated config), in product
    order. Bad paths or values raise :class:`SweepError` naming the option."""
    out = []
    for combo in itertools.product(*(a.values for a in axes)):
        changed = copy.deepcopy(raw)
        changes = []
        for axis, value in zip(axes, combo):
            spec = f"{axis.flag} {axis.path}={value}"
            try:
                changed = overrides.apply(changed, axis.path, value, axis.scale, source)
            except ConfigError as exc:
                raise SweepError(f"{spec}: {exc}") from None
            changes.append(f"{'scale' if axis.scale else 'set'}_{_slug(axis.path)}="
                           f"{_canonical(value)}")
        changed["meta"]["name"] = _name(raw["meta"]["name"], changes)
        changed["meta"]["label"] = _label(raw["meta"].get("label") or raw["meta"]["name"],
                                          [change_words(a.path, _shown(v), a.scale)
                                           for a, v in zip(axes, combo)])
        label = f"{source} [{' '.join(f'{a.flag} {a.path}={v}' for a, v in zip(axes, combo))}]"
        cells = {a.column(): _cell(v) for a, v in zip(axes, combo)}
        out.append((cells, parse_config(changed, label)))
    return out


def _run(cfg: JawConfig, settings: RunSettings, folder: Path, workers: int,
         progress: Callable[[int, int, int], None] | None, figures: bool
         ) -> tuple[dict, compare.EnvelopeFolder | None]:
    """One run of the sweep, computed or reused (a run without figures is finished again
    with them, from its recorded movements, when they are asked for): its sweep.csv fields
    and its envelope (None if it failed)."""
    status = "reused"
    if not manifest.holds_run(folder, run_key(cfg, settings), figures):
        try:
            build_result(cfg, settings, folder, workers, progress=progress, figures=figures)
            status = "computed"
        except Exception as exc:  # a failed run is recorded; the others go on
            return {"run_status": "failed", "message": f"{type(exc).__name__}: {exc}"}, None
    try:
        env = compare.load_folder(folder)
    except compare.CompareError as exc:
        return {"run_status": "failed", "message": str(exc)}, None
    counts = {f"movements_{k}": env.manifest.get(k)
              for k in ("done", "settled", "not_settled", "failed")}
    return {"run_status": status, "message": "", **counts, **env.metrics}, env


def write_sweep(config: str | Path, axes: list[Axis], settings: RunSettings, out: Path,
                workers: int = 2,
                progress: Callable[[str, int, int, int], None] | None = None,
                figures: bool = True) -> pd.DataFrame:
    """Run (or resume) every run of the sweep into ``out`` (with their figures unless
    ``figures`` is false), compare the finished ones, and write sweep.csv, sweep.{png,svg}
    and sweep.json; ``progress(run, done, total, failed)`` is
    called after each movement (``run`` names it: 'run 2/3 <config name>'). Returns the sweep
    table; raises :class:`SweepError` at the end if a run failed."""
    if not axes:
        raise SweepError("give at least one --set KEY=V1,V2 or --scale KEY=F1,F2")
    settings.validate()
    if not isinstance(workers, int) or workers < 1:
        raise SweepError(f"--workers: expected an integer >= 1, got {workers!r}")
    out = Path(out)
    raw = read_toml(config)
    runs = derived_configs(raw, str(config), axes)
    for _, cfg in runs:
        problem = duration_problem(cfg, settings.duration_s)
        if problem:
            raise SweepError(f"--duration {settings.duration_s:g} with {cfg.name}: {problem}")
    job = {"config_hash": parse_config(raw, str(config)).hash,
           "set": [f"{a.path}={','.join(a.values)}" for a in axes if not a.scale],
           "scale": [f"{a.path}={','.join(a.values)}" for a in axes if a.scale],
           "settings": asdict(settings)}
    owner = ownership.Owner("sweep", config_hash(job), SWEEP_FILES, stamp=SWEEP_FILE)
    ownership.check(out, owner)
    record = {"key": owner.key, "config": str(config), **job, "axes": [asdict(a) for a in axes],
              "workers": workers,
              "runs": [{"config_name": c.name, "config_hash": c.hash,
                        "run_dir": str(out / run_subfolder(c))} for _, c in runs]}
    started = now()
    with lock.writing(out):  # a second sweep on this folder refuses at once
        ownership.check(out, owner)
        manifest.remove(out)
        files = [write_json(out / SWEEP_FILE, {**record, "started": started})]

        rows, finished = [], []
        for k, (cells, cfg) in enumerate(runs, 1):
            folder = out / run_subfolder(cfg)
            label = f"run {k}/{len(runs)} {cfg.name}"
            fields, env = _run(cfg, settings, folder, workers, None if progress is None else
                               functools.partial(progress, label), figures)
            rows.append({**cells, "run_dir": str(folder), "config_name": cfg.name,
                         "label": cfg.label, "config_hash": cfg.hash, **fields})
            if env is not None:
                finished.append(env)
        about = {}
        if finished:
            _, compared, about = compare.comparison_files(finished, out)
            files += compared
        params = [a.column() for a in axes]
        table = pd.DataFrame(rows).reindex(columns=list(dict.fromkeys(
            [*params, *RUN_COLUMNS, *(k for r in rows for k in r)])))
        metric_columns = [c for c in table.columns if c not in params and c not in RUN_COLUMNS]
        files += write_csv(out / "sweep.csv", table, _descriptions(raw, axes, metric_columns),
                           about=f"sweep of {config}: one row per run (parameters, run, "
                                 "metrics)")
        shown = [c for c in FIGURE_METRICS if c in metric_columns] or metric_columns
        if shown:
            files += plot_sweep(table, params, shown, out / "sweep",
                                {a.column(): axis_words(a) for a in axes})
        failed = [r for r in rows if r["run_status"] == "failed"]
        manifest.write(out, owner.command, owner.key, {
            **about, "kind": "sweep", "config": str(config), **job,
            "runs": len(rows), "runs_failed": len(failed), "started": started,
            "finished": now(), "versions": versions()}, files)
        if failed:
            listing = "; ".join(f"{r['config_name']} ({r['run_dir']}): {r['message']}"
                                for r in failed)
            raise SweepError(f"{len(failed)} of {len(rows)} runs failed: {listing}. The "
                             f"finished runs and their comparison are in {out}; the same command "
                             "reuses them and retries the failed ones")
        return table


def _descriptions(raw: dict, axes: list[Axis], metric_columns: list[str]) -> dict[str, str]:
    out = dict(RUN_COLUMNS)
    for a in axes:
        what = overrides.describe_path(raw, a.path)
        out[a.column()] = (f"factor multiplying the config value of {what} (1 = unchanged)"
                              if a.scale else f"value set for {what}")
    out.update({c: compare.metric_description(c) for c in metric_columns})
    return out


