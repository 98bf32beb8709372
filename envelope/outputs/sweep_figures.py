"""The sweep figure: each envelope metric against the first swept parameter, one line per
combination of the others."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pandas as pd

from .style import metric_label, metric_words, save


def _wrapped(text: str, width: int = 44) -> str:
    """``text`` broken into lines of at most ``width`` characters (an axis label the width of
    a panel is never cut off)."""
    return "\n".join(textwrap.wrap(text, width)) or text


def plot_sweep(table: pd.DataFrame, params: list[str], metrics: list[str],
               stem: Path, words: dict[str, str] | None = None) -> list[Path]:
    """Each metric against the first parameter; one line per combination of the others.
    ``words``: each parameter column in words with its unit (its axis label and legend
    entries; default the column's name)."""
    from matplotlib.figure import Figure

    words = {p: (words or {}).get(p) or (f"{p} [factor]" if p.startswith("scale:") else p)
             for p in params}
    x, others = params[0], params[1:]
    cols = 4
    nrows = -(-len(metrics) // cols)
    fig = Figure(figsize=(4.2 * cols, 3.3 * nrows + 0.9), layout="constrained")
    axes = fig.subplots(nrows, cols, squeeze=False).ravel()
    groups = table.groupby(others, sort=False, dropna=False) if others else [("", table)]
    for ax, metric in zip(axes, metrics):
        for k, (key, group) in enumerate(groups):
            label = ", ".join(_entry(words[p], v) for p, v in zip(
                others, key if isinstance(key, tuple) else (key,))) if others else None
            ax.plot(group[x].astype(str) if group[x].dtype == object else group[x],
                    group[metric], "o-", color=f"C{k % 10}", label=label)
        ax.set_title(_wrapped(metric_words(metric)), fontsize=10)
        ax.set_xlabel(_wrapped(words[x]), fontsize=9)
        ax.set_ylabel(metric_label(metric), fontsize=9)
        ax.tick_params(labelsize=9)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        lo, hi = ax.get_ylim()  # at least 1 unit of span: micro-changes do not look large
        if hi - lo < 1.0:
            mid = 0.5 * (lo + hi)
            ax.set_ylim(mid - 0.5, mid + 0.5)
        ax.grid(alpha=0.3)
    for ax in axes[len(metrics):]:
        ax.set_visible(False)
    if others:
        handles, names = axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncols=min(len(names), 3),
                   fontsize=9)
    fig.suptitle(_wrapped(f"envelope measures against {words[x]}", 110), fontsize=12)
    return save(fig, stem)


def _entry(words: str, value) -> str:
    """A legend entry of a parameter's value: ``lateral pterygoid: max force ×0.5`` (a factor),
    ``controller weight x = 2``, ``every muscle: PCSA = 3 cm²``."""
    shown = f"{value:g}" if isinstance(value, float) else str(value)
    bare, _, unit = words[:-1].rpartition(" [") if words.endswith("]") else (words, "", "")
    if unit == "factor":
        return f"{bare} ×{shown}"
    return f"{bare} = {shown}" + (f" {unit}" if unit else "")
