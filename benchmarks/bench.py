"""Speed of the model, one movement and an envelope (run with `make bench`).

Prints: the cost of one right-hand-side evaluation and of one integration step (the 2001
jaw, koolstra2001.toml), the median wall time of a 0.5 s movement (feasible and border goals of
the 2001 jaw; opening and laterotrusion of the default jaw, with its mobile hyoid), movements
per second per core, the wall time and parallel efficiency of a 400-direction envelope on 1 and
2 workers, the wall time of a 10-sample x 100-direction population on 2 workers (its movements
and its samples' result folders apart), with the cost per envelope movement and its ratio to
the 60 ms of issue 14 ("today", before the faster movement), and `make envelope` of the
default against the 2001 jaw (issue 23: at most 1.5 x); issue 22's: the default's envelope
movement at 0.1 ms, with the slow step and with the envelope's step, a plain run's cost per movement (the difference of a
200- and a 400-direction run), its whole-run parallel efficiency (in one process, and from the
shell as the issue measured it, with the core-seconds the two-worker command leaves idle, its
CPU beyond the one-worker command's and the bound that a fresh process's first movement sets)
and the time after its last movement; the force envelope of issue 24: a force-gape curve, the least effort per movement
and the force measures per envelope against what they add to `make envelope`, and the vertical
capacity at every stopping point of a 400-direction envelope.
"""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from envelope.analysis.bite import force_measures
from envelope.analysis.statics import movement_holding
from envelope.api import force_envelope, run_envelope, run_population
from envelope.config.loader import load_config
from envelope.explore.run import run_directions
from envelope.explore.settings import RunSettings
from envelope.model.dynamics import advance, evaluate
from envelope.model.jaw import JawModel
from envelope.control.movement import simulate


