"""Speed of the model, one movement and an envelope (run with `make bench`).

Prints: the cost of one right-hand-side evaluation and of one integration step, the median
wall time of a 0.5 s movement (feasible and border goals, and opening with the mobile hyoid),
movements per second per core, and
the wall time and parallel efficiency of a 400-direction envelope on 1 and 2 workers.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from envelope.config import load_config
from envelope.explore import RunSettings, run_envelope
from envelope.model.dynamics import advance, evaluate
from envelope.model.jaw import JawModel, Outputs
from envelope.model.rigid import quat_to_matrix
from envelope.simulate import simulate


def per_call(fn, n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def main(directions: int = 400) -> None:
    cfg = load_config("configs/default.toml")
    jaw = JawModel(cfg)
    s = jaw.rest_state()
    out = Outputs(jaw.n_muscles, len(jaw.ligament_names))
    R = quat_to_matrix(s.q)
    n = 20000
    call = per_call(lambda: evaluate(jaw.kernel, s.p, R, s.v, s.w, s.a, s.hyoid, *out.args()),
                    2000)
    st = per_call(lambda: advance(jaw.kernel, s.p.copy(), s.q.copy(), s.v.copy(), s.w.copy(),
                                  s.a.copy(), s.hyoid.copy(), jaw.tone, 1e-4, n, False,
                                  *out.args()), 3) / n
    print(f"right-hand side called from Python (24 muscles, 5 contacts, 4 walls, "
          f"{len(jaw.ligament_names)} ligaments): {call * 1e6:.1f} us per call, most of it "
          "dispatch")
    print(f"linearly implicit step inside the compiled loop (evaluation + solve): "
          f"{st * 1e6:.2f} us per 0.1 ms step")
    mobile = JawModel(load_config("configs/mobile_hyoid.toml"))
    for label, goal, model in (("feasible (-4, 7, -16) mm", (-4, 7, -16), jaw),
                               ("opening", (0, 0, -60), jaw),
                               ("laterodeviation", (0, 60, 0), jaw),
                               ("opening, mobile hyoid", (0, 0, -60), mobile)):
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
            run_envelope(cfg, settings, Path(tmp), workers=workers)
            walls[workers] = time.perf_counter() - t0
        print(f"{directions}-direction envelope on {workers} worker(s): {walls[workers]:.1f} s "
              f"({directions / walls[workers] / workers:.1f} movements/s/core)")
    print(f"parallel efficiency 2 vs 1 workers: {walls[1] / (2 * walls[2]):.2f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 400)
