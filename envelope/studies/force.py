"""The force envelope: ``envelope force``, how hard the jaw can bite at the postures it
reaches.

Postures: along the opening border movement at chosen incisal gapes, and at every settled
stopping point of an envelope result folder. At each posture, for each bite (tooth and side:
:func:`envelope.analysis.bite.cases`), the largest bite force along the occlusal normal
(:func:`envelope.analysis.statics.largest_bite`: static equilibrium, activations in [0, 1],
the condyles seated, the contacts touching as reactions), along each direction of the
40-degree cone about it, and at the polytope gapes the force polytope
(:mod:`envelope.analysis.polytope`). The postures run on worker processes
(:func:`envelope.explore.run.parallel_map`).

Outputs (``DIR``): ``force_gape.csv``, ``force_directions.csv``, with an envelope
``force_envelope.csv``, ``polytopes/<tooth>_<side>_gape_<g>mm.{npz,stl}`` (N, skull frame),
the figures (:mod:`envelope.outputs.force_figures`), ``config.json`` and ``manifest.json``
(written last).
"""

from __future__ import annotations

import io
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import trimesh

from ..analysis import bite
from ..analysis.polytope import iterative_hull
from ..analysis.statics import (Posture, equilibrium, largest_bite, least_effort,
                               support_function)
from ..config.parameters import JawConfig, config_hash
from ..control.movement import simulate
from ..explore import lock, manifest, ownership
from ..explore.border import BORDER_DIRECTIONS
from ..explore.record import is_settled
from ..explore.run import parallel_map, worker_model
from ..files import make_folder, now, versions, write_bytes, write_json
from ..frame import FRAME, INCISOR_COLUMNS
from ..model.jaw import JawModel
from ..outputs import force_figures
from ..outputs.stl import write_stl
from ..outputs.tables import write_csv
from .envelope import overbite_and_edge_mm

KIND = "force"
GAPE_FILE = "force_gape.csv"
DIRECTIONS_FILE = "force_directions.csv"
STOPS_FILE = "force_envelope.csv"
POLYTOPES = "polytopes"
DEFAULT_GAPES = "0:45:2.5"
DEFAULT_POLYTOPE_GAPES = "0:45:15"
DEFAULT_DIRECTIONS = 24
#: a muscle at least this active is at its upper bound
AT_BOUND = 1.0 - 1e-6
#: postures handed to a worker at once (one posture takes 5-50 ms)
BATCH = 16
#: below this many linear programs (5 ms each; a polytope counts 300) the postures run in this
#: process: worker processes take seconds to start and load the compiled model
PARALLEL_WORK = 2000
POLYTOPE_WORK = 300
#: the files ``envelope force`` writes (:mod:`envelope.explore.ownership`)
FORCE_FILES = ("force_gape.csv", "force_gape.columns.json", "force_directions.csv",
               "force_directions.columns.json", "force_envelope.csv",
               "force_envelope.columns.json", "force_gape.png", "force_gape.svg",
               "polytopes.png", "polytopes.svg", "envelope_force.png", "envelope_force.svg",
               "config.json", "polytopes/**")
STL_HEADER = b"envelope: force polytope, N, skull frame x anterior y left z superior"