def per_call(fn, n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


#: cost of one 0.5 s envelope movement when issue 14 was written [ms]
TODAY_MS = 60.0
#: the population of the benchmark: PCSA spread as in the architecture data (20-35 % CV,
#: ../shared/data/literature/architecture.csv) and the eminence slope +-5 deg
POPULATION_VARY = {"muscles.all.max_force": "lognormal:0.25",
                   "joint.profile_slope[2]": "normal:5deg"}


def population_case(samples: int = 10, directions: int = 100, workers: int = 2) -> None:
    """Print the wall time of a population, its two phases, and the cost per movement."""
    marks = {}

    def moved(done: int, total: int, failed: int) -> None:
        if done == total:
            marks["movements"] = time.perf_counter()

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        pop = run_population("configs/default.toml", POPULATION_VARY, samples=samples,
                             directions=directions, out=Path(tmp) / "pop", workers=workers,
                             progress=moved)
        wall = time.perf_counter() - t0
        n = pop.manifest["computed_movements"]
    moving = marks["movements"] - t0
    per_movement_ms = moving * workers / n * 1000
    print(f"population of {samples} samples x {directions} directions on {workers} workers: "
          f"{wall:.1f} s ({moving:.1f} s the {n} movements, {wall - moving:.1f} s the samples' "
          "result folders and the population's outputs)")
    print(f"cost per envelope movement in the population: {per_movement_ms:.1f} ms per core, "
          f"{TODAY_MS / per_movement_ms:.2f}x faster than the {TODAY_MS:.0f} ms of issue 14; "
          f"whole population {wall * workers / n * 1000:.1f} ms per movement per core")


def make_envelope_case(directions: int = 400, workers: int = 2) -> None:
    """Issue 23: `make envelope` runs the default jaw (mobile hyoid, 34 muscles) within 1.5 x
    the time of the 2001 jaw it replaced (koolstra2001.toml), both as `envelope run` does."""
    from envelope.api.runs import run_envelope

    walls = {}
    for name in ("koolstra2001", "default"):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            env = run_envelope(f"configs/{name}.toml", directions=directions, workers=workers,
                               out=Path(tmp) / name)
            walls[name] = time.perf_counter() - t0
        print(f"make envelope of {name}: {walls[name]:.1f} s ({env.manifest['directions']} "
              f"movements on {workers} workers)")
    print(f"the default against the 2001 jaw: {walls['default'] / walls['koolstra2001']:.2f} x "
          "(target <= 1.5)")


def force_case(workers: int = 2) -> None:
    """Print the speed targets of issue 24 (the force envelope)."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        force_envelope("configs/default.toml", out=Path(tmp) / "curve", sides="left,right",
                       gapes_mm="0:45:2.5", directions=0, polytope_gapes_mm="", workers=1)
        print(f"force-gape curve, 4 teeth x 2 sides x 19 gapes along the occlusal normal "
              f"(held postures, LPs, table, figure; 1 process): "
              f"{time.perf_counter() - t0:.1f} s (target < 10 s)")
    for path in ("configs/koolstra2001.toml", "configs/default.toml"):
        jaw = JawModel(load_config(path))
        ends = [simulate(jaw, np.array(g, float) / 1000) for g in
                ((0, 0, -60), (60, 0, 0), (0, 60, 0), (-60, 0, 0), (30, 30, -30))]
        movement_holding(ends[0], jaw.kernel)
        t0 = time.perf_counter()
        for _ in range(20):
            for m in ends:
                movement_holding(m, jaw.kernel)
        hold = (time.perf_counter() - t0) / (20 * len(ends))
        t0 = time.perf_counter()
        for _ in range(3):
            simulate(jaw, np.array([0.0, 0.06, 0.0]))
        move = (time.perf_counter() - t0) / 3
        t0 = time.perf_counter()
        force_measures(jaw, ends[0], 2.5)
        measures = time.perf_counter() - t0
        print(f"{jaw.config.name}: least effort {hold * 1000:.2f} ms per movement "
              f"({100 * hold / move:.1f} % of a laterotrusion movement's {move * 1000:.0f} ms); "
              f"force measures {measures:.2f} s per envelope")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        env = run_envelope("configs/default.toml", directions=400, midline_directions=0,
                           refine_tolerance_mm=0.0, workers=workers, out=Path(tmp) / "env")
        made = time.perf_counter() - t0
        t0 = time.perf_counter()
        out = force_envelope("configs/default.toml", out=Path(tmp) / "force", envelope=env,
                             teeth="incisor,molar", sides="left,right", gapes_mm="0",
                             directions=0, polytope_gapes_mm="", workers=workers)
        print(f"vertical capacity (incisor, molar left and right) at the "
              f"{out.manifest['envelope']['settled_stops']} settled stopping points of a "
              f"400-direction envelope on {workers} workers: {time.perf_counter() - t0:.1f} s "
              f"(target < 60 s; the envelope itself {made:.1f} s)")


def stepping_case(count: int = 40) -> None:
    """Issue 22: the default jaw's envelope movement (goals over the sphere, ending when they
    settle, stepped as an envelope run steps them) with the 0.1 ms step throughout, with the
    slow step (0.5 ms while slow, 0.1 ms else: how a border movement is stepped) and with the
    config's envelope stepping (0.2 ms when fast); the movements interleaved, best of three."""
    from envelope.config.loader import parse_config
    from envelope.explore.directions import directions as sphere

    cfg = load_config("configs/default.toml")
    sim = cfg.raw["simulation"]
    fine = parse_config({**cfg.raw, "simulation": {**sim, "slow_time_step_s": 1e-4,
                                                    "envelope_time_step_s": 1e-4}}, "0.1 ms")
    slow = parse_config({**cfg.raw, "simulation": {**sim, "envelope_time_step_s": 1e-4}},
                        "0.1 ms, 0.5 ms while slow")
    goals = sphere(count) * 0.06
    cases = {"0.1 ms throughout": JawModel(fine), "0.5 ms while slow": JawModel(slow),
             "the config's envelope stepping": JawModel(cfg)}
    costs = dict.fromkeys(cases, np.inf)
    for jaw in cases.values():
        simulate(jaw, goals[0])
    for _ in range(3):
        for label, jaw in cases.items():
            step = jaw.config.simulation.envelope_time_step_s
            t0 = time.perf_counter()
            for g in goals:
                simulate(jaw, g, time_step_s=step)
            costs[label] = min(costs[label], (time.perf_counter() - t0) / count)
    for label, cost in costs.items():
        print(f"default jaw, {count} envelope movements over the sphere, {label}: "
              f"{cost * 1000:.1f} ms per movement (target <= 25 ms), "
              f"{cost / costs['0.1 ms throughout']:.2f} x 0.1 ms throughout")


