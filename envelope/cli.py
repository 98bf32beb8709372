"""The ``envelope`` command: check, simulate, border, run, compare, sweep, population, force,
report,
each a thin layer over :mod:`envelope.api` (parse, check the arguments under their flags'
names, call, print).

Errors in the input (config, arguments, results folders, an output folder that cannot be
written, a folder another process is writing) end with one line on stderr naming the problem and
exit status 2, before anything is computed; an interrupted run keeps what it finished and says
how to resume (130). Any other error is a bug: one line asking to report it, exit status 1 (the
traceback with ``envelope --debug``). Notices (the model compiling) and warnings (a damaged
record) of the library are one line each.
"""

from __future__ import annotations

import argparse
import gc
import logging
import os
import sys
import traceback
from pathlib import Path
from typing import NoReturn

from .analysis.hull import DEFAULT_ALPHA_MM
from .api.checks import (ALPHA, DIRECTIONS, DISTANCE, DURATION, EXTRA_DIRECTIONS,
                         GOAL_COORDINATE, REFINE_TOLERANCE, WORKERS, InputError, Range,
                         check_duration, check_goal, default_out, writable_folder)
from .api.jaw import Jaw, check_config, config_paths
from .api.force import CONE_DIRECTIONS, FRICTION, force_envelope, force_settings
from .api.runs import (DESIGNS, SAMPLES, SEED, UNCERTAINTY, check_parameters,
                       compare_envelopes, run_envelope, run_population, run_sweep,
                       write_report)
from .config.loader import load_config
from .config.schema import ConfigError
from .explore.lock import FolderBusy
from .explore.ownership import FolderError
from .files import package_version
from .explore.run import BACKENDS, backend_problem, scheduler_problem
from .explore.settings import RunError, RunSettings
from .progress import Bars
from .studies import population
from .studies.compare import CompareError
from .studies.envelope import HULL_CHOICES, counts_line
from .studies.force import (DEFAULT_DIRECTIONS, DEFAULT_GAPES, DEFAULT_POLYTOPE_GAPES,
                            ForceError, parse_gapes)
from .studies.population import PopulationError
from .studies.parameters import ParametersError
from .studies.sampling import Design, SamplingError, parse_vary
from .studies.uncertainty import UncertaintyError, stated_varies
from .studies.sweep import SweepError, parse_axis


class UsageError(ValueError):
    """Bad command-line input."""


