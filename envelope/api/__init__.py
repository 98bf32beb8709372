"""The Python API, in the units of the command line and the outputs: mm, degrees, seconds.

The public names (``envelope.__all__``) are re-exported by the package: ``import envelope as
ev``, then ``ev.Jaw``, ``ev.run_envelope``, ... They wrap the SI internals
(:func:`envelope.control.movement.simulate` takes metres) and check their input first: a value
the tool cannot mean (a goal 16 m away, a goal in metres, a negative duration) raises
:class:`InputError` naming the argument, before anything is computed or written. The command
line checks its arguments with the same ranges and helpers (:mod:`envelope.api.checks`), under
its flags' names. One jaw: :mod:`envelope.api.jaw`; result folders as objects:
:mod:`envelope.api.results`; runs over many movements: :mod:`envelope.api.runs`; bite forces:
:mod:`envelope.api.force`.
"""

import importlib

#: each public name -> the module it is defined in (imported on first use of one of its names)
_HOME = {"ReachProbability": "..analysis.reach", "load_reach_probability": "..analysis.reach",
         "load_config": "..config.loader", "ConfigError": "..config.schema",
         "InputError": ".checks", "BiteForce": ".force", "force_envelope": ".force",
         **dict.fromkeys(("Jaw", "Movement", "change_config", "check_config", "config_paths"),
                         ".jaw"),
         **dict.fromkeys(("Envelope", "ForceEnvelope", "Population"), ".results"),
         **dict.fromkeys(("check_parameters", "compare_envelopes", "load_result",
                          "plan_population", "run_envelope", "run_population", "run_sweep",
                          "write_report"), ".runs")}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    """A public name, imported from its module on first use (``envelope.api.checks`` alone,
    as the command line's parser needs it, imports no figures or studies)."""
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOME[name], __name__), name)
    globals()[name] = value
    return value