def run_case(workers: int = 2) -> None:
    """Issue 22: a plain run of the default jaw (no midline goals, no refinement): the cost per
    envelope movement per core as the difference of a 200- and a 400-direction run, the
    whole-run parallel efficiency at 200 directions (1 worker over twice 2 workers) and the
    time after the last movement (the hulls, tables and figures), each after a first run that
    started the workers (a process's first run also starts its pool: see :func:`shell_case`)."""
    from envelope.api.runs import run_envelope

    def timed(directions: int, n: int) -> tuple[float, float]:
        last = {}

        def moved(done: int, total: int, failed: int) -> None:
            last["t"] = time.perf_counter()

        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_envelope("configs/default.toml", directions=directions, midline_directions=0,
                         refine_tolerance_mm=0.0, workers=n, out=Path(tmp) / "run",
                         progress=moved)
            end = time.perf_counter()
        return end - t0, end - last["t"]

    timed(40, workers)  # the workers started and their model loaded, as in every run after
    (w200, after), (w400, _) = timed(200, workers), timed(400, workers)
    one, _ = timed(200, 1)
    print(f"plain run on {workers} workers: 200 directions {w200:.1f} s, 400 {w400:.1f} s: "
          f"{(w400 - w200) * workers / 200 * 1000:.1f} ms per envelope movement per core "
          "(target <= 25)")
    print(f"whole-run parallel efficiency at 200 directions: {one:.1f} s on 1 worker, "
          f"{w200:.1f} s on {workers}: {one / (workers * w200):.2f} (target >= 0.85); "
          f"after the last movement {after:.1f} s (target <= 2 s)")


#: what a worker needs before its first movement, as a fresh process: the movements' code
#: imported and the compiled model loaded from numba's cache
FIRST_MOVEMENT = ("from envelope.config.loader import load_config; "
                  "from envelope.control.movement import prepare; "
                  "import envelope.explore.run; from envelope.model.jaw import JawModel; "
                  "prepare(JawModel(load_config('configs/default.toml')))")