COLUMNS = {
    "target_gape_mm": "the gape asked for (--gapes, --polytope-gapes); gape_mm is the posture's: "
                      "the point of the opening border movement's path first reaching it, held "
                      "by a movement from rest to it, mm",
    "posture_status": "how the movement holding the posture ended: reached (held at the point "
                      "of the opening border) or stopped (settled short of it, at gape_mm)",
    "incisor_z_mm": "vertical displacement of the lower incisor point from rest at the posture "
                    "(negative opens), mm",
    "gape_mm": "incisal gape: vertical distance between the upper and lower incisal edges (the "
               "incisor's vertical displacement less the overbite), mm",
    "tooth": "the biting tooth: incisor (lower central incisors), canine, premolar (second "
             "premolar, docs/force.md) or molar (first molar)",
    "side": "where it bites: left, right, both (one force shared equally by the left and right "
            "teeth) or midline (the incisor)",
    "lp_status": "optimal; infeasible (no static equilibrium holds the posture: force empty) or "
                 "unbounded (the skeleton alone carries a force along the direction)",
    "force_n": "largest force the lower teeth exert on the bitten object along the direction, N",
    "vertical_force_n": "largest bite force along the occlusal normal (perpendicular to the "
                        "lower occlusal plane through the incisor and first-molar points, "
                        "turning with the mandible), N",
    "condyle_load_left_n": "force on the left condyle from its joint (articular surface, walls, "
                           "distraction limit) at the largest bite force, N",
    "condyle_load_right_n": "force on the right condyle from its joint at the largest bite "
                            "force, N",
    "working_condyle_load_n": "force on the condyle of the biting side (empty for the incisor "
                              "and both sides), N",
    "balancing_condyle_load_n": "force on the condyle of the other side (empty for the incisor "
                                "and both sides), N",
    "muscles_at_bound": "muscles fully active (activation 1) at the largest bite force "
                        "(;-separated; one optimal pattern where several are)",
    "bite_muscle_force_n": "sum of all muscle forces (active + passive) at the largest bite "
                           "force, N",
    "equilibrium_residual_n": "largest residual of the static equilibrium at the optimum "
                              "(forces, and moments over 0.05 m), N",
    "cone_max_force_n": "largest bite force over the directions of the 40-degree cone about the "
                        "occlusal normal (force_directions.csv), N",
    "cone_max_tilt_deg": "tilt from the occlusal normal of the direction of cone_max_force_n, "
                         "deg",
    "cone_max_azimuth_deg": "azimuth about the occlusal normal of the direction of "
                            "cone_max_force_n, from anterior toward the left, deg",
    "polytope_volume_n3": "volume of the force polytope (every bite force the muscles can "
                          "produce at this posture and tooth), N3; empty where none was made",
    "polytope_max_normal_n": "largest component along the occlusal normal of a force in the "
                             "polytope (any tangential part), N",
    "polytope_file": "the polytope's files in polytopes/ (.npz and .stl, N)",
    "direction_index": "index of the direction in the cone (0: the occlusal normal)",
    "tilt_deg": "angle of the direction from the occlusal normal, deg",
    "azimuth_deg": "azimuth of the direction about the occlusal normal, from anterior toward "
                   "the left, deg",
    **{f"bite_direction_{c}": f"unit direction of the bite force (skull frame), component along "
                              f"{c} ({a})" for c, a in zip("xyz", ("anterior", "left",
                                                                    "superior"))},
}


class ForceError(ValueError):
    """Bad force-envelope arguments, or an envelope folder that cannot give postures."""


@dataclass(frozen=True)
class ForceSettings:
    """What ``envelope force`` computes: the bites (teeth, sides), the opening-border gapes
    [mm], the cone directions per posture and bite (0: none), the gapes with polytopes [mm],
    the condyles' friction coefficient and the opening movement's goal distance [mm]."""

    teeth: tuple[str, ...] = bite.TEETH
    sides: tuple[str, ...] = bite.SIDES
    gapes_mm: tuple[float, ...] = ()
    directions: int = DEFAULT_DIRECTIONS
    polytope_gapes_mm: tuple[float, ...] = ()
    friction: float = 0.0
    distance_mm: float = 60.0


def parse_gapes(text: str, flag: str = "--gapes") -> tuple[float, ...]:
    """``START:STOP:STEP`` (STOP included) or ``G1,G2,...`` [mm] as gapes."""
    text = str(text).strip()
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not step > 0 or stop < start or (stop - start) / step > 1000:
                raise ValueError
            values = np.arange(start, stop + 1e-9 * step, step)
        else:
            values = [float(v) for v in text.split(",") if v.strip()] if text else []
    except ValueError:
        raise ForceError(f"{flag} {text}: expected START:STOP:STEP in mm (STEP > 0, at most "
                         "1000 steps, e.g. 0:45:2.5) or a comma-separated list "
                         "(e.g. 10,20,30)") from None
    gapes = tuple(sorted({round(float(v), 9) for v in values}))
    if any(not math.isfinite(g) or not -10.0 <= g <= 80.0 for g in gapes):
        raise ForceError(f"{flag} {text}: gapes are incisal separations from -10 to 80 mm")
    return gapes


def posture_forces(raw: dict, path: str, postures: list[tuple[dict, tuple]],
                   cases: list[tuple[str, str]], directions: int, polytopes: bool,
                   friction: float) -> list[dict]:
    """The bites at each posture of a batch (top level, picklable): for each ``(label,
    (p, q, hyoid))`` its rows (``label`` columns first), its cone rows and its polytopes."""
    jaw = worker_model(raw, path)
    return [_posture(jaw, label, Posture(*map(np.asarray, pose)), cases, directions,
                     polytopes and label.get("polytope", False), friction)
            for label, pose in postures]


