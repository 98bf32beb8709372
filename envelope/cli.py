"""The ``envelope`` command: check, simulate, border, run, compare, sweep, report.

Errors in the input (config, arguments, results folders) end with one line on stderr naming the
problem and exit status 2; an interrupted run keeps what it finished and says how to resume.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .compare import CompareError, compare
from .config import ConfigError, load_config
from .explore import RunError, RunSettings
from .model.jaw import JawModel
from .progress import movement_bar
from .result import HULL_CHOICES, border_outputs, build_result, simulate_outputs
from .sweep import SweepError, parse_axis, run_sweep


class UsageError(ValueError):
    """Bad command-line input."""


def _finite(name: str, values: list[float]) -> np.ndarray:
    v = np.array(values, dtype=float)
    if not np.all(np.isfinite(v)):
        raise UsageError(f"{name}: expected finite numbers, got {values}")
    return v


def _positive(name: str, value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"{name}: expected a number > 0, got {value}")
    return value


# -- subcommands ------------------------------------------------------------------------------

def cmd_check(args) -> None:
    cfg = load_config(args.config)
    sides = {s: sum(m.max_force_n for m in cfg.muscles if m.side == s) for s in ("left", "right")}
    print(f"{args.config}: valid config '{cfg.name}' (sha256 {cfg.hash[:12]})")
    print(f"  muscles: {len(cfg.muscles)} ({len(cfg.muscles) // 2} per side), "
          f"total max force left {sides['left']:.1f} N, right {sides['right']:.1f} N")
    print(f"  mandible mass: {cfg.mass_kg:g} kg; ligaments: {len(cfg.ligaments)}; "
          f"controller: {cfg.controller.objective.value}, {cfg.controller.lp.value}")
    own = sum(m.insertion_body == "hyoid" for m in cfg.muscles)
    print(f"  hyoid: {cfg.hyoid_mode.value}" + (
        f", {cfg.hyoid.mass_kg:g} kg, {own} muscles of its own, synergy gain "
        f"{cfg.hyoid.synergy_gain:g}" if cfg.hyoid else ""))


def cmd_simulate(args) -> None:
    goal = _finite("--goal", args.goal)
    duration = _positive("--duration", args.duration)
    summ = simulate_outputs(load_config(args.config), goal, duration, Path(args.out))
    d = summ["final_displacement_mm"]
    print(f"{summ['status']}: incisor at ({d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f}) mm, "
          f"{summ['distance_to_goal_mm']:.2f} mm from the goal; outputs in {args.out}")


def cmd_border(args) -> None:
    cfg = load_config(args.config)
    table = border_outputs(JawModel(cfg), Path(args.out), args.distance)
    for _, r in table.iterrows():
        print(f"  {r['movement']:<22} {r['excursion_mm']:6.1f} mm  ({r['status']})")
    print(f"border movements in {args.out}/border.csv")


def cmd_run(args) -> None:
    if args.directions is None or args.directions < 4:
        raise UsageError(f"--directions: expected an integer >= 4, got {args.directions}")
    cfg = load_config(args.config)
    settings = RunSettings(args.directions, args.distance, args.duration)
    out = Path(args.out) if args.out else Path("results") / cfg.name
    bar, update = movement_bar(settings.directions)
    try:
        manifest = build_result(cfg, settings, out, args.workers, args.backend, args.scheduler,
                                args.hull, args.alpha, update)
    finally:
        bar.close()
    volume = pd.read_csv(out / "metrics.csv")["volume_cm3"].iloc[0]
    print(f"envelope of {cfg.name}: {manifest['done']}/{manifest['directions']} movements "
          f"used, volume {volume:.2f} cm3; STL: {out / 'envelope.stl'}")


def cmd_compare(args) -> None:
    if len(args.results) < 2:
        raise UsageError(f"compare: expected at least two result folders, got {args.results}")
    table = compare(args.results, Path(args.out))
    pairs = table[table["kind"] == "pair"]
    for _, r in pairs.iterrows():
        print(f"  #{r['a']} {r['config_name_a']} vs #{r['b']} {r['config_name_b']}: "
              f"Jaccard {r['jaccard']:.3f}, Hausdorff {r['hausdorff_mm']:.2f} mm, "
              f"volume {r['delta_volume_cm3']:+.2f} cm3")
    print(f"comparison in {args.out}/comparison.csv")


def cmd_sweep(args) -> None:
    axes = [parse_axis(text, scale=kind == "scale") for kind, text in args.axes or []]
    settings = RunSettings(args.directions, args.distance, args.duration)
    table = run_sweep(args.config, axes, settings, Path(args.out), args.workers)
    print(f"{len(table)} runs ({(table['run_status'] == 'reused').sum()} reused); table in "
          f"{args.out}/sweep.csv, comparison in {args.out}/comparison.csv")


def cmd_report(args) -> None:
    from .html_report import ReportError, write_report

    try:
        print(write_report(Path(args.result)))
    except ReportError as exc:
        raise UsageError(str(exc)) from None


# -- parser -----------------------------------------------------------------------------------

def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="envelope", description=(
        "Goal-directed muscle control of the human jaw and its envelope of motion. Frame: x "
        "anterior, y left, z superior; mm."))
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="validate a config and summarise it")
    c.add_argument("config")
    c.set_defaults(func=cmd_check)
    s = sub.add_parser("simulate", help="one goal-directed movement")
    s.add_argument("--config", required=True)
    s.add_argument("--goal", nargs=3, type=float, required=True, metavar=("DX", "DY", "DZ"),
                   help="goal in mm from the rest incisor (x anterior, y left, z superior)")
    s.add_argument("--duration", type=float, default=0.5, help="seconds (default 0.5)")
    s.add_argument("--out", required=True)
    s.set_defaults(func=cmd_simulate)
    b = sub.add_parser("border", help="the five border movements")
    b.add_argument("--config", required=True)
    b.add_argument("--out", required=True)
    b.add_argument("--distance", type=float, default=60.0, help="goal distance in mm (60)")
    b.set_defaults(func=cmd_border)
    r = sub.add_parser("run", help="the envelope of motion: many border movements and a hull")
    r.add_argument("--config", required=True)
    r.add_argument("--directions", type=int, default=400)
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--out", default=None, help="default results/<config name>")
    r.add_argument("--distance", type=float, default=60.0, help="goal distance in mm (60)")
    r.add_argument("--duration", type=float, default=0.5, help="seconds per movement (0.5)")
    r.add_argument("--hull", choices=HULL_CHOICES, default="both")
    r.add_argument("--alpha", type=float, default=8.0, help="alpha-shape radius in mm (8)")
    r.add_argument("--backend", default="loky", help="loky (local processes) or dask")
    r.add_argument("--scheduler", default=None, help="dask scheduler address")
    r.set_defaults(func=cmd_run)
    c = sub.add_parser("compare", help="envelopes already computed, side by side")
    c.add_argument("results", nargs="+", metavar="RESULT_DIR", help="folders of envelope run")
    c.add_argument("--out", required=True)
    c.set_defaults(func=cmd_compare)
    w = sub.add_parser("sweep", help="one envelope per parameter value (or combination)")
    w.add_argument("--config", required=True)
    w.add_argument("--set", dest="axes", action="append", type=lambda t: ("set", t),
                   metavar="KEY=V1,V2", help="set a config value (dotted path), repeatable")
    w.add_argument("--scale", dest="axes", action="append", type=lambda t: ("scale", t),
                   metavar="KEY=F1,F2", help="multiply a config value, repeatable")
    w.add_argument("--directions", type=int, default=400)
    w.add_argument("--workers", type=int, default=2)
    w.add_argument("--distance", type=float, default=60.0, help="goal distance in mm (60)")
    w.add_argument("--duration", type=float, default=0.5, help="seconds per movement (0.5)")
    w.add_argument("--out", required=True)
    w.set_defaults(func=cmd_sweep)
    h = sub.add_parser("report", help="an HTML report of a result folder")
    h.add_argument("result", metavar="RESULT_DIR")
    h.set_defaults(func=cmd_report)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        args.func(args)
    except (ConfigError, RunError, UsageError, CompareError, SweepError) as exc:
        print(f"envelope {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"envelope {args.command}: interrupted; finished movements are kept, run the "
              "same command again to resume", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