def _command(args: list[str]) -> tuple[float, float]:
    """Wall time [s] and CPU time [s] (its own and its workers') of a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, *args], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def shell_case(workers: int = 2, pairs: int = 3) -> None:
    """Issue 22's whole-run parallel efficiency as the issue measured it: the same plain
    200-direction run of the default jaw as a user's command from the shell, each a fresh
    process (1 worker: everything in the command's process; 2: the command also forks its
    pool once it has the compiled model), after one command that fills the caches; ``pairs``
    pairs of the two, one after the other (the machine's speed drifts), and their median.

    Where it goes: with T1 the one-worker command's wall time (about its CPU time), T2 and C2
    the two-worker command's wall and CPU time, the efficiency T1 / (2 T2) is T1 / (T1 + idle
    + extra), with idle = 2 T2 - C2 the core-seconds the two-worker command leaves unused
    (most of it the start before the fork, one core busy) and extra = C2 - T1 the CPU it
    spends beyond the one-worker command (the workers' copies of the pages they write, the
    figures' caches built once per worker, the jobs sent and received). No start can leave
    less idle than the fresh process that imports the movements' code and loads the compiled
    model (:data:`FIRST_MOVEMENT`): the printed bound is T1 / (T1 + that time)."""

    def run(n: int, out: Path) -> tuple[float, float]:
        return _command(["-m", "envelope.cli", "run", "--config", "configs/default.toml",
                         "--directions", "200", "--midline-directions", "0",
                         "--refine-tolerance-mm", "0", "--workers", str(n), "--out", str(out)])

    with tempfile.TemporaryDirectory() as tmp:
        run(workers, Path(tmp) / "first")
        times = [(run(1, Path(tmp) / f"one{k}"), run(workers, Path(tmp) / f"many{k}"),
                  _command(["-c", FIRST_MOVEMENT])) for k in range(pairs)]
    shown = ", ".join(f"{one:.1f} / {many:.1f} s" for (one, _), (many, _), _ in times)
    median = statistics.median(one / (workers * many) for (one, _), (many, _), _ in times)
    idle = statistics.median(workers * many - cpu for _, (many, cpu), _ in times)
    extra = statistics.median(cpu - one_cpu for (_, one_cpu), (_, cpu), _ in times)
    first = statistics.median(wall for _, _, (wall, _) in times)
    bound = statistics.median(one / (one + start) for (one, _), _, (start, _) in times)
    print(f"the same from the shell, each command a fresh process, on 1 / {workers} workers: "
          f"{shown}: median {median:.2f} (target >= 0.85); {idle:.1f} core-s idle and "
          f"{extra:.1f} s of CPU beyond one worker's; a fresh process reaches its first "
          f"movement in {first:.2f} s: at most {bound:.2f} with nothing else idle and no "
          "extra CPU")


def main(directions: int = 400) -> None:
    cfg = load_config("configs/koolstra2001.toml")  # the kernel figures: the 2001 jaw
    jaw = JawModel(cfg)
    s = jaw.settle_rest()
    ws = jaw.workspace()
    n = 20000
    call = per_call(lambda: evaluate(jaw.kernel, s.arrays(), ws), 2000)
    st = per_call(lambda: advance(jaw.kernel, s.copy().arrays(), jaw.tone, 1e-4, n, False, ws),
                  3) / n
    print(f"right-hand side called from Python (24 muscles, 5 contacts, 4 walls, "
          f"{len(jaw.ligament_names)} ligaments): {call * 1e6:.1f} us per call, most of it "
          "dispatch")
    print(f"linearly implicit step inside the compiled loop (evaluation + solve): "
          f"{st * 1e6:.2f} us per 0.1 ms step")
    mobile = JawModel(load_config("configs/default.toml"))
    for label, goal, model in (("feasible (-4, 7, -16) mm", (-4, 7, -16), jaw),
                               ("opening", (0, 0, -60), jaw),
                               ("laterotrusion", (0, 60, 0), jaw),
                               ("opening, the default jaw (mobile hyoid)", (0, 0, -60), mobile),
                               ("laterotrusion, the default jaw", (0, 60, 0), mobile)):
        g = np.array(goal, float) / 1000
        simulate(model, g)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            simulate(model, g, stop_early=False)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        print(f"0.5 s movement, {label}: median {med * 1000:.0f} ms "
              f"({0.5 / med:.1f}x real time, {1 / med:.1f} movements/s/core)")
    settings = RunSettings(directions=directions)
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_directions(cfg, settings, Path(tmp), workers=workers)
            walls[workers] = time.perf_counter() - t0
        print(f"{directions}-direction envelope on {workers} worker(s): {walls[workers]:.1f} s "
              f"({directions / walls[workers] / workers:.1f} movements/s/core)")
    print(f"parallel efficiency 2 vs 1 workers: {walls[1] / (2 * walls[2]):.2f}")
    stepping_case()
    run_case()
    shell_case()
    population_case()
    make_envelope_case(directions)
    force_case()


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 400)
