"""``report.html`` of a result folder: one self-contained page (no network, no server) that
leads with the answer: a summary (the clinical measures of ``metrics.csv`` with their
uncertainty bands, the condylar angles, the counts of settled movements; a population's
samples flagged short of their border), then the figures (Posselt's first), the 3-D views (the
envelope mesh; the skull, mandible and muscles replaying each border movement), the CSV tables
(numbers rounded to what they mean, the written value as each cell's tooltip) and the run's
record (the files' sha256 folded away).

The page is generic: it shows every PNG/SVG figure and CSV table at the top level and in
``border/`` that the verified manifest lists. The viewers are plain JavaScript and CSS shipped
beside this module (``report.js``, ``report.css``): WebGL where the browser offers it, else
depth-sorted canvas-2D triangles; the bones are :mod:`envelope.outputs.anatomy`'s meshes.
"""

from __future__ import annotations

import base64
import csv
import datetime as _dt
import html
import json
import math
import re
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np
import trimesh

from ..analysis.clinical import XYZ
from ..analysis.condylar import CONDYLAR_MEASURES
from ..explore import lock, manifest
from ..files import read_json, write_text
from . import anatomy
from .movements import pose_matrix
from .stl import stl_triangles
from .style import muscle_colour

REPORT_NAME = "report.html"
SUBFOLDERS = (".", "border")  # where figures and tables are looked for
FIGURE_TYPES = {".svg": "image/svg+xml", ".png": "image/png"}  # of equal size, the first
#: figures shown first, in this order (the rest follow by name, border/ last)
FIGURE_ORDER = ("posselt", "condylar", "gothic_arch")
AXES = ("x anterior", "y left", "z superior")
MESH_COLOR = (0.89, 0.82, 0.68)  # bone
BONE_COLORS = {"cranium": (0.82, 0.82, 0.80), "maxilla": (0.90, 0.87, 0.80),
               "mandible": (0.93, 0.78, 0.52), "hyoid": (0.80, 0.72, 0.55)}
#: the shipped bones are drawn when the muscles' mandibular insertions lie within this of the
#: mandible's surface (median, mm): measured 0.9 for the dynjaw configs, 3.3 for cey (fitted
#: onto dynjaw's frame), 1.9 and 3.2 for the default's jaw_scale 1.1 and 0.9 (the points slide
#: along the surface: the bones drawn are then the unscaled ones, as the page says)
BONE_FIT_MM = 5.0
#: the body a bone moves with in the replay (None: the skull)
BONE_BODIES = {"cranium": None, "maxilla": None, "mandible": "mandible", "hyoid": "hyoid"}
POINT_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf")
LONG_TEXT = 40  # characters: longer text cells are shown on one line, cut short
FOLD_ROWS = 40  # tables longer than this start folded
#: decimals shown by a column's unit suffix (values as written are each cell's tooltip): 0.01
#: mm is below any measurement of the jaw, 0.1 deg and 1 N below their scatter
DECIMALS = {"mm": 2, "deg": 1, "n": 1, "cm3": 2, "cm2": 2, "s": 3, "mm_per_s": 1}
SIGNIFICANT = 4  # other numbers (activations, fractions): significant digits
#: summary rows: (metrics.csv column, words); a group title is a row of None
SUMMARY_ROWS = (
    (None, "clinical measures"),
    ("interincisal_opening_mm", "maximal interincisal opening"),
    ("protrusion_contact_mm", "protrusion, teeth in contact"),
    ("laterotrusion_contact_left_mm", "laterotrusion to the left, teeth in contact"),
    ("laterotrusion_contact_right_mm", "laterotrusion to the right, teeth in contact"),
    ("retruded_contact_mm", "retruded contact position, behind the intercuspal position"),
    ("hinge_opening_mm", "hinge opening (end of pure rotation)"),
    (None, "condylar path (border movements)"),
    ("condylar_inclination_left_deg", "sagittal condylar inclination, left"),
    ("condylar_inclination_right_deg", "sagittal condylar inclination, right"),
    ("bennett_angle_left_deg", "Bennett angle, left condyle orbiting"),
    ("bennett_angle_right_deg", "Bennett angle, right condyle orbiting"),
    (None, "envelope"),
    ("volume_cm3", "volume"),
    ("bite_force_molar_n", "largest molar bite force, closed"),
    ("bite_force_incisor_20mm_n", "largest incisor bite force at 20 mm gape"),
)
UNIT_WORDS = {"mm": " mm", "deg": "°", "cm3": " cm³", "n": " N"}
#: decimals of the summary (clinical resolution: 0.1 mm, 0.1 deg; 1 N)
SUMMARY_DECIMALS = {"mm": 1, "deg": 1, "cm3": 2, "n": 0}


