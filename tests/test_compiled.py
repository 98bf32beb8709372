"""Every compiled kernel of the model and the controller is compiled as envelope.compiled.jit
compiles it: cached on disk and with numpy's error model. A plain ``numba.njit`` would keep
Python's error model, whose raising branches beside every division cost the movement loop 12 %
although never taken (docs/validation.md), and silently so: this is what notices."""

from __future__ import annotations

import importlib
import pkgutil

import numpy as np
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher

import envelope.control
import envelope.model
from envelope.model.rigid import inverse3_into


def _kernels() -> dict[str, CPUDispatcher]:
    """The compiled functions defined in envelope/model/ and envelope/control/, by name."""
    found = {}
    for package in (envelope.model, envelope.control):
        for info in pkgutil.iter_modules(package.__path__):
            module = importlib.import_module(f"{package.__name__}.{info.name}")
            for name, obj in vars(module).items():
                if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == module.__name__:
                    found[f"{module.__name__}.{name}"] = obj
    return found


def test_every_kernel_is_cached_with_numpys_error_model():
    kernels = _kernels()
    assert len(kernels) >= 60  # 70 when written: the scan finds them
    wrong = [name for name, d in kernels.items()
             if d.targetoptions.get("error_model") != "numpy"
             or isinstance(d._cache, NullCache)]  # noqa: SLF001 (where numba keeps it)
    assert wrong == []


def test_a_division_by_zero_gives_nan_not_an_exception():
    """numpy's error model, as envelope.compiled says: the inverse of a singular matrix by its
    adjugate divides by a zero determinant and gives NaN (the movement's divergence guard
    reports a non-finite state), where Python's model raised ZeroDivisionError."""
    out = np.zeros((3, 3))
    inverse3_into(np.zeros((3, 3)), out)
    assert np.all(np.isnan(out))
