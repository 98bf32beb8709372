"""The ``envelope`` command: check, simulate, border, run.

Errors in the input (config, arguments, results folders) end with one line on stderr naming the
problem and exit status 2; an interrupted run keeps what it finished and says how to resume.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from . import export, report
from .border import border_extents, border_table, run_border
from .config import ConfigError, JawConfig, load_config
from .explore import RunError, RunSettings, is_valid, run_envelope, run_key
from .model.jaw import JawModel
from .simulate import simulate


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


def write_movement(m, out: Path, cfg: JawConfig) -> dict:
    """The outputs of one movement in ``out``: trajectory.csv, summary.json, figures."""
    out.mkdir(parents=True, exist_ok=True)
    export.write_csv(out / "trajectory.csv", export.trajectory_frame(m))
    summ = export.summary(m)
    summ.update(config=cfg.path, config_hash=cfg.hash, versions=export.versions())
    export.write_json(out / "summary.json", summ)
    report.plot_paths(m, out / "paths")
    report.plot_activations(m, out / "activations")
    return summ


def cmd_simulate(args) -> None:
    goal = _finite("--goal", args.goal)
    duration = _positive("--duration", args.duration)
    cfg = load_config(args.config)
    jaw = JawModel(cfg)
    m = simulate(jaw, goal / 1000.0, duration)
    summ = write_movement(m, Path(args.out), cfg)
    d = summ["final_displacement_mm"]
    print(f"{summ['status']}: incisor at ({d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f}) mm, "
          f"{summ['distance_to_goal_mm']:.2f} mm from the goal; outputs in {args.out}")


def run_border_outputs(jaw: JawModel, out: Path, distance_mm: float,
                       subfolders: bool = True) -> pd.DataFrame:
    """The five border movements into ``out``: border.csv, bar figures, optionally each
    movement's own outputs in a subfolder."""
    movements = run_border(jaw, distance_mm)
    table = border_table(movements)
    out.mkdir(parents=True, exist_ok=True)
    export.write_csv(out / "border.csv", table)
    fmax = jaw.kernel.muscle_max_force
    for name, m in movements.items():
        report.plot_border_bars(m, fmax, out / f"bars_{name}", f"{name}: end of movement")
        if subfolders:
            write_movement(m, out / name, jaw.config)
    return table


def cmd_border(args) -> None:
    cfg = load_config(args.config)
    table = run_border_outputs(JawModel(cfg), Path(args.out), args.distance)
    for _, r in table.iterrows():
        print(f"  {r['movement']:<22} {r['excursion_mm']:6.1f} mm  ({r['status']})")
    print(f"border movements in {args.out}/border.csv")


def cmd_run(args) -> None:
    from . import hull

    if args.directions is None or args.directions < 4:
        raise UsageError(f"--directions: expected an integer >= 4, got {args.directions}")
    cfg = load_config(args.config)
    settings = RunSettings(args.directions, args.distance, args.duration)
    out = Path(args.out) if args.out else Path("results") / cfg.name
    started = export.now()
    bar = _progress(settings.directions)
    try:
        rows = run_envelope(cfg, settings, out, args.workers, args.backend, args.scheduler,
                            bar.update_to)
    finally:
        bar.close()
    endpoints = pd.DataFrame(rows)
    export.write_csv(out / "endpoints.csv", endpoints)
    ok = endpoints[[is_valid(r) for r in rows]]
    points = ok[["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]].to_numpy()
    methods = [hull.HullMethod(m) for m in (("alpha", "convex") if args.hull == "both"
                                            else (args.hull,))]
    metric_rows, meshes = [], {}
    for method in methods:
        mesh = hull.envelope_mesh(points, method, args.alpha)
        meshes[method] = mesh
        mesh.export(out / f"envelope_{method.value}.stl")
        metric_rows.append({"source": f"envelope_{method.value}", **hull.metrics(mesh)})
    primary = methods[0]
    shutil.copyfile(out / f"envelope_{primary.value}.stl", out / "envelope.stl")
    btable = run_border_outputs(JawModel(cfg), out / "border", args.distance, subfolders=False)
    metric_rows.append({"source": "border_movements", **border_extents(btable)})
    metrics = pd.DataFrame(metric_rows)
    export.write_csv(out / "metrics.csv", metrics)
    extents = metric_rows[0]
    hull.plot_posselt(points, meshes[primary], out / "posselt",
                      f"{cfg.name}: {len(points)} stopping points, {primary.value} hull", extents)
    export.write_json(out / "manifest.json", {
        "config": cfg.path, "config_name": cfg.name, "config_hash": cfg.hash,
        "run_key": run_key(cfg, settings), "settings": asdict(settings),
        "hull": {"methods": [m.value for m in methods], "primary": primary.value,
                 "alpha_mm": args.alpha,
                 "alpha_used_mm": meshes[primary].metadata.get("alpha_mm")},
        "frame": "skull: x anterior, y left, z superior; mm, displacement of the lower "
                 "incisor from rest",
        "workers": args.workers, "backend": args.backend, "started": started,
        "finished": export.now(), "directions": len(rows), "done": int(len(ok)),
        "failed": int(len(rows) - len(ok)), "versions": export.versions(),
    })
    print(f"envelope of {cfg.name}: {len(ok)}/{len(rows)} movements used, volume "
          f"{extents['volume_cm3']:.2f} cm3; STL: {out / 'envelope.stl'}")


def _progress(total: int):
    from tqdm import tqdm

    bar = tqdm(total=total, unit="movement", dynamic_ncols=True, file=sys.stderr)

    def update_to(done: int, total_: int, failed: int) -> None:
        bar.n = done
        bar.set_postfix(failed=failed, refresh=False)
        bar.refresh()

    bar.update_to = update_to
    return bar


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
    r.add_argument("--hull", choices=("alpha", "convex", "both"), default="both")
    r.add_argument("--alpha", type=float, default=8.0, help="alpha-shape radius in mm (8)")
    r.add_argument("--backend", default="loky", help="loky (local processes) or dask")
    r.add_argument("--scheduler", default=None, help="dask scheduler address")
    r.set_defaults(func=cmd_run)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        args.func(args)
    except (ConfigError, RunError, UsageError) as exc:
        print(f"envelope {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"envelope {args.command}: interrupted; finished movements are kept, run the "
              "same command again to resume", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