class ReportError(ValueError):
    """A folder (or a file in it) that a report cannot be made of."""


@cache
def _asset(name: str) -> str:
    """A file shipped beside this module (``report.js``, ``report.css``)."""
    return (resources.files(__package__) / name).read_text(encoding="utf-8")


def write_html(result_dir: Path) -> Path:
    """Write ``result_dir/report.html`` of a complete folder (its manifest present and its
    files unchanged; read under the folder's shared lock) and return its path. The page
    embeds only files the verified manifest lists; a folder holding a symbolic link is
    refused (the page is written without following one)."""
    folder = Path(result_dir)
    if not folder.is_dir():
        raise ReportError(f"{folder}: no such folder")
    links = [p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_symlink()]
    if links:
        raise ReportError(f"{folder}: holds symbolic links ({', '.join(sorted(links)[:5])}); "
                          "the report follows no link: remove them (nothing was changed)")
    with lock.reading(folder):
        try:
            info = manifest.read(folder)
        except manifest.ManifestError as exc:
            raise ReportError(str(exc)) from None
        return _write(folder, info)


def _write(folder: Path, info: dict) -> Path:
    """The page of ``folder``, whose verified manifest is ``info``."""
    listed = set(info["files"])
    tables = _files(folder, listed, (".csv",))
    name = info.get("config_label") or info.get("config_name")
    title = f"Envelope of motion: {name}" if name else f"Results: {folder.resolve().name}"
    if info.get("kind") == "force":  # envelope force
        title = f"Force envelope: {name}"
    body = [f"<h1>{html.escape(title)}</h1>", _headline(folder, info),
            _summary(folder, listed, info)]
    figures = _figures(folder, listed)
    if figures:
        body.append('<section id="figures"><h2>Figures</h2>' + "".join(figures) + "</section>")
    elif info.get("figures") is False:  # a run made with --no-figures
        body.append('<section id="figures"><h2>Figures</h2><p>This run was made without its '
                    "figures (<code>--no-figures</code>): the same command without that flag "
                    "draws them from the recorded movements.</p></section>")
    meshes = _meshes(folder, listed)
    if meshes:
        endpoints = folder / "endpoints.csv"
        points = _point_groups(_read_csv(endpoints)) if "endpoints.csv" in listed else []
        body.append(_viewer(meshes, points))
    jaw = _jaw_data(folder, listed)
    if jaw:
        body.append(_jaw_viewer(jaw))
    if tables:
        body.append('<section id="tables"><h2>Tables</h2>'
                    + "".join(_table(folder, p) for p in tables) + "</section>")
    body.append(_manifest_section(folder, info))
    if meshes or jaw:  # the viewers, once their data are on the page
        body.append(f"<script>{_asset('report.js')}</script>")
    page = _PAGE.format(title=html.escape(title), css=_asset("report.css"),
                        body="\n".join(b for b in body if b))
    return write_text(folder / REPORT_NAME, page)


# -- reading the folder -----------------------------------------------------------------------

def _files(folder: Path, listed: set[str], suffixes) -> list[Path]:
    """The files the manifest lists (``listed``) with these suffixes at the top level and in
    ``border/``, in page order."""
    found = [p for sub in SUBFOLDERS if (folder / sub).is_dir()
             for p in sorted((folder / sub).iterdir())
             if p.suffix.lower() in suffixes and p.relative_to(folder).as_posix() in listed]
    return sorted(found, key=lambda p: (p.parent != folder, p.name != "metrics.csv"))


def _read_json(path: Path) -> dict:
    try:
        return read_json(path)
    except ValueError as exc:
        raise ReportError(str(exc)) from None


