"""report.html of a result folder: self-contained, figures and tables, clear errors for bad
folders, and the 3-D view drawn by a headless Chromium."""

import base64
import csv
import html
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import trimesh
from matplotlib import image

from envelope.explore import manifest
from envelope.explore.border import BORDER_DIRECTIONS
from envelope.cli import main
from envelope.outputs.movements import pose_matrix
from envelope.outputs.report import ReportError, rounded, write_html

BROWSERS = ("chromium", "chromium-browser", "google-chrome")

N_BORDER = len(BORDER_DIRECTIONS) + 1  # and the retruded contact position


def html_alt(text: str) -> str:
    return html.unescape(text)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


class Page(HTMLParser):
    """What the tests read from a page: src/href values, tables (cell texts, header tooltips
    and each cell's tooltip or text: the value as written, by table id), the viewer canvases'
    attributes and the scripts' text (by id)."""

    def __init__(self, text: str):
        super().__init__()
        self.refs, self.tables, self.tips, self.scripts = [], {}, {}, {}
        self.written = {}
        self.canvas = self.jaw = None
        self._table = self._row = self._cell = self._script = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.refs += [(tag, v) for k, v in attrs if k in ("src", "href")]
        if tag == "table":
            self._table = a.get("id", f"#{len(self.tables)}")
            self.tables[self._table], self.tips[self._table] = [], {}
            self.written[self._table] = []
        elif tag == "tr" and self._table:
            self._row, self._written = [], []
            self.tables[self._table].append(self._row)
            self.written[self._table].append(self._written)
        elif tag in ("th", "td") and self._row is not None:
            self._cell, self._title = [], a.get("title")
        elif tag == "canvas" and a.get("id") == "envelope-view":
            self.canvas = a
        elif tag == "canvas" and a.get("id") == "jaw-view":
            self.jaw = a
        elif tag == "script":
            self._script = a.get("id", "")
            self.scripts[self._script] = ""

    def handle_endtag(self, tag):
        if tag in ("th", "td") and self._cell is not None:
            text = "".join(self._cell)
            self._row.append(text)
            self._written.append(self._title if tag == "td" and self._title else text)
            if tag == "th" and self._title:
                self.tips[self._table][text] = self._title
            self._cell = None
        elif tag == "tr":
            self._row = None
        elif tag == "table":
            self._table = None
        elif tag == "script":
            self._script = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        if self._script is not None:
            self.scripts[self._script] += data


