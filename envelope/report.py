"""Figures of movements: incisor and condyle paths in three views, activation patterns, and the
per-muscle bars of a border movement. Written as PNG and SVG; matplotlib's object API (no
global state), so workers and tests can draw concurrently."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .simulate import Movement

VIEWS = (("lateral", 0, 2, "x anterior [mm]", "z superior [mm]"),
         ("frontal", 1, 2, "y left [mm]", "z superior [mm]"),
         ("superior", 0, 1, "x anterior [mm]", "y left [mm]"))


def save(fig: Figure, stem: Path) -> list[Path]:
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    fig.savefig(paths[0], dpi=150)
    fig.savefig(paths[1])
    return paths


def plot_paths(m: Movement, stem: Path) -> list[Path]:
    """Incisor and condyle paths (displacement from rest) in lateral, frontal, superior view."""
    fig = Figure(figsize=(12, 4), layout="constrained")
    fig.set_layout_engine("constrained")
    series = [("incisor", (m.incisor - m.rest_incisor) * 1000, "C0"),
              ("condyle left", (m.condyles[:, 0] - m.rest_condyles[0]) * 1000, "C1"),
              ("condyle right", (m.condyles[:, 1] - m.rest_condyles[1]) * 1000, "C2")]
    goal = m.goal * 1000
    for k, (view, i, j, xl, yl) in enumerate(VIEWS):
        ax = fig.add_subplot(1, 3, k + 1)
        for label, xyz, color in series:
            ax.plot(xyz[:, i], xyz[:, j], color=color, label=label)
            ax.plot(xyz[-1, i], xyz[-1, j], "o", color=color, ms=4)
        if np.linalg.norm(goal) < 40:
            ax.plot(goal[i], goal[j], "k+", ms=10, label="goal")
        ax.set_title(view)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    fig.axes[0].legend(fontsize=9)
    fig.suptitle(f"goal {np.round(goal, 1).tolist()} mm: {m.status.value}")
    return save(fig, stem)


def plot_activations(m: Movement, stem: Path, threshold: float = 0.05) -> list[Path]:
    """Activation against time of every muscle that rose above ``threshold`` above its start."""
    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.add_subplot()
    recruited = [j for j in range(len(m.muscle_names))
                 if m.activation[:, j].max() - m.activation[0, j] > threshold]
    for n, j in enumerate(recruited):
        ax.plot(m.time, m.activation[:, j], label=m.muscle_names[j],
                color=f"C{n % 10}", ls="-" if n < 10 else "--")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("activation [-]")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    if recruited:
        ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    ax.set_title("recruited muscles")
    return save(fig, stem)


def plot_border_bars(m: Movement, max_force_n: np.ndarray, stem: Path, title: str) -> list[Path]:
    """Activation, active and passive force relative to maximum of every muscle at the end."""
    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(m.muscle_names))
    wdt = 0.27
    ax.bar(x - wdt, m.activation[-1], wdt, label="activation")
    ax.bar(x, m.muscle_active[-1] / max_force_n, wdt, label="active force / max")
    ax.bar(x + wdt, m.muscle_passive[-1] / max_force_n, wdt, label="passive force / max")
    ax.set_xticks(x, m.muscle_names, rotation=75, ha="right", fontsize=8)
    ax.set_ylabel("fraction of maximum [-]")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=9)
    ax.set_title(title)
    return save(fig, stem)