INPUT_ERRORS = (ConfigError, RunError, UsageError, CompareError, SweepError, FolderBusy,
                FolderError, InputError, PopulationError, SamplingError, ParametersError,
                UncertaintyError, ForceError)


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Help that shows every default (none for required options, flags and options without
    one)."""

    def _get_help_string(self, action):
        if action.required or any(action.default is d for d in (None, False, argparse.SUPPRESS)):
            return action.help
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (:class:`UsageError`) instead of usage and exit, and
    whose help shows the defaults."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        raise UsageError(f"{self.prog}: error: {message} (see {self.prog} --help)")


def _bounded(r: Range):
    """An argparse type: a number (an integer where ``r`` says so) in the range ``r``."""

    def parse(text: str):
        try:
            value = (int if r.integer else float)(text)
        except (ValueError, OverflowError):
            value = None
        problem = r.problem(value, repr(text))
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value

    return parse


def _scheduler(text: str) -> str:
    problem = scheduler_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(f"{text!r}: {problem}")
    return text


# -- subcommands ------------------------------------------------------------------------------

def cmd_check(args) -> None:
    if args.config and args.config_option and args.config != args.config_option:
        raise UsageError(f"two configs given ({args.config}, --config "
                         f"{args.config_option}); give one")
    path = args.config or args.config_option
    if not path:
        raise UsageError("a config is required: envelope check CONFIG or envelope check "
                         "--config CONFIG")
    cfg = load_config(path)
    info = check_config(cfg)
    side = info["max_force_n"]
    print(f"{path}: valid config '{info['name']}' (sha256 {info['hash'][:12]})")
    print(f"  muscles: {info['muscles']} ({info['muscles'] // 2} per side), "
          f"total max force left {side['left']:.1f} N, right {side['right']:.1f} N")
    print(f"  mandible mass: {info['mass_kg']:g} kg; ligaments: {info['ligaments']}; "
          f"controller: {info['objective']}, {info['lp']}")
    print(f"  hyoid: {info['hyoid']}" + (
        f", {info['hyoid_mass_kg']:g} kg, {info['hyoid_muscles']} muscles of its own, synergy "
        f"gain {info['synergy_gain']:g}" if info["hyoid_mass_kg"] is not None else ""))
    sourced = sum(r.sourced for r in cfg.assumed)
    print(f"  stated ranges: {len(cfg.assumed)} ({sourced} sourced, "
          f"{len(cfg.assumed) - sourced} assumed)")
    if args.paths:
        _print_paths(cfg, info["muscle_groups"])
    if args.parameters:
        _check_parameters(cfg, args)
    elif args.out:
        raise UsageError("--out is for --parameters (the folder of parameters.csv)")


def _print_paths(cfg, groups: dict[str, list[str]]) -> None:
    """``check --paths``: the muscle groups of the config, then every config path."""
    print("muscle groups (muscles.GROUP.KEY both sides, muscles.GROUP_left.KEY one side):")
    for group, names in groups.items():
        print(f"  {group}: {', '.join(names)}")
    every = config_paths(cfg)
    print(f"config paths ({len(every)}; for --set, --scale and --vary):")
    for path in every:
        print(f"  {path}")


def _check_parameters(cfg, args) -> None:
    """``check --parameters``: the border measures at both ends of every stated range."""
    from .studies.parameters import MEASURES

    out = writable_folder(Path(args.out) if args.out else Path("results") /
                          f"{cfg.name}-parameters", "--out")
    bars = Bars()
    try:
        table = check_parameters(cfg, out=out, workers=args.workers, distance_mm=args.distance,
                                 progress=lambda done, total: bars.update(
                                     "border movements", done, total, 0, unit="config"))
    finally:
        bars.close()
    short = {"interincisal_opening": "open", "protrusion_contact": "prot",
             "laterotrusion_contact_left": "lat L", "laterotrusion_contact_right": "lat R",
             "retruded_contact": "RCP", "hinge_opening": "hinge"}
    print("  change of each border measure across its stated range (high less low end), mm:")
    print(f"  {'path':<56} {'value':>10} {'low':>10} {'high':>10}  source   "
          + " ".join(f"{short[n]:>6}" for n, unit, _ in MEASURES if unit == "mm"))
    for _, row in table.iterrows():
        origin = "assumed" if row["source"].strip().lower() == "assumed" else "sourced"
        print(f"  {row['path']:<56} {row['value']:>10.4g} {row['low']:>10.4g} "
              f"{row['high']:>10.4g}  {origin:<8} "
              + " ".join(f"{row[f'{n}_change_{u}']:>+6.1f}" for n, u, _ in MEASURES
                         if u == "mm"))
    print(f"parameters.csv in {out}")


def cmd_simulate(args) -> None:
    out = writable_folder(args.out, "--out")
    cfg = load_config(args.config)
    check_duration(cfg, args.duration, "--duration")
    check_goal(args.goal, "--goal")
    m = Jaw(cfg).simulate(goal_mm=args.goal, duration_s=args.duration, out=out)
    d = m.final_incisor_mm
    print(f"{m.status}: incisor at ({d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f}) mm, "
          f"{m.distance_to_goal_mm:.2f} mm from the goal; outputs in {args.out}")


def cmd_border(args) -> None:
    out = writable_folder(args.out, "--out")
    table = Jaw(load_config(args.config)).border(args.distance, out=out)
    for _, r in table.iterrows():
        print(f"  {r['movement']:<22} {r['excursion_mm']:6.1f} mm  ({r['status']})")
    print(f"border movements in {args.out}/border.csv")


def cmd_run(args) -> None:
    if problem := backend_problem(args.backend, args.scheduler):
        raise UsageError(problem)  # before the output folder is made
    cfg = load_config(args.config)
    out = writable_folder(default_out(cfg) if args.out is None else args.out, "--out")
    check_duration(cfg, args.duration, "--duration")
    settings = _settings(args)  # the sums of directions, before the bar
    bars = Bars()  # each bar appears with its first movement, after every check
    try:
        env = run_envelope(cfg, out=out, workers=args.workers, hull=args.hull,
                           alpha_mm=args.alpha, backend=args.backend, scheduler=args.scheduler,
                           include_unsettled=args.include_unsettled, figures=not args.no_figures,
                           progress=lambda *n: bars.update("", *n),
                           uncertainty=args.uncertainty,
                           uncertainty_progress=lambda stage, *n: bars.update(
                               f"uncertainty {stage}", *n,
                               unit="movement" if stage == "movements" else "sample"),
                           **settings)
    finally:
        bars.close()
    volume = env.metrics["volume_cm3"].iloc[0]
    print(counts_line(env.manifest))
    print(f"envelope of {cfg.name}: volume {volume:.2f} cm3; STL: {out / 'envelope.stl'}")
    if args.uncertainty:
        print(f"uncertainty: {args.uncertainty} jaws over the stated ranges in "
              f"{out / 'uncertainty'}; metrics.csv has every measure's _p05 and _p95")


def cmd_compare(args) -> None:
    if len(args.results) < 2:
        raise UsageError(f"compare: expected at least two result folders, got {args.results}")
    if args.label is not None and len(args.label) != len(args.results):
        raise UsageError(f"--label: {len(args.label)} labels for {len(args.results)} result "
                         "folders; give one --label per folder, in their order")
    table = compare_envelopes(args.results, out=writable_folder(args.out, "--out"),
                              labels=args.label)
    pairs = table[table["kind"] == "pair"]
    for _, r in pairs.iterrows():
        print(f"  #{r['a']} {r['label_a']} vs #{r['b']} {r['label_b']}: "
              f"Jaccard {r['jaccard']:.3f}, Hausdorff {r['hausdorff_mm']:.2f} mm, "
              f"volume {r['delta_volume_cm3']:+.2f} cm3")
    print(f"comparison in {args.out}/comparison.csv")


def cmd_sweep(args) -> None:
    axes = [parse_axis(text, scale=kind == "scale") for kind, text in args.axes or []]
    bars = Bars()
    try:
        table = run_sweep(args.config, [(f"{'scale' if a.scale else 'set'}:{a.path}", a.values)
                                        for a in axes],
                          out=writable_folder(args.out, "--out"), workers=args.workers,
                          figures=not args.no_figures, progress=bars.update, **_settings(args))
    finally:
        bars.close()
    print(f"{len(table)} runs ({(table['run_status'] == 'reused').sum()} reused); table in "
          f"{args.out}/sweep.csv, comparison in {args.out}/comparison.csv")


def cmd_population(args) -> None:
    if problem := backend_problem(args.backend, args.scheduler):
        raise UsageError(problem)  # before the output folder is made
    if not args.vary and not args.vary_stated:
        raise UsageError("envelope population: error: give --vary PATH=DIST (repeatable), "
                         "--vary-stated, or both (see envelope population --help)")
    cfg = load_config(args.config)
    check_duration(cfg, args.duration, "--duration")
    settings = RunSettings(args.directions, args.distance, args.duration, 0.0, 0,
                           args.midline_directions)
    settings.validate()
    varies = [parse_vary(text, cfg.raw) for text in args.vary or []]
    if args.vary_stated:
        if not cfg.assumed:
            raise UsageError(f"--vary-stated: {args.config} has no stated ranges ([[assumed]])")
        given = {v.path for v in varies}
        varies += [v for v in stated_varies(cfg) if v.path not in given]
    # every sample drawn and its config checked before the folder is made
    population.plan(cfg, varies,
                    population.PopulationSettings(args.samples, Design(args.design), args.seed,
                                                  args.paired_sides, settings))
    options = {"samples": args.samples, "design": args.design, "seed": args.seed,
               "paired_sides": args.paired_sides, "directions": args.directions,
               "distance_mm": args.distance, "duration_s": args.duration,
               "midline_directions": args.midline_directions, "vary_stated": args.vary_stated}
    out = writable_folder(args.out, "--out")
    bars = Bars()
    try:
        pop = run_population(
            cfg, args.vary or [], out=out, workers=args.workers, backend=args.backend,
            scheduler=args.scheduler,
            progress=lambda *n: bars.update("movements", *n, unit="movement"),
            sample_progress=lambda *n: bars.update("samples", *n, unit="sample"), **options)
    finally:
        bars.close()
    info = pop.manifest
    moves = info["movements"]
    print(f"{info['samples']} samples ({info['computed_samples']} computed, "
          f"{info['samples_failed']} failed): {moves['settled']} movements settled, "
          f"{moves['not_settled']} not settled, {moves['failed']} failed")
    print(population.sampling_line(info))
    print(f"population of {info['config_name'].removeprefix('population of ')} in {out}: "
          "population.csv, summary.csv, sensitivity.csv, envelope_p05/p50/p95.stl, "
          "reach_probability.npz")


def cmd_force(args) -> None:
    cfg = load_config(args.config)
    options = {"teeth": args.teeth, "sides": args.sides,
               "gapes_mm": parse_gapes(args.gapes, "--gapes"),
               "polytope_gapes_mm": parse_gapes(args.polytope_gapes, "--polytope-gapes"),
               "directions": args.directions, "friction": args.friction}
    try:
        force_settings(**options)  # every argument checked before the folder is made
    except InputError as exc:
        raise UsageError(_flag_names(str(exc))) from None
    if args.envelope and not Path(args.envelope).is_dir():
        raise UsageError(f"--envelope {args.envelope}: no such folder")
    out = writable_folder(args.out, "--out")
    try:
        result = force_envelope(cfg, out=out, envelope=args.envelope, workers=args.workers,
                                **options)
    except InputError as exc:
        raise UsageError(_flag_names(str(exc))) from None
    info, table = result.manifest, result.gape
    print(f"force envelope of {cfg.name}: {info['postures']} postures of the opening border "
          f"(widest gape {info['opening_widest_gape_mm']:.1f} mm"
          + (f"; beyond it: {', '.join(f'{g:g}' for g in info['gapes_beyond_opening_mm'])} mm"
             if info["gapes_beyond_opening_mm"] else "") + f"), {info['polytopes']} polytopes"
          + (f", {info['envelope']['settled_stops']} stopping points of {args.envelope}"
             if info["envelope"] else ""))
    for (tooth, side), rows in table.groupby(["tooth", "side"], sort=False):
        top = rows.loc[rows["vertical_force_n"].idxmax()] if rows["vertical_force_n"].notna(
        ).any() else None
        if top is not None:
            print(f"  {tooth:<8} {side:<7} largest {top['vertical_force_n']:6.1f} N at "
                  f"{top['gape_mm']:.1f} mm gape")
    print(f"tables, polytopes and figures in {args.out}")


def _flag_names(text: str) -> str:
    """An API message under the command line's flag names."""
    for name, flag in (("polytope_gapes_mm", "--polytope-gapes"), ("gapes_mm", "--gapes"),
                       ("teeth", "--teeth"), ("sides", "--sides"),
                       ("directions", "--directions"), ("friction", "--friction"),
                       ("envelope", "--envelope")):
        if text.startswith(f"{name}:") or text.startswith(f"{name} "):
            return flag + text[len(name):]
    return text