def _read_csv(path: Path) -> list[list[str]]:
    try:
        with open(path, newline="", encoding="utf-8") as f:
            return list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ReportError(f"{path}: not readable as CSV ({exc})") from None


def _records(path: Path) -> list[dict[str, str]]:
    """A CSV's rows as dicts of its header (short rows padded with empty cells)."""
    rows = _read_csv(path)
    if not rows:
        return []
    return [dict(zip(rows[0], r + [""] * (len(rows[0]) - len(r)))) for r in rows[1:]]


def _descriptions(csv_path: Path) -> tuple[dict[str, str], str]:
    """Column descriptions and the 'about' text from ``<stem>.columns.json``, if present."""
    side = csv_path.with_suffix(".columns.json")
    if not side.is_file():
        return {}, ""
    data = _read_json(side)
    columns = data.get("columns", data)
    tips = {k: v for k, v in columns.items() if isinstance(v, str)} \
        if isinstance(columns, dict) else {}
    about = data.get("about")
    return tips, about if isinstance(about, str) else ""


def _meshes(folder: Path, listed: set[str]) -> list[dict]:
    """The top-level STL meshes the manifest lists, identical files shown once (envelope.stl
    copies the primary hull), envelope.stl first; vertices rounded to 0.01 mm and shared
    between faces."""
    groups: dict[bytes, list[str]] = {}
    stls = [folder / f for f in listed if "/" not in f and f.lower().endswith(".stl")]
    for path in sorted(stls, key=lambda p: (p.name != "envelope.stl", p.name)):
        groups.setdefault(path.read_bytes(), []).append(path.name)
    meshes = []
    for raw, names in groups.items():
        corners = _stl_triangles(raw, folder / names[0])
        vertices, index = np.unique(np.round(corners, 2), axis=0, return_inverse=True)
        mesh = trimesh.Trimesh(vertices, index.reshape(-1, 3), process=False)
        # closed and consistently wound: the canvas-2-D view may then skip back faces
        closed = bool(mesh.is_watertight and mesh.is_winding_consistent)
        faces = mesh.faces if not closed or mesh.volume > 0 else mesh.faces[:, ::-1]
        meshes.append({"name": " = ".join(names), "triangles": len(faces), "closed": closed,
                       "vertices": vertices.ravel().tolist(), "faces": faces.ravel().tolist()})
    return meshes


def _stl_triangles(raw: bytes, path: Path) -> np.ndarray:
    """The corners (3 per triangle, mm) of a binary STL file."""
    try:
        return stl_triangles(raw)
    except ValueError as exc:
        raise ReportError(f"{path}: {exc}") from None


def _point_groups(rows: list[list[str]]) -> list[dict]:
    """The incisor stopping points of endpoints.csv, one group per status."""
    if not rows or not set(XYZ) <= set(rows[0]):
        return []
    header = rows[0]
    cols = [header.index(c) for c in XYZ]
    status = header.index("status") if "status" in header else None
    groups: dict[str, list[float]] = {}
    for row in rows[1:]:
        try:
            xyz = [float(row[i]) for i in cols]
        except (ValueError, IndexError):
            continue
        if all(map(math.isfinite, xyz)):
            key = row[status] if status is not None and status < len(row) else "stopping point"
            groups.setdefault(key, []).extend(round(v, 2) for v in xyz)
    return [{"status": s, "color": POINT_COLORS[i % len(POINT_COLORS)], "xyz": xyz}
            for i, (s, xyz) in enumerate(sorted(groups.items()))]


def _number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value


# -- numbers as they are shown ----------------------------------------------------------------

def _unit(column: str) -> str | None:
    """The unit suffix of a column name (``_mm``, ``_deg``, ...) that sets its decimals."""
    for unit in sorted(DECIMALS, key=len, reverse=True):
        if column.endswith(f"_{unit}") or re.search(rf"_{unit}_p(05|95)$", column):
            return unit
    return None


