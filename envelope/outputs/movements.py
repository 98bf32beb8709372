"""The folders of single movements: ``envelope simulate`` (trajectory.csv, summary.json, the
path and activation figures) and ``envelope border`` (border.csv, the bar figures and each
movement's own folder), each a result folder of its own (its lock, and a manifest written
last); their writers check first whose folder it is (:mod:`envelope.explore.ownership`)."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..config.parameters import JawConfig, config_hash
from ..control.movement import Trajectory
from ..explore import lock, manifest, ownership
from ..explore.border import BORDER_DIRECTIONS, border_table, run_border
from ..files import make_folder, now, versions, write_json
from ..frame import FRAME
from ..model.jaw import JawModel, State
from .condylar_figures import condylar_figure
from .movement_figures import border_bars_figure, plot_activations, plot_paths
from .style import save
from .tables import movement_summary, trajectory_frame, write_csv

#: the files of a movement's folder (``envelope simulate``)
MOVEMENT_FILES = ("trajectory.csv", "trajectory.columns.json", "summary.json", "paths.png",
                  "paths.svg", "activations.png", "activations.svg")
#: the files of ``envelope border``'s folder: its table and bars, each movement's folder
BORDER_FILES = ("border.csv", "border.columns.json", "bars_*.png", "bars_*.svg",
                "paths.csv", "paths.columns.json", "muscles.csv", "muscles.columns.json",
                "condylar.png", "condylar.svg",
                *(f"{name}/**" for name in (*BORDER_DIRECTIONS, "retruded_contact")))
#: the time step of border/paths.csv [s]: a replay at 100 frames per second of movement
PATH_STEP_S = 0.01


def simulate_owner(cfg: JawConfig, goal_mm: np.ndarray, duration_s: float,
                   start: State | None = None) -> ownership.Owner:
    """Whose folder a movement's is: ``envelope simulate`` of this config, goal [mm],
    duration [s] and start (the state an earlier movement ended in, or rest)."""
    started = None if start is None else hashlib.sha256(b"".join(
        np.ascontiguousarray(a, dtype=float).tobytes() for a in (*start.arrays(), [start.t]))
    ).hexdigest()
    key = config_hash({"config": cfg.hash, "goal_mm": [float(g) for g in goal_mm],
                       "duration_s": float(duration_s), "start": started})
    return ownership.Owner("simulate", key, MOVEMENT_FILES)


def border_owner(cfg: JawConfig, distance_mm: float) -> ownership.Owner:
    """Whose folder the border movements' are: ``envelope border`` of this config and goal
    distance [mm]."""
    key = config_hash({"config": cfg.hash, "distance_mm": float(distance_mm)})
    return ownership.Owner("border", key, BORDER_FILES)


def movement_files(m: Trajectory, out: Path, cfg: JawConfig) -> tuple[dict, list[Path]]:
    """Write the outputs of one movement into ``out`` (trajectory.csv, summary.json, figures);
    returns its summary and the files written."""
    make_folder(out)
    files = write_csv(out / "trajectory.csv", trajectory_frame(m))
    summ = movement_summary(m)
    summ.update(config=cfg.path, config_hash=cfg.hash, versions=versions())
    files.append(write_json(out / "summary.json", summ))
    files += plot_paths(m, out / "paths")
    files += plot_activations(m, out / "activations")
    return summ, files


def write_movement(m: Trajectory, out: Path, cfg: JawConfig, owner: ownership.Owner,
                   started: str) -> dict:
    """``envelope simulate``'s folder: the movement's files and a manifest written last, into
    ``out`` once :func:`envelope.explore.ownership.check` has found it ``owner``'s (the caller
    checked before computing the movement); returns the summary."""
    with lock.writing(out):
        ownership.check(out, owner)
        manifest.remove(out)
        summ, files = movement_files(m, out, cfg)
        manifest.write(out, owner.command, owner.key, {
            "config": cfg.path, "config_name": cfg.name, "config_hash": cfg.hash,
            "goal_mm": summ["goal_mm"], "status": summ["status"], "frame": FRAME,
            "length_unit": "mm", "started": started, "finished": now(),
            "versions": versions()}, files)
    return summ


def pose_matrix(angles_rad: np.ndarray) -> np.ndarray:
    """(k, 3, 3) rotations ``R = Rz(azimuth) Ry(elevation) Rx(roll)`` of (k, 3) angles."""
    a = np.asarray(angles_rad, dtype=float)
    (ca, cb, cc), (sa, sb, sc) = np.cos(a).T, np.sin(a).T
    return np.stack([np.stack([ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc], -1),
                     np.stack([sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc], -1),
                     np.stack([-sb, cb * sc, cb * cc], -1)], -2)


def border_paths(movements: dict[str, Trajectory], cfg: JawConfig) -> pd.DataFrame:
    """``paths.csv``: each movement's poses every :data:`PATH_STEP_S` (and its last sample):
    the incisor, condyles and hyoid (displacements from rest), the mandible's orientation
    angles and its translation (a point ``p`` of the closed mandible, skull frame, is at
    ``R p + t``; R of the angles, about the skull origin) and the hyoid's translation from
    its closed position (its rotation left out)."""
    incisor = np.array(cfg.incisor_m)
    frames = []
    for name, m in movements.items():
        t = m.time - m.time[0]
        keep = np.unique(np.append(np.searchsorted(t, np.arange(0.0, t[-1], PATH_STEP_S)),
                                   len(t) - 1))
        R = pose_matrix(m.angles[keep])
        shift = (m.incisor[keep] - R @ incisor) * 1000.0
        cols = {"movement": name, "time_s": t[keep]}
        for point, xyz in (("incisor", m.incisor - m.rest_incisor),
                           ("condyle_left", m.condyles[:, 0] - m.rest_condyles[0]),
                           ("condyle_right", m.condyles[:, 1] - m.rest_condyles[1]),
                           ("hyoid", m.hyoid - m.rest_hyoid)):
            cols.update({f"{point}_{c}_mm": xyz[keep, i] * 1000.0 for i, c in enumerate("xyz")})
        deg = np.degrees(m.angles[keep])
        cols.update(azimuth_deg=deg[:, 0], elevation_deg=deg[:, 1], roll_deg=deg[:, 2])
        cols.update({f"mandible_translation_{c}_mm": shift[:, i] for i, c in enumerate("xyz")})
        hyoid = (m.hyoid[keep] - (np.array(cfg.hyoid.centre_of_mass_m) if cfg.hyoid
                                  else m.hyoid[0])) * 1000.0
        cols.update({f"hyoid_translation_{c}_mm": hyoid[:, i] for i, c in enumerate("xyz")})
        frames.append(pd.DataFrame(cols))
    return pd.concat(frames, ignore_index=True)


def muscle_lines(cfg: JawConfig) -> pd.DataFrame:
    """``muscles.csv``: every muscle's line of action in the closed position (origin and
    insertion, skull frame, mm) and the bodies its ends are on."""
    rows = []
    for mus in cfg.muscles:
        rows.append({"muscle": mus.name, "origin_body": mus.origin_body,
                     "insertion_body": mus.insertion_body,
                     **{f"origin_{c}_mm": v * 1000.0 for c, v in zip("xyz", mus.origin_m)},
                     **{f"insertion_{c}_mm": v * 1000.0 for c, v in zip("xyz", mus.insertion_m)}})
    return pd.DataFrame(rows)


def border_files(jaw: JawModel, out: Path, distance_mm: float, subfolders: bool = True,
                 movements: dict[str, Trajectory] | None = None, figures: bool = True,
                 table: pd.DataFrame | None = None) -> tuple[pd.DataFrame, list[Path]]:
    """Write the border movements (run here unless given) into ``out``: border.csv (``table``
    when given, :func:`envelope.explore.border.border_table`), paths.csv
    (:func:`border_paths`), muscles.csv (:func:`muscle_lines`), the bar and condylar-path
    figures unless ``figures`` is false, optionally each movement's own outputs in a
    subfolder. Returns border.csv's table and the files written."""
    movements = run_border(jaw, distance_mm) if movements is None else movements
    table = border_table(movements, jaw.kernel) if table is None else table
    make_folder(out)
    files = write_csv(out / "border.csv", table)
    files += write_csv(out / "paths.csv", border_paths(movements, jaw.config))
    files += write_csv(out / "muscles.csv", muscle_lines(jaw.config))
    if figures:
        for make, args, stem in border_figures(table, movements, jaw, out):
            files += save(make(*args), stem)
    if subfolders:
        for name, m in movements.items():
            files += movement_files(m, out / name, jaw.config)[1]
    return table, files


