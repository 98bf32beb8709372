"""The overlay of compared envelopes: the outlines of their three Posselt projections, one
colour per envelope (mm, skull frame)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from ..analysis.hull import projection_outlines
from .projection_figures import finish_projections, projection_panels
from .style import save


def plot_overlay(names: list[str], meshes: list[trimesh.Trimesh],
                 outline_alphas: list[float | None], stem: Path) -> list[Path]:
    """Sagittal, frontal and horizontal outlines of every envelope's primary hull (``meshes``,
    mm; 2-D alpha per envelope, None for convex outlines), one colour per envelope labelled
    with its position and ``names``, as PNG and SVG."""
    labels = [f"#{i} {name}" for i, name in enumerate(names, 1)]
    fig, axes = projection_panels(5.8)
    outlines = [projection_outlines(np.asarray(mesh.vertices), alpha)
                for mesh, alpha in zip(meshes, outline_alphas)]
    for plane, ax in axes.items():
        for k, (lines, label) in enumerate(zip(outlines, labels)):
            if plane not in lines:  # degenerate projection: nothing to draw
                continue
            line = lines[plane]
            ax.plot(line[:, 0], line[:, 1], color=f"C{k % 10}", lw=1.8,
                    ls=("-", "--", ":", "-.")[k // 10 % 4], label=label)
    longest = max(len(label) for label in labels)  # ~130 characters fit in a row
    finish_projections(fig, axes, f"Envelopes of motion compared ({len(meshes)}), "
                       "primary hulls", ncols=max(1, min(len(meshes) + 1, 130 // (longest + 6))))
    return save(fig, stem)