def _posture(jaw: JawModel, label: dict, posture: Posture, cases, directions: int,
             polytopes: bool, friction: float) -> dict:
    cfg = jaw.config
    eq = equilibrium(jaw.kernel, posture, seat_condyles=True, friction=friction)
    normal = bite.occlusal_normal(cfg, eq.rotation)
    key = {k: v for k, v in label.items() if k != "polytope"}
    out = {"rows": [], "directions": [], "polytopes": []}
    for tooth, side in cases:
        sub = eq.without(bite.contact_elements(tooth, side))
        points = bite.bite_points(cfg, tooth, side)
        best = largest_bite(sub, points, normal)
        row = {**key, "tooth": tooth, "side": side,
               **_bite_columns(best, sub, side, jaw.muscle_names)}
        row["vertical_force_n"] = row.pop("force_n")
        row.update({f"bite_direction_{c}": float(v) for c, v in zip("xyz", normal)})
        if directions:
            cone = _cone(sub, points, normal, eq.rotation[:, 0], directions)
            out["directions"] += [{**key, "tooth": tooth, "side": side, **r} for r in cone]
            finite = [r for r in cone if math.isfinite(r["force_n"])]
            top = max(finite, key=lambda r: r["force_n"], default=None)
            row.update(cone_max_force_n=top["force_n"] if top else math.nan,
                       cone_max_tilt_deg=top["tilt_deg"] if top else math.nan,
                       cone_max_azimuth_deg=top["azimuth_deg"] if top else math.nan)
        if polytopes:
            try:
                poly = iterative_hull(support_function(sub, points))
            except ValueError:  # flat, unbounded or no equilibrium: no polytope here
                poly = None
            if poly is not None:
                name = f"{tooth}_{side}_gape_{label['target_gape_mm']:g}mm"
                row.update(polytope_volume_n3=poly.volume_n3,
                           polytope_max_normal_n=float(np.max(poly.vertices @ normal)),
                           polytope_file=f"{POLYTOPES}/{name}")
                out["polytopes"].append({"name": name, "tooth": tooth, "side": side,
                                         "gape_mm": label["gape_mm"], "polytope": poly,
                                         "normal": normal, "posture": posture})
        out["rows"].append(row)
    return out


def _bite_columns(best, eq, side: str, names: list[str]) -> dict:
    """The columns of one largest bite force (at the equilibrium ``eq``)."""
    left, right = best.condyle_load_n
    working = {"left": (left, right), "right": (right, left)}.get(side, (math.nan, math.nan))
    at_bound = [m for m, a in zip(names, best.activation) if a >= AT_BOUND]
    return {"lp_status": best.status, "force_n": best.force_n,
            "condyle_load_left_n": float(left), "condyle_load_right_n": float(right),
            "working_condyle_load_n": float(working[0]),
            "balancing_condyle_load_n": float(working[1]),
            "muscles_at_bound": ";".join(at_bound),
            "bite_muscle_force_n": float(np.sum(best.activation * eq.gain + eq.passive)),
            "equilibrium_residual_n": best.residual_n}


def _cone(eq, points, normal, anterior, count: int) -> list[dict]:
    """The largest bite force along each of ``count`` directions of the cone about
    ``normal``."""
    dirs, tilt, azimuth = bite.cone_directions(normal, anterior, count)
    rows = []
    for i, (d, t, a) in enumerate(zip(dirs, tilt, azimuth)):
        best = largest_bite(eq, points, d)
        left, right = best.condyle_load_n
        rows.append({"direction_index": i, "tilt_deg": float(t), "azimuth_deg": float(a),
                     **{f"bite_direction_{c}": float(v) for c, v in zip("xyz", d)},
                     "lp_status": best.status, "force_n": best.force_n,
                     "condyle_load_left_n": float(left), "condyle_load_right_n": float(right)})
    return rows


# -- postures -------------------------------------------------------------------------------

def gape_postures(jaw: JawModel, settings: ForceSettings) -> tuple[list, list[float], float]:
    """(labelled postures along the opening border, gapes it does not reach, its widest gape
    [mm])."""
    overbite = overbite_and_edge_mm(jaw.config)[1]
    goal = np.array(BORDER_DIRECTIONS["opening"]) * settings.distance_mm / 1000.0
    opening = simulate(jaw, goal)
    widest = float(np.max(bite.gape_of(opening.displacement[:, 2] * 1000.0, overbite)))
    wanted = sorted(set(settings.gapes_mm) | set(settings.polytope_gapes_mm))
    labelled = []
    for target, (gape, dz, state, how) in bite.opening_postures(jaw, opening, wanted, overbite):
        labelled.append(({"gape_mm": gape, "target_gape_mm": target, "incisor_z_mm": dz,
                          "posture_status": how,
                          "polytope": target in settings.polytope_gapes_mm,
                          "in_curve": target in settings.gapes_mm},
                         _pose(Posture.of(state))))
    return labelled, [g for g in wanted if g > widest + 1e-9], widest