def border_figures(table: pd.DataFrame, movements: dict[str, Trajectory], jaw: JawModel,
                   out: Path) -> list[tuple[Callable, tuple, Path]]:
    """The figures of the border movements as (function, arguments, stem): the function makes
    the figure that goes to ``stem``.png and .svg in ``out``: the condylar paths, and the bars
    of the end of each movement (the controller's) and of the least effort that holds it
    (border.csv's ``holding_activation_<muscle>``). They depend on the border movements
    alone: a run draws them on its workers while its envelope's movements run."""
    jobs: list[tuple[Callable, tuple, Path]] = [
        (condylar_figure, (movements, f"{jaw.config.label}: condylar paths of the border "
                                      "movements"), out / "condylar")]
    for name, m in movements.items():
        row = table[table["movement"] == name].iloc[0]
        holding = row[[f"holding_activation_{mus}" for mus in m.muscle_names]]
        title = f"{name}: end of movement (the controller's) and the least effort that holds it"
        jobs.append((border_bars_figure, (m, jaw.kernel.muscle_max_force, title,
                                          holding.to_numpy(float)), out / f"bars_{name}"))
    return jobs


def write_border(jaw: JawModel, out: Path, distance_mm: float,
                 owner: ownership.Owner) -> pd.DataFrame:
    """``envelope border``'s folder: the border movements' files and a manifest written last,
    into ``out`` once it is found ``owner``'s (checked first, under the folder's lock, before
    any movement runs); returns border.csv's table."""
    ownership.check(out, owner)
    started = now()
    with lock.writing(out):
        ownership.check(out, owner)
        manifest.remove(out)
        table, files = border_files(jaw, out, distance_mm)
        cfg = jaw.config
        manifest.write(out, owner.command, owner.key, {
            "config": cfg.path, "config_name": cfg.name, "config_hash": cfg.hash,
            "distance_mm": float(distance_mm), "frame": FRAME, "length_unit": "mm",
            "started": started, "finished": now(), "versions": versions()}, files)
    return table