def cmd_report(args) -> None:
    if Path(args.result).exists():  # the page is written into it
        writable_folder(args.result, "RESULT_DIR")
    print(write_report(args.result))


# -- parser -----------------------------------------------------------------------------------

def _movement_options(p: argparse.ArgumentParser, directions: int, midline: int,
                      workers_help: str, refine: bool = True) -> None:
    """The goals and movements of an envelope (run, sweep, population), with ``directions``
    and ``midline`` goals by default."""
    p.add_argument("--directions", type=_bounded(DIRECTIONS), default=directions,
                   help="goal directions, evenly spread over the sphere; the run adds the "
                        "--midline-directions goals" + (" and the refinement's: --directions "
                        "60 runs 60 directions + 72 midline + N refinement" if refine else
                        " (no refinement: every sample runs the same goals)"))
    p.add_argument("--midline-directions", type=_bounded(EXTRA_DIRECTIONS), default=midline,
                   help="goals evenly round the midsagittal circle besides the sphere (72: "
                        "one every 5 degrees; they make the sagittal border, Posselt's figure)")
    p.add_argument("--workers", type=_bounded(WORKERS), default=2, help=workers_help)
    p.add_argument("--distance", type=_bounded(DISTANCE), default=60.0,
                   help="goal distance in mm")
    p.add_argument("--duration", type=_bounded(DURATION), default=0.5,
                   help="seconds per movement")