@pytest.fixture(scope="module")
def result(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report") / "run"
    assert main(["run", "--config", "configs/koolstra2001.toml", "--directions", "24",
                 "--midline-directions", "0", "--refine-tolerance-mm", "0",
                 "--duration", "0.2", "--workers", "1", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def report(result) -> Path:
    path = write_html(result)
    assert path == result / "report.html"
    return path


@pytest.fixture(scope="module")
def page(report) -> Page:
    return Page(report.read_text(encoding="utf-8"))


def test_page_is_self_contained_with_every_figure_embedded(result, report, page):
    text = report.read_text(encoding="utf-8")
    assert "<link" not in text and "@import" not in text and "url(" not in text
    assert page.refs and all(v.startswith("data:") for _, v in page.refs), \
        [v[:60] for _, v in page.refs if not v.startswith("data:")]
    figures = {p.with_suffix("") for sub in (result, result / "border")
               for p in sub.iterdir() if p.suffix in (".png", ".svg")}
    images = [v for tag, v in page.refs if tag == "img"]
    # posselt, the gothic arch, the condylar paths and the bars of every border movement
    assert len(figures) == 3 + N_BORDER and len(images) == len(figures)
    # the answer first: the summary, then Posselt's figure, the condylar paths, the arch
    assert text.index('id="summary"') < text.index('id="figures"') < text.index('id="viewer"')
    order = [html_alt(v).rsplit(".", 1)[0]
             for v in re.findall(r'<img src="[^"]*" alt="([^"]*)"', text)]
    assert order[:3] == ["posselt", "border/condylar", "gothic_arch"], order
    # each figure the smaller of its SVG and PNG (a bar chart's SVG is 3 MB, its PNG 0.2 MB)
    for rel in re.findall(r'<img src="[^"]*" alt="([^"]*)"', text):
        stem = (result / html_alt(rel)).with_suffix("")
        sizes = {ext: stem.with_suffix(ext).stat().st_size for ext in (".png", ".svg")}
        assert sizes[(result / html_alt(rel)).suffix] == min(sizes.values()), rel
    for uri in images:
        head, data = uri.split(",", 1)
        raw = base64.b64decode(data)
        assert (head == "data:image/svg+xml;base64" and b"<svg" in raw[:2000]) or \
            (head == "data:image/png;base64" and raw.startswith(b"\x89PNG"))


def test_tables_hold_every_csv_with_the_metrics_values(result, page):
    metrics = page.tables["table-metrics"]
    with open(result / "metrics.csv", newline="") as f:
        written = list(csv.reader(f))
    assert page.written["table-metrics"] == written  # header and values as written (tooltips)
    for row, shown in zip(written[1:], metrics[1:]):  # shown rounded by their unit
        assert shown == [rounded(v, c) if _is_number(v) else v for v, c in zip(row, written[0])]
    values = pd.read_csv(result / "metrics.csv").set_index("source")
    written = page.written["table-metrics"]
    row = dict(zip(written[0], next(r for r in written if r[0] == "envelope_alpha")))
    assert float(row["volume_cm3"]) == pytest.approx(values.loc["envelope_alpha", "volume_cm3"])
    assert len(page.tables["table-endpoints"]) == 1 + 24
    assert len(page.tables["table-border-border"]) == 1 + N_BORDER
    descriptions = json.loads((result / "metrics.columns.json").read_text())["columns"]
    assert page.tips["table-metrics"]["volume_cm3"] == descriptions["volume_cm3"]


def test_manifest_summary_names_config_hash_settings_versions_and_dates(result, page):
    manifest = json.loads((result / "manifest.json").read_text())
    shown = dict(page.tables["manifest"])
    assert shown["config_name"] == manifest["config_name"] == "koolstra2001"
    assert shown["config_hash"] == manifest["config_hash"]
    assert shown["settings.directions"] == "24" and shown["settings.duration_s"] == "0.2"
    assert shown["versions.numpy"] == np.__version__
    assert shown["started"] == manifest["started"] and shown["finished"] == manifest["finished"]


def test_viewer_data_holds_the_envelope_mesh_and_stopping_points(result, page):
    data = json.loads(page.scripts["envelope-data"])
    first = data["meshes"][0]
    assert first["name"] == "envelope.stl = envelope_alpha.stl"  # the copy is shown once
    assert [m["name"] for m in data["meshes"]] == [first["name"], "envelope_convex.stl"]
    stl = trimesh.load_mesh(result / "envelope.stl")
    vertices = np.reshape(first["vertices"], (-1, 3))
    faces = np.reshape(first["faces"], (-1, 3))
    assert first["triangles"] == len(faces) == len(stl.faces) and first["closed"]
    assert np.array_equal(vertices, np.round(vertices, 2))
    # the same triangles as the file, to the 0.01 mm rounding
    assert np.allclose(np.sort(vertices[faces].reshape(-1, 3), axis=0),
                       np.sort(stl.vertices[stl.faces].reshape(-1, 3), axis=0), atol=0.006)
    endpoints = pd.read_csv(result / "endpoints.csv")
    assert sum(len(g["xyz"]) // 3 for g in data["points"]) == len(endpoints)
    assert {g["status"] for g in data["points"]} == set(endpoints["status"])
    assert data["axes"] == ["x anterior", "y left", "z superior"]


def test_any_folder_with_a_manifest_renders_without_the_viewer(result, tmp_path):
    folder = tmp_path / "comparison"
    (folder / "border").mkdir(parents=True)
    pd.DataFrame({"config": ["a", "b"], "volume_cm3": [1.5, 2.25],
                  "what_limited": ["teeth", "joint"]}).to_csv(folder / "comparison.csv",
                                                              index=False)
    shutil.copy(result / "posselt.png", folder / "volumes.png")
    shutil.copy(result / "border" / "bars_opening.svg", folder / "border" / "bars.svg")
    manifest.write(folder, "compare", "k", {"kind": "comparison"},
                   [p for p in folder.rglob("*") if p.is_file()])
    page = Page(write_html(folder).read_text(encoding="utf-8"))
    assert page.canvas is None and "envelope-data" not in page.scripts
    assert page.tables["table-comparison"] == [["config", "volume_cm3", "what_limited"],
                                               ["a", "1.50", "teeth"], ["b", "2.25", "joint"]]
    assert page.tips["table-comparison"] == {}  # no columns.json: no tooltips
    assert [v.split(";")[0] for t, v in page.refs if t == "img"] == ["data:image/png",
                                                                      "data:image/svg+xml"]


def _folder(tmp_path: Path, files: dict[str, bytes]) -> Path:
    """A folder of ``files`` and, unless they hold one, a manifest covering them all."""
    folder = tmp_path / "res"
    folder.mkdir()
    for name, data in files.items():
        (folder / name).write_bytes(data)
    if files and "manifest.json" not in files:
        manifest.write(folder, "test", "k", {"kind": "test"}, [folder / name for name in files])
    return folder


@pytest.mark.parametrize("files, words", [
    (None, ["no such folder"]),
    ({}, ["incomplete: no manifest.json"]),
    ({"manifest.json": b"{not json"}, ["manifest.json", "JSON"]),
    ({"manifest.json": b"[1, 2]"}, ["manifest.json", "JSON object"]),
    ({"manifest.json": b'{"config_name": "old"}'}, ["manifest.json", "lists no files"]),
    ({"sweep.csv": b"a,b\n1,2\n", "envelope.stl": b"\0" * 80 + b"\5\0\0\0" + b"\0" * 60},
     ["envelope.stl", "binary STL", "5 triangles"]),
    ({"sweep.csv": b"a,b\n1,2\n", "envelope.stl": b"\0" * 84}, ["envelope.stl", "no triangles"]),
    ({"sweep.csv": b"a\n\xff\xfe\n"}, ["sweep.csv", "CSV"]),
    ({"sweep.csv": b"a\n1\n", "sweep.columns.json": b"{"}, ["sweep.columns.json", "JSON"]),
])
def test_bad_folders_are_refused_naming_the_folder_and_what_is_wrong(tmp_path, files, words):
    folder = tmp_path / "missing" if files is None else _folder(tmp_path, files)
    with pytest.raises(ReportError) as err:
        write_html(folder)
    assert isinstance(err.value, ValueError)
    message = str(err.value)
    assert str(folder) in message and all(w in message for w in words), message
    assert not (folder / "report.html").exists()


@pytest.mark.parametrize("damage, words", [
    (lambda f: (f / "manifest.json").unlink(), "incomplete: no manifest.json"),
    (lambda f: (f / "envelope.stl").unlink(), "envelope.stl is missing"),
    (lambda f: (f / "endpoints.csv").write_text("direction_id\n"), "endpoints.csv was altered"),
])
def test_an_incomplete_or_altered_result_is_refused(result, tmp_path, capsys, damage, words):
    folder = tmp_path / "res"
    shutil.copytree(result, folder, ignore=shutil.ignore_patterns("report.html"))
    damage(folder)
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert words in err and str(folder) in err and len(err.splitlines()) == 1
    assert not (folder / "report.html").exists()


# -- in a real browser ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser() -> str:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    pytest.skip(f"no Chromium installed: none of {', '.join(BROWSERS)} is on PATH "
                "(.ci/run installs Debian's chromium where apt-get is available)")


def _chromium(browser: str, tmp_path: Path, url: str, *args: str) -> str:
    """Run headless Chromium on ``url`` and return its stdout."""
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--disable-dev-shm-usage", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
           "--virtual-time-budget=5000", *args, url]
    done = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, f"{' '.join(cmd)}: exit {done.returncode}, {done.stderr[-2000:]}"
    return done.stdout


# "" lets the page choose (WebGL where Chromium offers it); canvas2d is its fallback.
RENDERERS = [("", {"webgl", "canvas2d"}), ("?renderer=canvas2d", {"canvas2d"})]


@pytest.mark.parametrize("query, renderers", RENDERERS)
def test_chromium_draws_the_3d_view(browser, report, page, tmp_path, query, renderers):
    dom = _chromium(browser, tmp_path, report.as_uri() + query, "--dump-dom")
    canvas = Page(dom).canvas
    assert canvas is not None, dom[-2000:]
    data = json.loads(page.scripts["envelope-data"])
    assert canvas.get("data-ready") == "1", canvas
    assert int(canvas["data-triangles"]) == data["meshes"][0]["triangles"] > 0
    assert int(canvas["data-points"]) == 24
    assert canvas["data-renderer"] in renderers
    if canvas["data-renderer"] == "canvas2d":
        assert canvas.get("data-fallback"), "the fallback to canvas 2-D must say why"


def _alone(report: Path, section: str, tmp_path: Path) -> Path:
    """A copy of the (self-contained) page showing only one section, to screenshot it."""
    text = report.read_text(encoding="utf-8").replace(
        "</style>", f"section:not(#{section}), h1, .facts {{ display: none; }}</style>", 1)
    out = tmp_path / f"{section}.html"
    out.write_text(text, encoding="utf-8")
    return out


@pytest.mark.parametrize("query, renderers", RENDERERS)
def test_chromium_screenshot_shows_the_shaded_mesh(browser, report, tmp_path, query, renderers):
    shot = tmp_path / "shot.png"
    _chromium(browser, tmp_path, _alone(report, "viewer", tmp_path).as_uri() + query,
              "--window-size=1000,800", f"--screenshot={shot}")
    rgb = image.imread(shot)[..., :3]
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    # the bone-coloured mesh (red > green > blue at every shade) fills part of the first screen
    mesh = (r > b + 0.05) & (g >= b) & (g <= r)
    assert mesh.mean() > 0.01, f"only {mesh.mean():.2%} of the screenshot shows the mesh"


def _paths_pose(result: Path, movement: str, frame: int) -> np.ndarray:
    """The mandible's pose (R by rows, then t) of paths.csv's row ``frame`` of ``movement``."""
    rows = pd.read_csv(result / "border" / "paths.csv")
    row = rows[rows["movement"] == movement].iloc[frame]
    R = pose_matrix(np.radians(row[["azimuth_deg", "elevation_deg", "roll_deg"]].to_numpy(
        float))[None])[0]
    return np.concatenate([R.ravel(), row[[f"mandible_translation_{c}_mm" for c in "xyz"]]
                           .to_numpy(float)])


@pytest.mark.parametrize("query, renderers", RENDERERS)
def test_chromium_replays_a_border_movement_with_the_slider(browser, result, report, page,
                                                            tmp_path, query, renderers):
    data = json.loads(page.scripts["jaw-data"])
    assert [m["name"] for m in data["meshes"]] == ["cranium", "maxilla", "mandible", "hyoid"]
    assert len(data["lines"]) == len(pd.read_csv(result / "border" / "muscles.csv"))
    last = len(data["poses"][0]["time_s"]) - 1
    # the slider set as a reader sets it (its input event), at the end of the opening
    url = report.as_uri() + (query or "?") + f"&movement=opening&frame={last}"
    jaw = Page(_chromium(browser, tmp_path, url, "--dump-dom")).jaw
    assert jaw is not None and jaw.get("data-ready") == "1", jaw
    assert jaw["data-renderer"] in renderers and jaw["data-movement"] == "opening"
    assert int(jaw["data-frame"]) == last and int(jaw["data-meshes"]) == 4
    assert int(jaw["data-lines"]) == len(data["lines"])
    shown = np.array(json.loads(jaw["data-mandible"]))
    # the pose drawn is paths.csv's (rotation to 1e-6, translation to the 0.001 mm the page
    # carries)
    np.testing.assert_allclose(shown, _paths_pose(result, "opening", last), atol=2e-3)
    # and the mandible moved there from the start: turned about y (elevation) and shifted
    start = _paths_pose(result, "opening", 0)
    assert abs(shown[2] - start[2]) > 0.1 and np.abs(shown[9:] - start[9:]).max() > 1


def test_chromium_screenshot_shows_the_mandible_move(browser, report, tmp_path):
    frames = []
    for frame in (0, 40):
        shot = tmp_path / f"jaw{frame}.png"
        _chromium(browser, tmp_path, _alone(report, "jaw", tmp_path).as_uri()
                  + f"?movement=opening&frame={frame}", "--window-size=1000,800",
                  f"--screenshot={shot}")
        rgb = image.imread(shot)[..., :3]
        r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
        frames.append((r > b + 0.2) & (g > b + 0.1))  # the mandible's tan (0.93, 0.78, 0.52)
    # measured: the mandible fills 2.9 % of the screen closed, 3.0 % opened; 2.1 % of the
    # pixels changed (a still mandible: 0)
    assert frames[0].mean() > 0.01 and frames[1].mean() > 0.01
    assert (frames[0] != frames[1]).mean() > 0.005


# -- the summary ------------------------------------------------------------------------------

def test_summary_leads_with_the_clinical_measures_and_the_counts(result, report, page):
    text = report.read_text(encoding="utf-8")
    info = json.loads((result / "manifest.json").read_text())
    metrics = pd.read_csv(result / "metrics.csv").set_index("source")
    summary = {r[0]: r[1:] for r in page.tables["summary-measures"][1:]}
    assert page.tables["summary-measures"][0] == ["measure", "envelope", "border movements"]
    for measure, words in (("interincisal_opening_mm", "maximal interincisal opening"),
                           ("protrusion_contact_mm", "protrusion, teeth in contact"),
                           ("condylar_inclination_left_deg", "sagittal condylar inclination, "
                                                             "left")):
        unit = " mm" if measure.endswith("_mm") else "°"
        assert summary[words] == [f"{metrics.loc[s, measure]:.1f}{unit}"
                                  for s in ("envelope_alpha", "border_movements")]
    assert summary["volume"] == [f"{metrics.loc['envelope_alpha', 'volume_cm3']:.2f} cm³", "–"]
    counts = re.search(r'<p class="counts">(.*?)</p>', text).group(1)
    assert re.sub("<[^>]+>", "", counts).startswith(
        f"{info['directions']} movements: {info['settled']} settled, {info['not_settled']} "
        f"not settled (left out of the hull), {info['failed']} failed (directions: 24 over "
        "the sphere + 0 midline + 0 refinement)")
    # the hashes folded away, after the answer
    assert text.index('id="summary"') < text.index("<summary>files, their sizes and sha256")
    assert text.index("<summary>files, their sizes and sha256") < text.index(
        info["files"]["endpoints.csv"]["sha256"])


def test_summary_shows_the_bands_and_the_samples_short_of_their_border(tmp_path):
    folder = tmp_path / "bands"
    folder.mkdir()
    pd.DataFrame({"source": ["envelope_alpha", "border_movements"],
                  "interincisal_opening_mm": [38.04, 32.0],
                  "interincisal_opening_mm_p05": [33.26, 29.0],
                  "interincisal_opening_mm_p95": [41.0, 35.55]}).to_csv(folder / "metrics.csv",
                                                                       index=False)
    pd.DataFrame({"sample": [0, 1, 2], "protrusion_contact_mm": [9.8, 4.97, 9.1],
                  "short_of_border": [False, True, False]}).to_csv(
        folder / "population.csv", index=False)
    manifest.write(folder, "test", "k", {"kind": "test", "hull": {"primary": "alpha"}},
                   [folder / "metrics.csv", folder / "population.csv"])
    text = write_html(folder).read_text(encoding="utf-8")
    page = Page(text)
    assert page.tables["summary-measures"][:3] == [
        ["measure", "envelope", "5–95 %", "border movements", "5–95 %"],
        ["clinical measures"],
        ["maximal interincisal opening", "38.0 mm", "33.3–41.0 mm", "32.0 mm", "29.0–35.5 mm"]]
    flags = re.sub("<[^>]+>", "", re.search(r'id="population-flags">(.*?)</p>', text).group(1))
    assert flags.startswith("1 of 3 samples") and flags.endswith(": 1")


@pytest.mark.parametrize("text, column, shown", [
    ("-1.22123e-10", "incisor_x_mm", "0"), ("-1.22123e-10", "activation_masseter", "0"),
    ("32.0232", "interincisal_opening_mm", "32.02"), ("411.02", "bite_force_molar_n", "411.0"),
    ("5.24316", "volume_cm3", "5.24"), ("0.313099", "direction_x", "0.3131"),
    ("24", "direction_id", "24"), ("nan", "x_mm", "nan"), ("teeth", "limited_by", "teeth"),
    ("-0.004", "incisor_z_mm", "0"), ("1.5", "jaccard", "1.5"), ("2.5", "opening_mm_p95", "2.50"),
])
def test_numbers_are_rounded_to_what_they_mean(text, column, shown):
    assert rounded(text, column) == shown


def test_the_viewer_and_style_ship_as_package_data(report):
    from importlib import resources
    text = report.read_text(encoding="utf-8")
    for name in ("report.js", "report.css"):
        asset = (resources.files("envelope.outputs") / name).read_text(encoding="utf-8")
        assert asset.strip() and asset in text  # embedded whole, once
        assert text.count(asset) == 1


def test_a_run_without_figures_says_so_and_how_to_draw_them(report, tmp_path):
    """A folder of `envelope run --no-figures` (its manifest says ``"figures": false``): the
    page says the figures were left out and how to draw them, and embeds no image."""
    out = tmp_path / "bare"
    assert main(["run", "--config", "configs/koolstra2001.toml", "--directions", "24",
                 "--midline-directions", "0", "--refine-tolerance-mm", "0",
                 "--duration", "0.2", "--workers", "1", "--no-figures", "--out", str(out)]) == 0
    text = write_html(out).read_text(encoding="utf-8")
    assert "<img" not in text and "without its figures (<code>--no-figures</code>)" in text
    assert "--no-figures" not in report.read_text(encoding="utf-8")  # a figured run's


def test_a_border_folder_shows_its_movements_angles_and_the_replay(jaw, border_movements,
                                                                   tmp_path):
    from envelope.analysis.condylar import condylar_measures
    from envelope.outputs.movements import border_files

    out = tmp_path / "border"
    table, files = border_files(jaw, out, 60.0, subfolders=False, movements=border_movements,
                                figures=False)
    manifest.write(out, "border", "k", {"config_name": "koolstra2001"}, files)
    page = Page(write_html(out).read_text(encoding="utf-8"))
    rows = {r[0]: r[1:] for r in page.tables["summary-border"][1:]}
    excursion = table.set_index("movement")["excursion_mm"]
    assert rows["opening"] == [f"{excursion['opening']:.1f} mm", "stopped"]
    angles = condylar_measures(border_movements)
    assert rows["sagittal condylar inclination, left"][0] == \
        f"{angles['condylar_inclination_left_deg']:.1f}°"
    assert rows["Bennett angle, right condyle orbiting"][0] == \
        f"{angles['bennett_angle_right_deg']:.1f}°"
    data = json.loads(page.scripts["jaw-data"])  # the replay, without an envelope view
    assert page.canvas is None and page.jaw is not None
    assert [p["movement"] for p in data["poses"]] == list(border_movements)


def test_bones_that_do_not_fit_the_jaw_are_left_out(result, tmp_path):
    from envelope.outputs.report import BONE_FIT_MM

    folder = tmp_path / "moved"
    shutil.copytree(result / "border", folder, ignore=shutil.ignore_patterns("manifest.json"))
    muscles = pd.read_csv(folder / "muscles.csv")
    muscles[["insertion_x_mm", "origin_x_mm"]] += 30.0  # another jaw, 30 mm forward
    muscles.to_csv(folder / "muscles.csv", index=False)
    manifest.write(folder, "test", "k", {"kind": "test"},
                   [p for p in folder.rglob("*") if p.is_file()])
    text = write_html(folder).read_text(encoding="utf-8")
    data = json.loads(Page(text).scripts["jaw-data"])
    assert data["meshes"] == [] and data["fit_mm"] > BONE_FIT_MM and data["lines"]
    assert "The bones are not drawn" in text
    here = json.loads(Page(write_html(result).read_text(encoding="utf-8")).scripts["jaw-data"])
    assert here["fit_mm"] < 1.0 and len(here["meshes"]) == 4  # measured 0.87 mm