def rounded(text: str, column: str = "") -> str:
    """A CSV number as the page shows it: integers as written, others to the decimals of the
    column's unit (:data:`DECIMALS`) or :data:`SIGNIFICANT` digits; never ``-0``; text and
    non-finite values unchanged."""
    value = _number(text)
    if value is None or not math.isfinite(value) or re.fullmatch(r"[+-]?\d+", text.strip()):
        return text
    unit = _unit(column)
    shown = f"{value:.{DECIMALS[unit]}f}" if unit else f"{value:.{SIGNIFICANT}g}"
    if unit is None and "e" in shown and abs(value) < 1e-6:  # round-off of a zero
        shown = "0"
    return "0" if re.fullmatch(r"-0(\.0*)?", shown) else shown


# -- page sections ----------------------------------------------------------------------------

def _headline(folder: Path, info: dict) -> str:
    facts = [f"folder <code>{html.escape(str(folder.resolve()))}</code>"]
    labels = (("config", "config"), ("samples", "samples"), ("design", "design"),
              ("finished", "finished"))
    for key, label in labels:
        if key in info:
            facts.append(f"{label} {html.escape(str(info[key]))}")
    written = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    facts.append(f"report written {written}")
    return f'<p class="facts">{" · ".join(facts)}</p>'


def _counts(info: dict) -> str:
    """The movements' counts of a run's manifest, and how its directions were made."""
    if not {"directions", "settled", "not_settled", "failed"} <= set(info):
        return ""
    hull = info.get("hull", {}) if isinstance(info.get("hull"), dict) else {}
    e = {k: html.escape(str(info[k])) for k in ("directions", "settled", "not_settled", "failed")}
    left_out = "in the hull" if hull.get("include_unsettled") else "left out of the hull"
    text = (f"<b>{e['directions']}</b> movements: <b>{e['settled']}</b> settled, "
            f"{e['not_settled']} not settled ({left_out}), {e['failed']} failed")
    settings = info.get("settings", {})
    if isinstance(settings, dict) and "directions" in settings:
        refinement = info.get("refinement", {})
        rounds = refinement.get("rounds", []) if isinstance(refinement, dict) else []
        try:
            added = int(rounds[-1]["directions"]) - int(rounds[0]["directions"])
        except (IndexError, KeyError, TypeError, ValueError):
            added = 0
        text += (f" (directions: {html.escape(str(settings['directions']))} over the sphere + "
                 f"{html.escape(str(settings.get('midline_directions', 0)))} midline + "
                 f"{added} refinement)")
    if "points" in hull:
        text += (f"; the {html.escape(str(hull.get('primary', '')))} hull of "
                 f"{html.escape(str(hull['points']))} stopping points")
    return f'<p class="counts">{text}</p>'


def _summary_number(value: str, unit: str) -> str:
    number = _number(value)
    if number is None or not math.isfinite(number):
        return "–"
    shown = f"{number:.{SUMMARY_DECIMALS.get(unit, 2)}f}"
    return "0" if re.fullmatch(r"-0(\.0*)?", shown) else shown


def _with_unit(column: str, value: str) -> str:
    """A summary value in its unit, to the clinical resolution (– for none)."""
    unit = column.rsplit("_", 1)[-1]
    shown = _summary_number(value, unit)
    return shown if shown == "–" else html.escape(shown + UNIT_WORDS.get(unit, ""))


def _band(row: dict[str, str], column: str) -> str:
    unit = column.rsplit("_", 1)[-1]
    lo, hi = row.get(f"{column}_p05", ""), row.get(f"{column}_p95", "")
    if not lo or not hi:
        return ""
    return html.escape(f"{_summary_number(lo, unit)}–{_summary_number(hi, unit)}"
                       f"{UNIT_WORDS.get(unit, '')}")