def _backend_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=BACKENDS, default="loky",
                   help="loky (local processes) or dask")
    p.add_argument("--scheduler", type=_scheduler, default=None,
                   help="dask scheduler address, tcp://HOST:PORT (needed with --backend dask)")


def _envelope_options(p: argparse.ArgumentParser) -> None:
    """The options of an envelope run (run, sweep): goals, movements and refinement."""
    _movement_options(p, 400, 72, "worker processes (loky backend)")
    p.add_argument("--refine-tolerance-mm", type=_bounded(REFINE_TOLERANCE), default=0.5,
                   help="refine the directions until the envelope changes by less (0: no "
                        "refinement)")
    p.add_argument("--refine-budget", type=_bounded(EXTRA_DIRECTIONS), default=None,
                   help="directions refinement may add (default: half of --directions less "
                        "the midline ones)")


def _settings(args) -> dict:
    """The run settings of ``args`` as keywords of run_envelope and run_sweep, checked
    together (directions in all at most the limit) under the flags' names."""
    settings = {"directions": args.directions, "distance_mm": args.distance,
                "duration_s": args.duration, "refine_tolerance_mm": args.refine_tolerance_mm,
                "refine_budget": args.refine_budget,
                "midline_directions": args.midline_directions}
    RunSettings(args.directions, args.distance, args.duration, args.refine_tolerance_mm,
                args.refine_budget, args.midline_directions).validate()
    return settings


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="envelope", description=(
        "Goal-directed muscle control of the human jaw and its envelope of motion. Frame: x "
        "anterior, y left, z superior; mm."))
    p.add_argument("--debug", action="store_true",
                   help="show the traceback of an unexpected error")
    p.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="validate a config and summarise it")
    c.add_argument("config", nargs="?", metavar="CONFIG", help="config file (TOML)")
    c.add_argument("--config", dest="config_option", metavar="CONFIG",
                   help="config file, as for the other commands")
    c.add_argument("--paths", action="store_true",
                   help="also list the muscle groups and every config path that --set, "
                        "--scale and --vary take")
    c.add_argument("--parameters", action="store_true",
                   help="also run the border movements at both ends of every stated range "
                        "([[assumed]]) and write parameters.csv: how far each moves every "
                        "border")
    c.add_argument("--out", default=None,
                   help="with --parameters: output folder (default "
                        "results/<config name>-parameters)")
    c.add_argument("--workers", type=_bounded(WORKERS), default=2,
                   help="with --parameters: worker processes")
    c.add_argument("--distance", type=_bounded(DISTANCE), default=60.0,
                   help="with --parameters: goal distance of the border movements in mm")
    c.set_defaults(func=cmd_check)
    s = sub.add_parser("simulate", help="one goal-directed movement")
    s.add_argument("--config", required=True, help="config file (TOML)")
    s.add_argument("--goal", nargs=3, type=_bounded(GOAL_COORDINATE), required=True,
                   metavar=("DX", "DY", "DZ"),
                   help="goal in mm from the incisor at the intercuspal position (x anterior, "
                        "y left, z superior)")
    s.add_argument("--duration", type=_bounded(DURATION), default=0.5, help="seconds")
    s.add_argument("--out", required=True, help="output folder")
    s.set_defaults(func=cmd_simulate)
    b = sub.add_parser("border", help="the border movements and the retruded contact "
                                      "position")
    b.add_argument("--config", required=True, help="config file (TOML)")
    b.add_argument("--out", required=True, help="output folder")
    b.add_argument("--distance", type=_bounded(DISTANCE), default=60.0,
                   help="goal distance in mm")
    b.set_defaults(func=cmd_border)
    r = sub.add_parser("run", help="the envelope of motion: many border movements and a hull")
    r.add_argument("--config", required=True, help="config file (TOML)")
    _envelope_options(r)
    r.add_argument("--out", default=None, help="output folder (default results/<config name>)")
    r.add_argument("--hull", choices=HULL_CHOICES, default="both",
                   help="hull of the settled stopping points: alpha, convex, both (alpha is "
                        "the primary), or path: both and the dynamic envelope of every path "
                        "sample")
    r.add_argument("--include-unsettled", action="store_true",
                   help="let movements still moving at the end into the hull")
    r.add_argument("--no-figures", action="store_true",
                   help="draw no figures (the same tables, meshes and report; figures are "
                        "most of a small run's time)")
    r.add_argument("--alpha", type=_bounded(ALPHA), default=DEFAULT_ALPHA_MM,
                   help="alpha-shape radius in mm")
    r.add_argument("--uncertainty", type=_bounded(UNCERTAINTY), default=0, metavar="N",
                   help="also draw N jaws over the config's stated ranges (the same goals, "
                        "no refinement; in OUT/uncertainty) and add every measure's 5th and "
                        "95th percentile to metrics.csv, their band to the Posselt figure "
                        "(0: none)")
    _backend_options(r)
    r.set_defaults(func=cmd_run)
    c = sub.add_parser("compare", help="envelopes already computed, side by side")
    c.add_argument("results", nargs="+", metavar="RESULT_DIR", help="folders of envelope run")
    c.add_argument("--out", required=True, help="output folder")
    c.add_argument("--label", action="append", default=None, metavar="TEXT",
                   help="the printed name of each envelope in the figure and tables, one per "
                        "RESULT_DIR in their order (default: the config's meta.label, else "
                        "meta.name)")
    c.set_defaults(func=cmd_compare)
    w = sub.add_parser("sweep", help="one envelope per parameter value (or combination)")
    w.add_argument("--config", required=True, help="config file (TOML)")
    w.add_argument("--set", dest="axes", action="append", type=lambda t: ("set", t),
                   metavar="KEY=V1,V2", help="set a config value (dotted path), repeatable")
    w.add_argument("--scale", dest="axes", action="append", type=lambda t: ("scale", t),
                   metavar="KEY=F1,F2", help="multiply a config value, repeatable")
    _envelope_options(w)
    w.add_argument("--out", required=True, help="output folder")
    w.add_argument("--no-figures", action="store_true",
                   help="the runs draw no figures (the sweep's figure and comparison are "
                        "drawn)")
    w.set_defaults(func=cmd_sweep)
    n = sub.add_parser("population", help="the envelope of a population of jaws: parameters "
                                          "spread by distributions, percentile hulls, "
                                          "sensitivities")
    n.add_argument("--config", required=True, help="config file (TOML)")
    n.add_argument("--samples", type=_bounded(SAMPLES), required=True,
                   help="jaws to simulate (saltelli: N x (factors + 2), N a power of two)")
    n.add_argument("--vary", action="append", metavar="PATH=DIST[@SOURCE]",
                   help="a config path (as for sweep) and its distribution: normal:SD, "
                        "lognormal:CV or uniform:LO,HI, with rel or %% (relative), deg (a "
                        "slope's angle) or the key's unit; repeatable")
    n.add_argument("--vary-stated", action="store_true",
                   help="also vary every stated range of the config ([[assumed]]), uniformly "
                        "over its range (a --vary of the same path replaces it)")
    n.add_argument("--design", choices=DESIGNS, default="lhs",
                   help="lhs (Latin hypercube, rank correlations) or saltelli (Sobol' "
                        "indices)")
    n.add_argument("--seed", type=_bounded(SEED), default=0, help="seed of the design")
    n.add_argument("--paired-sides", action="store_true",
                   help="one draw for both sides of a muscle or ligament (default: left and "
                        "right drawn independently)")
    _movement_options(n, 200, 0, "worker processes (loky) and local processes building the "
                      "samples' folders", refine=False)
    _backend_options(n)
    n.add_argument("--out", required=True, help="output folder")
    n.set_defaults(func=cmd_population)
    f = sub.add_parser("force", help="the force envelope: the largest bite forces along the "
                                     "opening border and at an envelope's stopping points")
    f.add_argument("--config", required=True, help="config file (TOML)")
    f.add_argument("--out", required=True, help="output folder")
    f.add_argument("--teeth", default="incisor,canine,premolar,molar",
                   help="biting teeth, comma-separated: incisor, canine, premolar (the second), "
                        "molar (the first)")
    f.add_argument("--sides", default="left,right,both",
                   help="sides of the canine, premolar and molar bites: left, right, both (one "
                        "force shared by the two); the incisor bites in the midline")
    f.add_argument("--gapes", default=DEFAULT_GAPES,
                   help="incisal gapes along the opening border in mm (between the incisal "
                        "edges): START:STOP:STEP or G1,G2,...")
    f.add_argument("--envelope", metavar="RESULT_DIR", default=None,
                   help="also at every settled stopping point of this envelope (run with the "
                        "same config)")
    f.add_argument("--directions", type=_bounded(CONE_DIRECTIONS), default=DEFAULT_DIRECTIONS,
                   help="directions of the 40-degree cone about the occlusal normal per "
                        "posture and bite (0: none)")
    f.add_argument("--polytope-gapes", default=DEFAULT_POLYTOPE_GAPES,
                   help="gapes with force polytopes, mm (START:STOP:STEP or G1,G2,...; '' for "
                        "none)")
    f.add_argument("--friction", type=_bounded(FRICTION), default=0.0,
                   help="Coulomb friction coefficient at the condyles (0: frictionless; "
                        "intact porcine TMJ 0.018, Tanaka et al. 2006)")
    f.add_argument("--workers", type=_bounded(WORKERS), default=2, help="worker processes")
    f.set_defaults(func=cmd_force)
    h = sub.add_parser("report", help="an HTML report of a result folder")
    h.add_argument("result", metavar="RESULT_DIR", help="a complete result folder")
    h.set_defaults(func=cmd_report)
    return p


