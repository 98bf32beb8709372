"""Compile part of the model into numba's cache (``python tests/warm_cache.py loop|python``):
conftest.py runs both parts at once, in two processes, before the test processes start.

``loop``: the movement loop (envelope.control.movement.prepare), about two minutes cold.
``python``: the compiled functions that are called from Python, each its own compilation (the
movement loop has them inlined): the dynamics' at rest, the least effort that holds a posture
(the border table's statics and interior point), the control LP's and the simplex's entry
points as the tests call them; about as long. From a warm cache each part takes its imports
and a second."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from envelope.config.loader import load_config
from envelope.model.jaw import JawModel

PARTS = ("loop", "python")


def _python_entry_points(jaw: JawModel) -> None:
    from envelope.analysis.statics import holding_at
    from envelope.control import lp, simplex
    from envelope.model.dynamics import evaluate

    state = jaw.settle_rest()
    holding_at(jaw.kernel, state)
    out, x = jaw.workspace(), state.arrays()
    evaluate(jaw.kernel, x, out)
    params = lp.control_params(jaw)
    goal_m = jaw.snapshot(state).incisor + np.array([0.0, 0.0, -0.06])
    cols, fixed, W, _, _ = lp.control_problem(jaw.kernel, x, jaw.incisor_body, goal_m, params,
                                              out)
    lp.choose(params, jaw.kernel, cols, fixed, W, out)
    c, G, h, upper = lp.unilateral_rows(jaw.kernel, out, cols, fixed, W,
                                        lp.element_kinds(len(jaw.ligament_names)),
                                        jaw.config.controller.effort_weight)
    simplex.solve(c, G, h, upper)


def warm(part: str) -> None:
    jaw = JawModel(load_config(Path(__file__).resolve().parents[1] / "configs" / "default.toml"))
    if part == "loop":
        from envelope.control.movement import prepare

        prepare(jaw)
    else:
        _python_entry_points(jaw)


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in PARTS:
        sys.exit(f"usage: python {sys.argv[0]} {'|'.join(PARTS)}")
    warm(sys.argv[1])