def _metrics_summary(folder: Path, info: dict, tips: dict[str, str]) -> str:
    """The summary table of a run's metrics.csv: the primary envelope and the border
    movements side by side, with their 5-95 % bands where the run has them."""
    rows = {r.get("source", ""): r for r in _records(folder / "metrics.csv")}
    primary = f"envelope_{info.get('hull', {}).get('primary', '')}"
    envelope = rows.get(primary) or next((r for s, r in rows.items()
                                          if s.startswith("envelope_")), None)
    border = rows.get("border_movements")
    columns = [(name, r) for name, r in (("envelope", envelope), ("border movements", border))
               if r is not None]
    if not columns:
        return ""
    bands = any(f"{c}_p05" in r for _, r in columns for c, _ in SUMMARY_ROWS if c)
    head = "".join(f"<th>{html.escape(n)}</th>" + ("<th>5–95 %</th>" if bands else "")
                   for n, _ in columns)
    lines = []
    for column, words in SUMMARY_ROWS:
        if column is None:
            lines.append(f'<tr class="group"><th colspan="{1 + len(columns) * (1 + bands)}">'
                         f"{html.escape(words)}</th></tr>")
            continue
        if not any(column in r for _, r in columns):
            continue
        cells = ""
        for _, r in columns:
            cells += f'<td class="num" data-measure="{html.escape(column)}">' \
                     f"{_with_unit(column, r.get(column, ''))}</td>"
            if bands:
                cells += f'<td class="band">{_band(r, column)}</td>'
        tip = tips.get(column, "")
        lines.append(f'<tr><th title="{html.escape(tip)}">{html.escape(words)}</th>{cells}</tr>')
    return (f'<table class="summary" id="summary-measures"><thead><tr><th>measure</th>{head}'
            f"</tr></thead><tbody>{''.join(lines)}</tbody></table>"
            '<p class="hint">Hover a measure for its definition (docs/posselt.md). The '
            "envelope column measures the settled stopping points and the border movements' "
            "paths; the border movements column those movements alone.</p>")


def _border_summary(path: Path) -> str:
    """The summary of a border folder's border.csv: each movement's excursion and status,
    and the condylar angles read from the protrusion and laterotrusion rows."""
    rows = {r["movement"]: r for r in _records(path) if "movement" in r}
    lines = "".join(
        f"<tr><th>{html.escape(name.replace('_', ' '))}</th>"
        f'<td class="num">{_with_unit("excursion_mm", r.get("excursion_mm", ""))}</td>'
        f"<td>{html.escape(r.get('status', ''))}</td></tr>" for name, r in rows.items())
    angles = ""
    for measure, (movement, side, angle) in CONDYLAR_MEASURES.items():
        value = rows.get(movement, {}).get(f"condyle_{side}_{angle}_deg", "")
        words = dict(SUMMARY_ROWS).get(measure, measure)
        angles += (f'<tr><th>{html.escape(words)}</th><td class="num" data-measure='
                   f'"{measure}">{_with_unit(measure, value)}</td><td></td></tr>')
    return ('<table class="summary" id="summary-border"><thead><tr><th>border movement</th>'
            f"<th>excursion</th><th>status</th></tr></thead><tbody>{lines}{angles}</tbody>"
            "</table>")


def _population_summary(path: Path) -> str:
    """A population's samples flagged ``short_of_border`` (population.csv), if it has that
    column."""
    records = _records(path)
    if not records or "short_of_border" not in records[0]:
        return ""
    flagged = [r for r in records if r["short_of_border"].strip().lower() in ("true", "1")]
    key = next((k for k in ("sample", "sample_id", "label") if k in records[0]),
               next(iter(records[0])))
    text = (f"<b>{len(flagged)}</b> of {len(records)} samples have an envelope protrusion or "
            "laterotrusion more than 2 mm short of their border movement's (a sampling "
            "artefact of too few directions, not biology)")
    if flagged:
        names = ", ".join(html.escape(r[key]) for r in flagged[:50])
        more = f" and {len(flagged) - 50} more" if len(flagged) > 50 else ""
        text += f': <span class="flagged" id="short-of-border">{names}{more}</span>'
    return f'<p class="counts" id="population-flags">{text}</p>'


def _summary(folder: Path, listed: set[str], info: dict) -> str:
    """The answer first: clinical measures, counts, flagged samples (what the folder has)."""
    parts = [_counts(info)]
    if "metrics.csv" in listed:
        parts.append(_metrics_summary(folder, info, _descriptions(folder / "metrics.csv")[0]))
    elif "border.csv" in listed:
        parts.append(_border_summary(folder / "border.csv"))
    if "population.csv" in listed:
        parts.append(_population_summary(folder / "population.csv"))
    parts = [p for p in parts if p]
    if not parts:
        return ""
    return '<section id="summary"><h2>Summary</h2>' + "".join(parts) + "</section>"