def _pose(p: Posture) -> tuple:
    return (p.p.tolist(), p.q.tolist(), p.hyoid.tolist())


def envelope_postures(jaw: JawModel, folder: Path) -> tuple[list, dict]:
    """(labelled postures of the settled stopping points of the envelope in ``folder``, the
    envelope's manifest), read under its shared lock; :class:`ForceError` says what is
    wrong."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ForceError(f"--envelope {folder}: no such folder")
    with lock.reading(folder):
        try:
            info = manifest.read(folder)
        except manifest.ManifestError as exc:
            raise ForceError(f"--envelope {exc}") from None
        if info.get("config_hash") != jaw.config.hash:
            raise ForceError(f"--envelope {folder}: made with another config "
                             f"({info.get('config')}, sha256 {str(info.get('config_hash'))[:12]})"
                             f" than --config {jaw.config.path} (sha256 {jaw.config.hash[:12]}); "
                             "give the config the envelope was run with")
        try:
            table = pd.read_csv(folder / "endpoints.csv")
        except (OSError, ValueError) as exc:
            raise ForceError(f"--envelope {folder}/endpoints.csv: not readable ({exc})") from None
    needed = [*bite.POSE_COLUMNS, "status", "direction_id",
              *(bite.HYOID_ANGLE_COLUMNS if jaw.kernel.hyoid_mobile else ())]
    missing = [c for c in needed if c not in table.columns]
    if missing:
        raise ForceError(f"--envelope {folder}/endpoints.csv: no columns {', '.join(missing)} "
                         "(written by an older envelope, without the hyoid's orientation); run "
                         "the envelope again into a new folder")
    rest = jaw.settle_rest()
    labelled = []
    for row in table.to_dict("records"):
        if is_settled(row):
            labelled.append(({"direction_id": int(row["direction_id"]),
                              **{c: float(row[c]) for c in INCISOR_COLUMNS}},
                             _pose(bite.stop_posture(jaw, rest, row))))
    return labelled, info


# -- the job --------------------------------------------------------------------------------

def force_owner(cfg: JawConfig, settings: ForceSettings, envelope: Path | None,
                env_info: dict | None) -> ownership.Owner:
    """Whose folder a force envelope's is: ``envelope force`` of this config with these
    settings (and this envelope's folder and run key)."""
    key = config_hash({"config": cfg.hash, "settings": asdict(settings),
                       "envelope": None if envelope is None else
                       [str(Path(envelope).resolve()), (env_info or {}).get("run_key")]})
    return ownership.Owner("force", key, FORCE_FILES)


def build_force(cfg: JawConfig, settings: ForceSettings, out: Path,
                envelope: Path | None = None, workers: int = 2) -> dict:
    """Compute the force envelope of ``cfg`` into ``out`` (holding its lock; the manifest
    removed first and written last) and return the manifest. A folder that is not this
    force envelope's (:func:`envelope.explore.ownership.check`) is refused before anything in
    it changes."""
    started = now()
    jaw = JawModel(cfg)
    # the envelope's postures first: a folder of another config is refused before out is made
    stops, env_info = envelope_postures(jaw, envelope) if envelope is not None else ([], None)
    owner = force_owner(cfg, settings, envelope, env_info)
    ownership.check(out, owner)
    with lock.writing(out):
        ownership.check(out, owner)  # again, now that no other process can write it
        manifest.remove(out)
        # compiles (or loads) the statics in this process before the workers look for it
        least_effort(equilibrium(jaw.kernel, Posture.of(jaw.settle_rest()), seat_condyles=True))
        overbite = overbite_and_edge_mm(cfg)[1]
        cases = bite.cases(settings.teeth, settings.sides)
        gapes, beyond, widest = gape_postures(jaw, settings)
        results = _run(cfg, gapes, cases, settings, workers, cone=True)
        stop_results = _run(cfg, stops, cases, settings, workers, cone=False)
        curve = [r for r, (label, _) in zip(results, gapes) if label["in_curve"]]
        rows = [_clean(row) for r in results for row in r["rows"]]
        files: list[Path] = []
        gape_table = pd.DataFrame(rows)
        files += write_csv(out / GAPE_FILE, gape_table, COLUMNS,
                           about=f"force envelope of {cfg.name}: the largest bite forces at "
                                 "postures of the opening border")
        directions = pd.DataFrame([_clean(d) for r in results for d in r["directions"]])
        if not directions.empty:
            files += write_csv(out / DIRECTIONS_FILE, directions, COLUMNS,
                               about="the largest bite force along each direction of the "
                                     "40-degree cone about the occlusal normal")
        stop_table = pd.DataFrame([_clean(row) for r in stop_results for row in r["rows"]])
        if not stop_table.empty:
            files += write_csv(out / STOPS_FILE, stop_table, COLUMNS,
                               about=f"the largest bite forces along the occlusal normal at "
                                     f"every settled stopping point of {envelope}")
        polys = [p for r in results for p in r["polytopes"]]
        if polys:
            make_folder(out / POLYTOPES)
        for p in polys:
            files += _write_polytope(out / POLYTOPES / p["name"], p)
        curve_table = pd.DataFrame([_clean(row) for r in curve for row in r["rows"]])
        files += force_figures.plot_force_gape(curve_table, out / "force_gape",
                                               f"{cfg.name}: largest bite force along the "
                                               "occlusal normal, opening border")
        if polys:
            files += force_figures.plot_polytopes(polys, out / "polytopes",
                                                  f"{cfg.name}: force polytopes (every bite "
                                                  "force the muscles can produce)")
        if not stop_table.empty:
            files += force_figures.plot_envelope_force(
                stop_table, out / "envelope_force",
                f"{cfg.name}: stopping points of the envelope coloured by the largest bite force")
        write_json(out / "config.json", cfg.raw)
        files.append(out / "config.json")
        return manifest.write(out, owner.command, owner.key, {
            "kind": KIND, "config": cfg.path, "config_name": cfg.name, "config_hash": cfg.hash,
            "settings": asdict(settings), "frame": FRAME, "length_unit": "mm",
            "force_unit": "N", "overbite_mm": overbite,
            "opening_widest_gape_mm": widest, "gapes_beyond_opening_mm": beyond,
            "postures": len(gapes), "bites": [f"{t}:{s}" for t, s in cases],
            "envelope": None if env_info is None else {
                "folder": str(envelope), "run_key": env_info.get("run_key"),
                "settled_stops": len(stops)},
            "polytopes": len(polys), "workers": workers, "started": started,
            "finished": now(), "versions": versions()}, files)


def _run(cfg: JawConfig, postures: list, cases, settings: ForceSettings, workers: int,
         cone: bool) -> list[dict]:
    """The results of every posture, in order, computed in batches on ``workers`` (in this
    process when they are fewer than :data:`PARALLEL_WORK` linear programs)."""
    work = len(postures) * len(cases) * (1 + (settings.directions if cone else 0)) + sum(
        POLYTOPE_WORK * len(cases) for label, _ in postures if cone and label.get("polytope"))
    workers = workers if work >= PARALLEL_WORK else 1
    batches = [postures[i:i + BATCH] for i in range(0, len(postures), BATCH)]
    jobs = [(cfg.raw, cfg.path, batch, cases, settings.directions if cone else 0, cone,
             settings.friction) for batch in batches]
    done = dict(parallel_map(_indexed, list(enumerate(jobs)), workers, "loky", None))
    return [r for i in range(len(batches)) for r in done[i]]


def _indexed(i: int, job: tuple) -> tuple[int, list[dict]]:
    return i, posture_forces(*job)


def _clean(row: dict) -> dict:
    """A row without the internal labels."""
    return {k: v for k, v in row.items() if k not in ("in_curve",)}


def _write_polytope(stem: Path, p: dict) -> list[Path]:
    poly, posture = p["polytope"], p["posture"]
    npz = stem.parent / f"{stem.name}.npz"
    data = io.BytesIO()
    np.savez(data, vertices_n=poly.vertices, faces=poly.faces, volume_n3=poly.volume_n3,
             tolerance_n=poly.tolerance_n, occlusal_normal=p["normal"], gape_mm=p["gape_mm"],
             tooth=p["tooth"], side=p["side"], mandible_com_m=posture.p,
             mandible_quaternion=posture.q, hyoid_pose=posture.hyoid,
             frame=np.array("skull: x anterior, y left, z superior; N"))
    write_bytes(npz, data.getvalue())
    stl = write_stl(trimesh.Trimesh(poly.vertices, poly.faces, process=False),
                    stem.parent / f"{stem.name}.stl", STL_HEADER)
    return [npz, stl]