class _LogLine(logging.Handler):
    """Each notice (INFO: the model compiling) and warning of the library as one line on
    stderr, above a progress bar if one runs."""

    def __init__(self, command: str):
        super().__init__(logging.INFO)
        self.command = command

    def emit(self, record: logging.LogRecord) -> None:
        from tqdm import tqdm

        kind = "warning: " if record.levelno >= logging.WARNING else ""
        tqdm.write(f"{self.command}: {kind}{_one_line(record.getMessage())}", file=sys.stderr)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def main(argv: list[str] | None = None) -> int:
    try:
        args = parser().parse_args(argv)
    except UsageError as exc:
        print(_one_line(str(exc)), file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help, --version: printed
        return exc.code
    name = f"envelope {args.command}"
    lines = _LogLine(name)
    logger = logging.getLogger("envelope")
    level = logger.level
    logger.addHandler(lines)
    logger.setLevel(logging.INFO)
    try:
        args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
    except BrokenPipeError:  # the reader of the output went away (| head): end quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except INPUT_ERRORS as exc:
        print(f"{name}: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{name}: interrupted; finished movements are kept, run the same command again "
              "to resume", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug, or the machine (disk full): one line, never a traceback
        if args.debug:
            traceback.print_exc()
        print(f"{name}: unexpected error: {type(exc).__name__}: {_one_line(str(exc))}. This is "
              "probably a bug: please report it with the command line (envelope --debug "
              f"{args.command} ... shows the traceback)", file=sys.stderr)
        return 1
    finally:
        logger.removeHandler(lines)
        logger.setLevel(level)
    return 0


def entry() -> NoReturn:
    """The ``envelope`` console script (and ``python -m envelope.cli``): :func:`main`, with
    what is alive left out of the garbage collector's passes (:func:`gc.freeze`) before it
    (the imported modules: the command's full collections then walk only what it made, 0.03
    instead of 0.3 s in a run) and after it (the interpreter's teardown then frees everything
    without searching it for cycles: 0.1 instead of 0.5 s). Exit handlers, flushing and the
    exit status are those of any exit."""
    gc.freeze()
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    entry()