def _viewer(meshes: list[dict], points: list[dict]) -> str:
    data = {"meshes": meshes, "points": points, "axes": AXES, "color": MESH_COLOR,
            "single": True, "mark": {"name": "intercuspal position", "xyz": [0, 0, 0]}}
    controls = []
    if len(meshes) > 1:
        options = "".join(f'<option value="{i}">{html.escape(m["name"])}</option>'
                          for i, m in enumerate(meshes))
        controls.append(f'<label>mesh <select id="envelope-mesh">{options}</select></label>')
    if points:
        legend = "".join(f'<span class="swatch" style="background:{g["color"]}"></span>'
                         f'{html.escape(g["status"])} ({len(g["xyz"]) // 3}) '
                         for g in points)
        controls.append('<label><input type="checkbox" id="envelope-points" checked> '
                        f"stopping points</label> <span>{legend}</span>")
    controls.append('<button type="button" id="envelope-reset">reset view</button>')
    return (
        '<section id="viewer"><h2>Envelope of motion (3-D)</h2>'
        f'<p class="controls">{" ".join(controls)}</p>'
        '<div class="view" id="envelope-wrap">'
        '<canvas id="envelope-view" role="img" aria-label="3-D view of the envelope mesh">'
        "</canvas><canvas id=\"envelope-axes\" class=\"overlay\" aria-hidden=\"true\">"
        "</canvas></div>"
        '<p class="hint">Drag to rotate, wheel to zoom, double-click to reset. Skull frame: '
        "x anterior, y left, z superior; mm, displacement of the lower incisor from the "
        "intercuspal position (+).</p>"
        "<noscript><p>The 3-D view needs JavaScript.</p></noscript>"
        f"{_json_script('envelope-data', data)}</section>")


def _json_script(element_id: str, data: dict) -> str:
    text = json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")
    return f'<script type="application/json" id="{element_id}">{text}</script>'


def _jaw_data(folder: Path, listed: set[str]) -> dict | None:
    """The replay's data: the shipped bones, the muscles' lines of action (muscles.csv) and
    each border movement's poses (paths.csv), from ``border/`` of a run or a border folder's
    top level; None without both files."""
    sub = next((s for s in ("border/", "") if f"{s}paths.csv" in listed
                and f"{s}muscles.csv" in listed), None)
    if sub is None:
        return None
    lines = []
    for r in _records(folder / f"{sub}muscles.csv"):
        try:
            a = [float(r[f"origin_{c}_mm"]) for c in "xyz"]
            b = [float(r[f"insertion_{c}_mm"]) for c in "xyz"]
        except (KeyError, ValueError):
            continue
        bodies = [None if r.get(k) == "skull" else r.get(k)
                  for k in ("origin_body", "insertion_body")]
        lines.append({"name": r.get("muscle", ""), "a": a, "b": b, "bodies": bodies,
                      "color": muscle_colour(r.get("muscle", ""))})
    poses: dict[str, dict] = {}
    for r in _records(folder / f"{sub}paths.csv"):
        try:
            angles = np.radians([float(r[k]) for k in ("azimuth_deg", "elevation_deg",
                                                       "roll_deg")])
            t = [round(float(r[f"mandible_translation_{c}_mm"]), 3) for c in "xyz"]
            h = [round(float(r.get(f"hyoid_translation_{c}_mm") or 0.0), 3) for c in "xyz"]
            time = float(r["time_s"])
        except (KeyError, ValueError):
            continue
        pose = poses.setdefault(r["movement"], {"movement": r["movement"], "time_s": [],
                                                "rotation": [], "translation_mm": [],
                                                "hyoid_mm": []})
        pose["time_s"].append(round(time, 4))
        pose["rotation"].append(np.round(pose_matrix(angles[None])[0], 6).ravel().tolist())
        pose["translation_mm"].append(t)
        pose["hyoid_mm"].append(h)
    if not poses:
        return None
    fit = _bone_fit_mm(lines)
    meshes = []
    for name in anatomy.BONES if fit <= BONE_FIT_MM else ():
        vertices, faces = anatomy.bone(name)
        meshes.append({"name": name, "body": BONE_BODIES[name], "color": BONE_COLORS[name],
                       "closed": False, "triangles": len(faces),
                       "vertices": np.round(vertices, 2).ravel().tolist(),
                       "faces": faces.ravel().tolist()})
    return {"meshes": meshes, "lines": lines, "poses": list(poses.values()), "axes": AXES,
            "fit_mm": round(fit, 2),
            "color": MESH_COLOR, "single": False, "source": anatomy.about(),
            "focus": ["maxilla", "mandible"], "home": {"yaw": -0.45, "pitch": 0.15, "zoom": 1}}


