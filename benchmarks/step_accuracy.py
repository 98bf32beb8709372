"""How the integration step moves the envelope: `make bench-accuracy`.

Runs the envelope of a config (default configs/default.toml) with several steppings, each
``STEP``, ``STEP/SLOW_STEP@SPEED`` or ``STEP:ENVELOPE_STEP/SLOW_STEP@SPEED`` (ms, ms, mm/s:
``simulation.time_step_s``, ``envelope_time_step_s`` for the envelope's movements (the border
movements keep ``time_step_s``), and ``slow_time_step_s`` while the incisor and the hyoid move
slower than ``slow_speed_mm_per_s``),
with the same goals (``--directions`` over the sphere plus the midline circle, no refinement),
and compares each with the first as the reference: the stopping points of the directions
settled in both (median, 95th percentile and largest distance, mm), the alpha shape's volume
(%), and every clinical measure of the envelope and of the border movements (mm). Prints the
table with the wall time per movement per worker.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from envelope.analysis.clinical import MEASURE_DESCRIPTIONS
from envelope.api.runs import run_envelope
from envelope.config.loader import load_config, parse_config

XYZ = ["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]


def stepping(text: str) -> dict[str, float]:
    """``0.1``, ``0.1/0.5@20`` or ``0.1:0.2/0.5@50`` (ms, ms, mm/s) as the ``[simulation]``
    keys it sets: the step, after a colon the envelope movements' fast step (else the same),
    after the slash the slow step and its speed (else none)."""
    steps, _, rest = text.partition("/")
    step, _, envelope = steps.partition(":")
    slow, _, speed = (rest or f"{step}@1").partition("@")  # one step: the slow one the same
    return {"time_step_s": float(step) / 1000, "slow_time_step_s": float(slow) / 1000,
            "slow_speed_mm_per_s": float(speed),
            "envelope_time_step_s": float(envelope or step) / 1000}


def envelope_at(config: str, variant: str, directions: int, midline: int, workers: int,
                out: Path) -> tuple[pd.DataFrame, pd.DataFrame, float]:
    """(endpoints, metrics, wall time per movement per worker [s]) of the envelope with the
    stepping ``variant``."""
    raw = load_config(config).raw
    raw = {**raw, "simulation": {**raw["simulation"], **stepping(variant)}}
    stepped = parse_config(raw, f"{config} [stepping {variant}]")
    t0 = time.perf_counter()
    env = run_envelope(stepped, directions=directions, midline_directions=midline,
                       refine_tolerance_mm=0.0, workers=workers, out=out)
    wall = time.perf_counter() - t0
    ends = env.endpoints.set_index("direction_id")
    return ends, env.metrics.set_index("source"), wall * workers / len(ends)


def compare(ref: tuple, other: tuple) -> dict[str, float]:
    """How ``other`` differs from ``ref`` (each: endpoints, metrics, cost)."""
    (e0, m0, _), (e1, m1, cost) = ref, other
    both = e0.index.intersection(e1.index)
    settled = both[(e0.loc[both, "status"] == "stopped") & (e1.loc[both, "status"] == "stopped")]
    d = np.linalg.norm(e0.loc[settled, XYZ].to_numpy() - e1.loc[settled, XYZ].to_numpy(), axis=1)
    row = {"ms_per_movement": cost * 1000, "settled": int((e1["status"] == "stopped").sum()),
           "settled_in_both": len(settled), "stop_median_mm": float(np.median(d)),
           "stop_p95_mm": float(np.percentile(d, 95)), "stop_max_mm": float(d.max()),
           "volume_change_pct": 100 * float(m1.loc["envelope_alpha", "volume_cm3"]
                                            / m0.loc["envelope_alpha", "volume_cm3"] - 1)}
    for source, tag in (("envelope_alpha", "env"), ("border_movements", "border")):
        for name in MEASURE_DESCRIPTIONS:
            row[f"{tag}:{name}"] = float(m1.loc[source, name] - m0.loc[source, name])
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/default.toml")
    parser.add_argument("--steps-ms", default="0.05,0.1,0.2,0.1/0.5@10,0.1/0.5@30",
                        help="steppings, STEP or STEP/SLOW_STEP@SPEED (ms, ms, mm/s), the "
                             "first the reference")
    parser.add_argument("--directions", type=int, default=400)
    parser.add_argument("--midline-directions", type=int, default=72)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    variants = args.steps_ms.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        found = {v: envelope_at(args.config, v, args.directions, args.midline_directions,
                                args.workers, Path(tmp) / f"variant_{k}")
                 for k, v in enumerate(variants)}
    table = pd.DataFrame({f"{v} ms": compare(found[variants[0]], found[v]) for v in variants})
    with pd.option_context("display.width", 250, "display.float_format", "{:.3f}".format):
        print(f"{args.config}: {args.directions} directions + {args.midline_directions} "
              f"midline, no refinement; reference stepping {variants[0]} ms")
        print(table.to_string())


if __name__ == "__main__":
    main()
