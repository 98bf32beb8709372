"""Where can the lower incisor go, and what limits it: a 6-degree-of-freedom jaw model
(Koolstra & van Eijden 2001) driven by a linear-program muscle controller, its goal-directed
movements, and the envelope of motion meshed from hundreds of them.

Units and frame, as on the command line and in every output: positions in **mm**, as
displacements of the lower incisor from its rest position, in the skull frame **x anterior,
y left, z superior** (opening is negative z); angles in degrees; times in s; forces in N.

```python
import envelope as ev

jaw = ev.Jaw("configs/default.toml")
weak = ev.Jaw("configs/default.toml", scale={"muscles.lateral_pterygoid.max_force": 0.5})
m = jaw.simulate(goal_mm=(-4, 7, -16), duration_s=0.5)   # 4 mm back, 7 left, 16 down
m.status, m.final_incisor_mm, m.to_frame()               # trajectory.csv as a DataFrame
back = jaw.simulate(goal_mm=(0, 0, 0), start=m)          # continue: close again
border = jaw.border()                                    # border.csv as a DataFrame
jaw.bite_force("molar", "left", gape_mm=20).force_n      # largest bite force [N]

env = ev.run_envelope("configs/default.toml", directions=400, workers=2, out="results/x")
env.metrics, env.endpoints, env.mesh                     # DataFrames and a trimesh.Trimesh
env.landmarks, env.convergence                           # landmarks.csv, convergence.csv
ev.check_parameters("configs/default.toml")              # parameters.csv: each stated range
ev.run_envelope(weak.config, out="results/weak")         # any run on the changed jaw
ev.config_paths("configs/default.toml")                  # what --set, --scale, --vary take
ev.compare_envelopes([env, ev.load_result("results/cey")])   # comparison.csv as a DataFrame
ev.run_sweep("configs/default.toml", {"scale:muscles.all.max_force": [0.5, 1.0]},
             directions=100, out="results/sweep")        # sweep.csv as a DataFrame
pop = ev.run_population("configs/default.toml", {"muscles.all.max_force": "lognormal:0.25"},
                        samples=32, directions=100, out="results/pop")
pop.table, pop.summary, pop.sensitivity, pop.mesh(50)    # population.csv, ...
ev.load_reach_probability("results/pop").at([[0, 0, -20]])   # fraction reaching 20 mm down
force = ev.force_envelope("configs/default.toml", out="results/force", envelope=env)
force.gape, force.stops, force.polytope("molar", "left", 15)   # force_gape.csv, ...
ev.write_report(env)                                     # results/x/report.html
```

Each command line job has one function, which writes the same files when given ``out``:
``envelope check`` is :func:`check_config` (with ``--parameters``
:func:`check_parameters`), ``simulate`` :meth:`Jaw.simulate`, ``border``
:meth:`Jaw.border`, ``run`` :func:`run_envelope`, ``compare`` :func:`compare_envelopes`,
``sweep`` :func:`run_sweep`, ``population`` :func:`run_population`, ``force``
:func:`force_envelope` (one bite: :meth:`Jaw.bite_force`), ``report`` :func:`write_report`.
Input the tool cannot mean (a goal farther than 200 mm, or one in metres; a negative duration;
a folder that cannot be written) raises :class:`InputError`, a ``ValueError`` naming the
argument, before anything is computed; a bad config raises :class:`ConfigError`.

The first movement after installing compiles the model (a minute or two, once; numba caches
it): when preparing the first movement of a process takes longer than a few seconds, the
library logs ``compiling the model (first run only, a minute or two)`` at INFO level on the
``envelope`` logger; it never prints.
"""

import importlib
import logging

from .files import package_version

__all__ = ["Jaw", "Movement", "BiteForce", "Envelope", "Population", "ForceEnvelope",
           "ReachProbability", "InputError", "ConfigError", "load_config", "check_config",
           "config_paths", "change_config",
           "check_parameters", "run_envelope", "load_result", "compare_envelopes", "run_sweep",
           "run_population", "force_envelope", "load_reach_probability", "write_report",
           "__version__"]

logging.getLogger(__name__).addHandler(logging.NullHandler())  # the CLI shows warnings

__version__ = package_version()


def __getattr__(name: str):
    """The public API, imported on first use (:mod:`envelope.api`): a worker process that
    only runs movements, or ``envelope check``, does not import the figures and studies."""
    if name in __all__:
        value = getattr(importlib.import_module(".api", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public API only (the stage subpackages are importable, but not the front door)."""
    return sorted(__all__)