def _bone_fit_mm(lines: list[dict]) -> float:
    """How well the shipped mandible fits the config: the median distance [mm] of the
    muscles' mandibular insertions from its nearest vertex (inf without one)."""
    ends = [line["b"] for line in lines if line["bodies"][1] == "mandible"]
    if not ends:
        return math.inf
    vertices = anatomy.bone("mandible")[0]
    gaps = np.linalg.norm(np.array(ends)[:, None] - vertices[None], axis=2).min(axis=1)
    return float(np.median(gaps))


def _jaw_viewer(data: dict) -> str:
    bones = " ".join(f'<label><input type="checkbox" id="jaw-show-{i}" checked> '
                     f'{html.escape(m["name"])}</label>' for i, m in enumerate(data["meshes"]))
    options = "".join(f'<option value="{i}">{html.escape(p["movement"].replace("_", " "))}'
                      "</option>" for i, p in enumerate(data["poses"]))
    frames = len(data["poses"][0]["time_s"])
    about = data["source"]
    return (
        '<section id="jaw"><h2>The jaw (3-D): border movements replayed</h2>'
        f'<p class="controls">{bones} <label><input type="checkbox" id="jaw-lines" checked> '
        "muscles' lines of action</label> "
        '<button type="button" id="jaw-reset">reset view</button></p>'
        f'<p class="replay"><label>movement <select id="jaw-movement">{options}</select>'
        '</label><button type="button" id="jaw-play">play / pause</button>'
        f'<input type="range" id="jaw-time" min="0" max="{frames - 1}" value="0" step="1" '
        'aria-label="time in the movement"><span id="jaw-time-label">0.00 s</span></p>'
        '<div class="view" id="jaw-wrap">'
        '<canvas id="jaw-view" role="img" aria-label="3-D view of the skull, mandible and '
        'muscles"></canvas><canvas id="jaw-axes" class="overlay" aria-hidden="true"></canvas>'
        "</div>"
        '<p class="hint">Drag to rotate, wheel to zoom, double-click to reset. The mandible '
        "moves with its pose every 10 ms (border/paths.csv); muscles' ends on the mandible "
        "move with it, the hyoid and its muscles' ends follow the hyoid's centre (its "
        "rotation is not shown). Meshes: "
        f"{html.escape(about.get('source', ''))}, decimated "
        f"(tools/build_meshes.py); licence: {html.escape(about.get('licence', ''))}. "
        f"{_fit_words(data['fit_mm'])}</p>"
        f"{_json_script('jaw-data', data)}</section>")


def _fit_words(fit_mm: float) -> str:
    if fit_mm <= BONE_FIT_MM:
        return (f"They are the data's bones, unscaled: this jaw's mandibular insertions lie "
                f"{fit_mm:.1f} mm (median) from the mandible's surface.")
    return (f"The bones are not drawn: this jaw's mandibular insertions lie {fit_mm:.1f} mm "
            f"(median) from the shipped mandible (more than {BONE_FIT_MM:g} mm: another "
            "geometry or a jaw_scale); the muscles' lines are.")


