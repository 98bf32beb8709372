"""How the model's and the controller's kernels are compiled (numba)."""

from __future__ import annotations

from numba import njit


def jit(fn=None, **options):
    """numba's ``njit`` as every kernel of the model and the controller takes it (``@jit`` or
    ``@jit(inline="always")``): cached beside its source, so that the next process loads the
    compiled code instead of compiling it, and with numpy's error model, in which a float
    division by zero gives inf or NaN (which the movement's divergence guard reports) instead of
    raising ZeroDivisionError. Python's error model keeps a path that raises beside every
    division, and those paths cost the kernels even where never taken: the control LP's setup
    took 2.7 us a control instant instead of 0.3, an envelope movement 12 % more (issue 22,
    docs/validation.md; the results are the same bit for bit). The analysis' interior-point
    solver keeps Python's model: it catches ZeroDivisionError to report a singular system."""
    decorate = njit(cache=True, error_model="numpy", **options)
    return decorate if fn is None else decorate(fn)
