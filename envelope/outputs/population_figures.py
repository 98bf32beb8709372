"""Figures of a population: the tornado of sensitivities, the measures' histograms and the
percentile hulls in Posselt's three projections (PNG 150 dpi and SVG; mm, skull frame)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import trimesh

from ..analysis.hull import projection_outlines
from .projection_figures import finish_projections, projection_panels
from .style import factor_words, metric_label, metric_words, save

COLUMNS = 3  # panels per row
#: line style of each percentile hull, from the envelope nearly every jaw reaches outward
PERCENTILE_STYLES = {5: ("tab:blue", ":"), 50: ("k", "-"), 95: ("tab:red", "--")}


def _panels(n: int, width: float, height: float):
    from matplotlib.figure import Figure

    rows = -(-n // COLUMNS)
    fig = Figure(figsize=(width * COLUMNS, height * rows + 0.9), layout="constrained")
    axes = fig.subplots(rows, COLUMNS, squeeze=False).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes


def tornado(table: pd.DataFrame, measures: list[str], stem: Path) -> list[Path]:
    """One panel per measure: a bar per varied parameter, longest on top: the total Sobol'
    index with its interval (and the first-order index as a dot), or Spearman's rho."""
    sobol = "total" in table
    fig, axes = _panels(len(measures), 4.6, 0.5 + 0.32 * table["parameter"].nunique())
    for ax, measure in zip(axes, measures):
        rows = table[table["measure"] == measure].copy()
        rows["bar"] = _bar_value(rows)
        rows = rows.iloc[np.argsort(-np.abs(rows["bar"].fillna(0.0).to_numpy()),
                                    kind="stable")[::-1]]
        y = np.arange(len(rows))
        low = rows["total_low" if sobol else "rank_correlation_low"].to_numpy(float)
        high = rows["total_high" if sobol else "rank_correlation_high"].to_numpy(float)
        bar = rows["bar"].to_numpy(float)
        if sobol:
            ax.barh(y, bar, color="tab:purple", alpha=0.75, label="total index ST")
        else:  # the sign is the direction: red, the measure grows with the parameter
            for sign, colour, label in ((bar >= 0, "tab:red", "Spearman rho > 0"),
                                        (bar < 0, "tab:blue", "Spearman rho < 0")):
                ax.barh(y[sign], bar[sign], color=colour, alpha=0.75, label=label)
        spread = np.clip(np.nan_to_num([bar - low, high - bar]), 0.0, None)  # rounding at 1
        ax.errorbar(bar, y, xerr=spread,
                    fmt="none", ecolor="k", lw=0.8, capsize=2, label="95 % interval")
        if sobol:
            ax.plot(rows["first_order"], y, "ko", ms=3, label="first order S1")
        ax.set_yticks(y, [factor_words(p) for p in rows["parameter"]], fontsize=8)
        ax.axvline(0.0, color="0.3", lw=0.6)
        ax.set_xlim(-0.05 if sobol else -1.0, 1.05 if sobol else 1.0)
        ax.set_xlabel("Sobol' index [-]" if sobol else "rank correlation [-]", fontsize=9)
        ax.set_title(metric_words(measure), fontsize=10)
        ax.tick_params(axis="x", labelsize=8)
        ax.grid(axis="x", alpha=0.3)
    labelled = dict(pair for ax in axes for pair in zip(*reversed(
        ax.get_legend_handles_labels())))  # every kind of bar, from whichever panel has it
    fig.legend(labelled.values(), labelled.keys(), loc="outside lower center",
               ncols=len(labelled), fontsize=9)
    fig.suptitle("What moves each measure: " + ("Sobol' indices (Saltelli design)" if sobol
                                                else "rank correlations (Latin hypercube)"),
                 fontsize=12)
    return save(fig, stem)


def histograms(table: pd.DataFrame, measures: list[str], stem: Path) -> list[Path]:
    """One histogram per measure over the samples, with its 5th, 50th and 95th percentiles."""
    fig, axes = _panels(len(measures), 4.2, 3.0)
    for ax, measure in zip(axes, measures):
        v = table[measure].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        ax.hist(v, bins=max(5, min(30, len(v) // 3)), color="0.6", edgecolor="0.3")
        for q, (colour, style) in zip(np.percentile(v, [5, 50, 95]) if len(v) else [],
                                      PERCENTILE_STYLES.values()):
            ax.axvline(q, color=colour, ls=style, lw=1.4)
        ax.set_xlabel(metric_label(measure), fontsize=9)
        ax.set_ylabel("samples", fontsize=9)
        ax.tick_params(labelsize=8)
    lines = [axes[0].plot([], [], color=c, ls=s)[0] for c, s in PERCENTILE_STYLES.values()]
    fig.legend(lines, [f"{p}th percentile" for p in PERCENTILE_STYLES], loc="outside lower "
               "center", ncols=3, fontsize=9)
    fig.suptitle(f"The measures over {len(table)} samples", fontsize=12)
    return save(fig, stem)


def percentile_posselt(meshes: dict[int, trimesh.Trimesh], stem: Path,
                       title: str) -> list[Path]:
    """Sagittal, frontal and horizontal outlines of the percentile hulls (5 %: dotted, the
    envelope 95 % of the samples reach; median: solid; 95 %: dashed)."""
    fig, axes = projection_panels()
    outlines = {p: projection_outlines(np.asarray(mesh.vertices), mesh.metadata.get("alpha_mm"))
                for p, mesh in meshes.items()}
    for plane, ax in axes.items():
        for p, lines in outlines.items():
            colour, style = PERCENTILE_STYLES[p]
            if plane not in lines:  # a flat projection: nothing to draw
                continue
            line = lines[plane]
            ax.plot(line[:, 0], line[:, 1], color=colour, ls=style, lw=1.8,
                    label=f"p{p:02d} reach ({100 - p} % of the samples reach it)")
    finish_projections(fig, axes, title)
    return save(fig, stem)


def _bar_value(table: pd.DataFrame) -> pd.Series:
    """The number a tornado bar shows for each row: ST (Sobol') or rho (rank)."""
    return table["total"] if "total" in table else table["rank_correlation"]