def _figures(folder: Path, listed: set[str]) -> list[str]:
    """Each listed figure once (the smaller of its SVG and PNG: a bar chart's SVG is 3 MB,
    its PNG 0.1 MB) as a data URI image: :data:`FIGURE_ORDER` first, the rest by name,
    ``border/``'s bars folded."""
    files = _files(folder, listed, tuple(FIGURE_TYPES))
    rank = list(FIGURE_TYPES)
    chosen: dict[Path, Path] = {}
    for path in sorted(files, key=lambda p: (p.stat().st_size, rank.index(p.suffix.lower()))):
        chosen.setdefault(path.with_suffix(""), path)

    def order(p: Path):
        stem = p.stem
        return (stem.startswith("bars_"), stem not in FIGURE_ORDER,
                FIGURE_ORDER.index(stem) if stem in FIGURE_ORDER else 0, p.parent != folder,
                p.name)
    shown, bars = [], []
    for path in sorted((p for p in files if chosen[p.with_suffix("")] == p), key=order):
        rel = path.relative_to(folder).as_posix()
        uri = (f"data:{FIGURE_TYPES[path.suffix.lower()]};base64,"
               f"{base64.b64encode(path.read_bytes()).decode('ascii')}")
        item = (f'<figure><img src="{uri}" alt="{html.escape(rel)}">'
                f"<figcaption>{html.escape(rel)}</figcaption></figure>")
        (bars if path.stem.startswith("bars_") else shown).append(item)
    if bars:
        shown.append(f"<details><summary>each border movement's muscles at its end "
                     f"({len(bars)} figures)</summary>{''.join(bars)}</details>")
    return shown


def _cell(text: str, numeric: bool, column: str) -> str:
    if numeric:
        shown = rounded(text, column)
        tip = f' title="{html.escape(text)}"' if shown != text else ""
        return f'<td class="num"{tip}>{html.escape(shown)}</td>'
    if len(text) > LONG_TEXT:  # one line, cut short; the whole text as its tooltip
        return f'<td class="long" title="{html.escape(text)}">{html.escape(text)}</td>'
    return f"<td>{html.escape(text)}</td>"


def _table(folder: Path, path: Path) -> str:
    rel = path.relative_to(folder).as_posix()
    rows = _read_csv(path)
    header, body = (rows[0], rows[1:]) if rows else ([], [])
    tips, about = _descriptions(path)
    numeric = [any(r[j] for r in body if j < len(r))
               and all(_number(r[j]) is not None for r in body if j < len(r) and r[j])
               for j in range(len(header))]
    ths = "".join(f'<th title="{html.escape(tips[c])}">{html.escape(c)}</th>' if c in tips
                  else f"<th>{html.escape(c)}</th>" for c in header)
    trs = "".join("<tr>" + "".join(_cell(v, j < len(numeric) and numeric[j],
                                         header[j] if j < len(header) else "")
                                   for j, v in enumerate(r)) + "</tr>" for r in body)
    table_id = "table-" + re.sub(r"[^A-Za-z0-9]+", "-", rel.removesuffix(".csv")).strip("-")
    caption = f"<code>{html.escape(rel)}</code>: {len(body)} rows"
    if about:
        caption += f" — {html.escape(about)}"
    opened = " open" if len(body) <= FOLD_ROWS else ""
    return (f'<details class="table"{opened}><summary class="caption">{caption}</summary>'
            f'<div class="scroll"><table id="{table_id}"><thead><tr>{ths}</tr></thead>'
            f"<tbody>{trs}</tbody></table></div></details>")


def _flatten(data: dict, prefix: str = ""):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        elif isinstance(value, list):
            yield f"{prefix}{key}", ", ".join(map(str, value))
        else:
            yield f"{prefix}{key}", "" if value is None else str(value)


def _manifest_section(folder: Path, info: dict) -> str:
    """The run's record: its settings, versions and dates; the files with their sizes and
    sha256 (and the config's hash) folded away."""
    record = {k: v for k, v in info.items() if k != "files"}
    rows = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                   for k, v in _flatten(record))
    files = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                    for k, v in _flatten({"files": info.get("files", {})}))
    config = folder / "config.json"
    details = ""
    if config.is_file():
        details = ("<details><summary><code>config.json</code> (the full config of the run)"
                   f"</summary><pre>{html.escape(config.read_text(encoding='utf-8'))}</pre>"
                   "</details>")
    return (f'<section id="run"><h2>Run (<code>manifest.json</code>)</h2>'
            '<details><summary>settings, versions and dates</summary>'
            f'<table class="manifest" id="manifest"><tbody>{rows}</tbody></table></details>'
            f'<details><summary>files, their sizes and sha256 ({len(info.get("files", {}))})'
            f'</summary><table class="manifest" id="manifest-files"><tbody>{files}</tbody>'
            f"</table></details>{details}</section>")


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style>
</head>
<body>
{body}
</body>
</html>
"""
