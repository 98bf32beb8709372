"""Which varied parameter moves which measure: Sobol' indices of a Saltelli design, rank
correlations of any other.

Pure functions over arrays. Sobol' indices (Saltelli et al. 2010, Comput Phys Commun
181:259, table 2): for blocks A, AB_i, B of the design (:mod:`envelope.studies.sampling`), outputs
centred and scaled by their mean and SD over every sample (as SALib does; the estimators are
not shift-invariant at finite N), variance V of [f(A), f(B)]:

- first order ``S_i = mean(f(B) (f(AB_i) - f(A))) / V`` (Saltelli 2010);
- total ``ST_i = mean((f(A) - f(AB_i))^2) / (2 V)`` (Jansen 1999);

with percentile bootstrap confidence intervals over the N base rows. Rank correlations:
Spearman's rho of each parameter with the measure, with a Fisher-z interval of standard
error sqrt(1.06 / (n - 3)) (Fieller, Hartley & Pearson 1957, Biometrika 44:470). Samples
whose measure is missing (a failed sample) are left out: a Saltelli block with any missing
sample is dropped whole.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.special import ndtri

from .sampling import Design

CONFIDENCE = 0.95
RESAMPLES = 1000  # bootstrap resamples: the interval ends move by < 0.01 beyond 1000
#: sensitivity.csv columns besides the measure and the parameter, per design
SOBOL_COLUMNS = {
    "first_order": "first-order Sobol' index S1 (Saltelli 2010 estimator): share of the "
                   "measure's variance from this parameter alone, 0-1",
    "first_order_low": f"lower end of the {CONFIDENCE:.0%} bootstrap interval of S1",
    "first_order_high": f"upper end of the {CONFIDENCE:.0%} bootstrap interval of S1",
    "total": "total Sobol' index ST (Jansen 1999 estimator): share of the variance from this "
             "parameter with all its interactions, 0-1",
    "total_low": f"lower end of the {CONFIDENCE:.0%} bootstrap interval of ST",
    "total_high": f"upper end of the {CONFIDENCE:.0%} bootstrap interval of ST",
}
RANK_COLUMNS = {
    "rank_correlation": "Spearman rank correlation of the measure with the parameter, -1 to 1",
    "rank_correlation_low": f"lower end of its {CONFIDENCE:.0%} interval (Fisher z, SE "
                            "sqrt(1.06/(n-3)))",
    "rank_correlation_high": f"upper end of its {CONFIDENCE:.0%} interval",
}
COMMON_COLUMNS = {
    "measure": "the measure (a population.csv column)",
    "parameter": "the varied parameter (a population.csv column)",
    "method": "sobol (Saltelli design) or spearman (any other design)",
    "samples_used": "samples with this measure that entered the estimate",
}


def _sobol(y: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(S1, ST) of each of k parameters from ``y`` of shape (..., N, k + 2)."""
    a, ab, b = y[..., 0], y[..., 1:-1], y[..., -1]
    var = np.var(np.concatenate([a, b], axis=-1), axis=-1)[..., None]
    with np.errstate(invalid="ignore", divide="ignore"):
        s1 = np.mean(b[..., None] * (ab - a[..., None]), axis=-2) / var
        st = 0.5 * np.mean((a[..., None] - ab) ** 2, axis=-2) / var
    return s1, st


def sobol_indices(y: np.ndarray, k: int, seed: int = 0, resamples: int = RESAMPLES,
                  confidence: float = CONFIDENCE) -> dict[str, np.ndarray | int]:
    """First-order and total Sobol' indices of ``y`` (one output per sample of a Saltelli
    design of k parameters, in its row order) with bootstrap intervals: arrays (k,) of
    ``first_order``, ``total`` and their ``_low``/``_high`` ends, and ``samples_used``."""
    blocks = np.asarray(y, dtype=float).reshape(-1, k + 2)
    blocks = blocks[np.all(np.isfinite(blocks), axis=1)]
    out: dict[str, np.ndarray | int] = {"samples_used": blocks.size}
    if len(blocks) < 2 or np.std(blocks) == 0:
        nan = np.full(k, np.nan)
        return {**out, **{c: nan for c in SOBOL_COLUMNS}}
    z = (blocks - blocks.mean()) / blocks.std()
    s1, st = _sobol(z, k)
    picks = np.random.default_rng(seed).integers(0, len(z), (resamples, len(z)))
    s1_b, st_b = _sobol(z[picks], k)
    tail = 100 * (1 - confidence) / 2
    out.update(first_order=s1, total=st)
    for name, boot in (("first_order", s1_b), ("total", st_b)):
        out[f"{name}_low"], out[f"{name}_high"] = np.nanpercentile(boot, [tail, 100 - tail],
                                                                   axis=0)
    return out


def rank_correlation(x: np.ndarray, y: np.ndarray,
                     confidence: float = CONFIDENCE) -> tuple[float, float, float, int]:
    """Spearman's rho of ``x`` with ``y`` over the samples where both are finite, its interval
    ends, and the sample count (NaN where rho is undefined: a constant, or n < 4)."""
    from scipy.stats import spearmanr  # half a second to import: not for every command

    ok = np.isfinite(x) & np.isfinite(y)
    n = int(ok.sum())
    if n < 4 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return np.nan, np.nan, np.nan, n
    rho = float(spearmanr(x[ok], y[ok]).statistic)
    half = ndtri(0.5 + confidence / 2) * np.sqrt(1.06 / (n - 3))
    z = np.arctanh(np.clip(rho, -1 + 1e-12, 1 - 1e-12))
    return rho, float(np.tanh(z - half)), float(np.tanh(z + half)), n


def sensitivity_table(design: Design, parameters: pd.DataFrame, measures: pd.DataFrame,
                      seed: int = 0) -> pd.DataFrame:
    """One row per measure x parameter: Sobol' indices (Saltelli design; rows of
    ``parameters`` and ``measures`` in the design's order) or rank correlations."""
    rows = []
    k = parameters.shape[1]
    for measure in measures.columns:
        y = measures[measure].to_numpy(dtype=float)
        if design is Design.SALTELLI:
            ind = sobol_indices(y, k, seed)
            for j, p in enumerate(parameters.columns):
                rows.append({"measure": measure, "parameter": p, "method": "sobol",
                             **{c: float(ind[c][j]) for c in SOBOL_COLUMNS},
                             "samples_used": ind["samples_used"]})
            continue
        for p in parameters.columns:
            rho, low, high, n = rank_correlation(parameters[p].to_numpy(dtype=float), y)
            rows.append({"measure": measure, "parameter": p, "method": "spearman",
                         "rank_correlation": rho, "rank_correlation_low": low,
                         "rank_correlation_high": high, "samples_used": n})
    values = SOBOL_COLUMNS if design is Design.SALTELLI else RANK_COLUMNS
    return pd.DataFrame(rows, columns=[*list(COMMON_COLUMNS)[:3], *values, "samples_used"])


def sensitivity_descriptions() -> dict[str, str]:
    """The sensitivity.csv column texts."""
    return {**COMMON_COLUMNS, **SOBOL_COLUMNS, **RANK_COLUMNS}


