"""envelope population on tiny populations (16 directions, 0.2 s movements, no midline):
its outputs and what they hold, the same samples from the same seed and the same numbers on
another backend (a two-worker loopback dask cluster), the percentile hulls nesting, the
reach probability against mesh containment, a population without spread equal to one run,
an interrupted population resumed without losing a movement, and bad input refused before
anything is written."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import trimesh
from scipy.spatial import ConvexHull

import envelope as ev
from envelope import cli
from envelope.analysis import hull
from envelope.explore import manifest
from envelope.analysis import reach
from envelope.api import plan_population
from envelope.explore.directions import first_directions
from envelope.explore.record import read_record
from envelope.explore.settings import run_key

from conftest import KOOLSTRA_TOML, ROOT
from envelope.studies import population as population_mod
from test_interrupt import RUN_TIMEOUT_S, _interrupt

SETTINGS = {"directions": 16, "duration_s": 0.2, "midline_directions": 0}
VARY = {"muscles.all.max_force": "lognormal:0.25@a test spread",
        "joint.profile_slope[2]": "normal:5deg"}
POPULATION = {"samples": 4, "seed": 7, "paired_sides": True, **SETTINGS}
#: a population without spread: every sample is the default jaw
FLAT = {"samples": 2, "seed": 0, **SETTINGS}
FLAT_VARY = ["joint.lateral_clearance_mm=normal:0mm"]
MEASURE_TOL = 1e-5  # relative: CSVs hold 6 significant digits


@pytest.fixture(scope="module")
def population(tmp_path_factory):
    return ev.run_population(KOOLSTRA_TOML, VARY, out=tmp_path_factory.mktemp("pop") / "p",
                             workers=2, **POPULATION)


def _numbers(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=["run_status", "message"]).select_dtypes("number")


def test_a_population_writes_its_tables_meshes_figures_and_manifest(population):
    out = population.folder
    info = manifest.read(out)  # complete: every file listed and unaltered
    assert info["kind"] == "population" and info["samples"] == 4
    assert info["samples_failed"] == 0 and info["design"] == "lhs"
    table = population.table
    params = ["scale:muscles.all.max_force", "shift:joint.profile_slope[2]_deg"]
    assert list(table["sample"]) == [0, 1, 2, 3] and set(params) <= set(table.columns)
    sidecar = json.loads((out / "population.columns.json").read_text())
    assert list(sidecar["columns"]) == list(table.columns)
    assert "a test spread" in sidecar["columns"][params[0]]
    for _, row in table.iterrows():  # each row holds its sample's own metrics.csv
        metrics = pd.read_csv(out / row["run_dir"] / "metrics.csv").set_index("source")
        for c in ("volume_cm3", "interincisal_opening_mm", "protrusion_contact_mm"):
            assert row[c] == pytest.approx(metrics.loc["envelope_alpha", c], rel=MEASURE_TOL)
        assert row["border_max_opening_mm"] == pytest.approx(
            metrics.loc["border_movements", "max_opening_mm"], rel=MEASURE_TOL)
        assert row["movements_settled"] + row["movements_not_settled"] + row[
            "movements_failed"] == SETTINGS["directions"]
        short = metrics.loc["border_movements", "protrusion_mm"] - metrics.loc[
            "envelope_alpha", "protrusion_mm"]
        assert row["protrusion_short_of_border_mm"] == pytest.approx(short, abs=1e-4)
        assert row["short_of_border"] == (short > 2.0 or
                                          row["laterotrusion_short_of_border_mm"] > 2.0)
    assert info["samples_short_of_border"] == int((table["short_of_border"] == True).sum())  # noqa: E712
    assert "16 directions + 0 midline + no refinement (envelope run: 400 directions + 72 " \
        "midline + refinement; fewer goals)" in population_mod.sampling_line(info)
    summary = population.summary.set_index("measure")
    v = table["volume_cm3"].to_numpy()
    assert summary.loc["volume_cm3", "mean"] == pytest.approx(v.mean(), rel=MEASURE_TOL)
    assert summary.loc["volume_cm3", "sd"] == pytest.approx(v.std(ddof=1), rel=MEASURE_TOL)
    assert summary.loc["volume_cm3", "p95"] == pytest.approx(np.percentile(v, 95),
                                                             rel=MEASURE_TOL)
    sens = population.sensitivity
    assert set(sens["parameter"]) == set(params) and set(sens["method"]) == {"spearman"}
    assert len(sens) == 2 * len(summary)
    for stem in ("tornado", "histograms", "posselt_percentiles"):
        for ext in ("png", "svg"):
            assert (out / f"{stem}.{ext}").stat().st_size > 1000
    for p in reach.PERCENTILES:
        assert population.mesh(p).is_volume
    page = ev.write_report(out).read_text()
    assert page.count("<figure>") == 3 and "envelope_p05.stl" in page and \
        "population.csv" in page


def test_the_same_seed_draws_the_same_samples(population):
    plans = [plan_population(KOOLSTRA_TOML, VARY, **POPULATION) for _ in range(2)]
    other = plan_population(KOOLSTRA_TOML, VARY, **{**POPULATION, "seed": 8})
    assert [m.values for m in plans[0].samples] == [m.values for m in plans[1].samples]
    assert [m.config.hash for m in plans[0].samples] == [m.config.hash for m in plans[1].samples]
    assert [m.values for m in other.samples] != [m.values for m in plans[0].samples]
    table = population.table
    for m in plans[0].samples:
        for column, value in m.values.items():
            assert table.loc[m.index, column] == pytest.approx(value, rel=MEASURE_TOL)
        assert table.loc[m.index, "config_hash"] == m.config.hash


def test_the_same_population_on_a_dask_cluster_gives_the_same_numbers(population,
                                                                       dask_cluster, tmp_path):
    again = ev.run_population(KOOLSTRA_TOML, VARY, out=tmp_path / "p", workers=2,
                              backend="dask", scheduler=dask_cluster, **POPULATION)
    # the movements ran on the cluster, one flat list; the driver wrote every record
    assert again.manifest["backend"] == "dask" and again.manifest["computed_movements"] == 64
    pd.testing.assert_frame_equal(_numbers(again.table), _numbers(population.table))
    for p in reach.PERCENTILES:
        assert np.array_equal(again.mesh(p).vertices, population.mesh(p).vertices)
    assert np.array_equal(again.reach_probability.probability,
                          population.reach_probability.probability)
    # its figures drawn in this process are those the loky run's workers drew, byte for byte
    for stem in ("tornado", "histograms", "posselt_percentiles"):
        for suffix in (".png", ".svg"):
            name = f"{stem}{suffix}"
            assert again.manifest["files"][name] == population.manifest["files"][name], name


def _stops(population) -> np.ndarray:
    out, n = population.folder, SETTINGS["directions"]
    stops = np.full((len(population.table), n, 3), np.nan)
    for k, run_dir in enumerate(population.table["run_dir"]):
        ends = pd.read_csv(out / run_dir / "endpoints.csv")
        ok = ends[ends["status"].isin(["reached", "stopped"])]
        stops[k, ok["direction_id"]] = ok[["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]]
    return stops


def _outside(outer: np.ndarray, points: np.ndarray) -> float:
    """How far [mm] the farthest of ``points`` lies outside the convex hull of ``outer``."""
    h = ConvexHull(outer)
    return float(max(0.0, (points @ h.equations[:, :3].T + h.equations[:, 3]).max()))


def test_the_percentile_hulls_nest(population):
    points = reach.percentile_points(_stops(population))
    # by construction (one ray per direction, rest in every set) the convex hulls nest
    # exactly; 0.01 mm: the grid the hull rounds points to (hull.MERGE_MM)
    for inner, outer in zip(points[:-1], points[1:]):
        assert _outside(outer, inner) <= hull.MERGE_MM
    assert _outside(points[0], points[2]) > 1.0  # and they differ: p95 reaches farther
    meshes = [population.mesh(p) for p in reach.PERCENTILES]
    for inner, outer, outer_points in zip(meshes[:-1], meshes[1:], points[1:]):
        # the alpha shapes nest up to how far the outer one lies inside its convex hull:
        # measured on the hull's surface, subdivided to 0.5 mm
        surface = trimesh.convex.convex_hull(outer_points).subdivide_to_size(0.5).vertices
        depth = max(0.0, -trimesh.proximity.signed_distance(outer, surface).min())
        tolerance = depth + hull.MERGE_MM
        assert trimesh.proximity.signed_distance(outer, inner.vertices).min() >= -tolerance
    # the convex hulls' volumes grow with the percentile (they nest); the alpha shapes' need
    # not (16 directions: p05 5.2, p50 4.3, p95 7.1 cm3 measured, each nested in the next
    # within its depth inside its hull): the table holds the volumes of the meshes written
    assert np.all(np.diff([ConvexHull(p).volume for p in points]) > 0)
    volumes = pd.read_csv(population.folder / "percentile_envelopes.csv")["volume_cm3"]
    assert volumes.to_numpy() == pytest.approx([m.volume / 1000 for m in meshes], rel=1e-5)


def test_the_reach_probability_is_the_share_of_sample_envelopes_holding_each_place(population):
    field = ev.load_reach_probability(population.folder)
    assert field.samples == 4 and field.voxel_mm == reach.VOXEL_MM
    assert field.probability.min() >= 0 and field.probability.max() == 1.0
    meshes = [trimesh.load_mesh(population.folder / d / "envelope.stl")
              for d in population.table["run_dir"]]
    grid = np.stack(np.meshgrid(field.x_mm, field.y_mm, field.z_mm, indexing="ij"), -1)
    centres = grid.reshape(-1, 3)[np.random.default_rng(0).choice(grid[..., 0].size, 400)]
    # away from every surface (containment on a surface is a convention): ray tests agree
    clear = np.all([np.abs(trimesh.proximity.signed_distance(m, centres)) > 0.05
                    for m in meshes], axis=0)
    expected = np.mean([m.contains(centres[clear]) for m in meshes], axis=0)
    assert np.array_equal(field.at(centres[clear]), expected)
    assert clear.sum() > 300 and expected.max() == 1.0 and expected.min() == 0.0
    assert field.at([[500.0, 0.0, 0.0]])[0] == 0.0  # outside the grid: nobody reaches there


@pytest.fixture(scope="module")
def flat(tmp_path_factory):
    """A population without spread and the one run it must equal (drawing no figures, as the
    population's samples draw none)."""
    base = tmp_path_factory.mktemp("flat")
    pop = ev.run_population(KOOLSTRA_TOML, FLAT_VARY, out=base / "pop", workers=2, **FLAT)
    run = ev.run_envelope(KOOLSTRA_TOML, out=base / "run", workers=2, refine_tolerance_mm=0.0,
                          figures=False, **SETTINGS)
    return pop, run


def test_a_population_without_spread_equals_one_run(flat):
    pop, run = flat
    for run_dir in pop.table["run_dir"]:
        folder = pop.folder / run_dir
        pd.testing.assert_frame_equal(pd.read_csv(folder / "endpoints.csv"), run.endpoints)
        pd.testing.assert_frame_equal(pd.read_csv(folder / "metrics.csv"), run.metrics)
    primary = run.metrics.set_index("source").loc["envelope_alpha"]
    summary = pop.summary.set_index("measure")
    for c in ("volume_cm3", "interincisal_opening_mm", "laterotrusion_contact_left_mm"):
        assert summary.loc[c, "p50"] == pytest.approx(primary[c], rel=MEASURE_TOL)
        assert summary.loc[c, "sd"] == 0.0


def _argv(out, vary=FLAT_VARY, **options) -> list[str]:
    options = {**FLAT, **options}
    argv = ["population", "--config", str(KOOLSTRA_TOML), "--samples", str(options["samples"]),
            "--seed", str(options["seed"]), "--directions", str(options["directions"]),
            "--duration", str(options["duration_s"]),
            "--midline-directions", str(options["midline_directions"]), "--out", str(out)]
    return argv + [a for v in vary for a in ("--vary", v)]


@pytest.mark.slow  # a subprocess population interrupted and resumed: ~25 s
def test_an_interrupted_population_resumes_losing_nothing(flat, tmp_path):
    pop, _ = flat
    out = tmp_path / "pop"
    argv = [sys.executable, "-m", "envelope.cli", *_argv(out)]
    first = out / pop.table["run_dir"][0]
    status, err = _interrupt(argv, first, after_lines=3)
    assert status == 130 and err.rstrip().endswith("run the same command again to resume")
    plan = plan_population(KOOLSTRA_TOML, FLAT_VARY, **FLAT)
    settings = plan.settings.run
    key, dirs = run_key(plan.samples[0].config, settings), first_directions(settings)
    kept = read_record(first, key, dirs)
    assert kept.skipped == 0 and 3 <= len(kept.rows) < 16
    assert not (out / "manifest.json").exists()
    resumed = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True,
                             timeout=RUN_TIMEOUT_S)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    record = read_record(first, key, dirs)
    # the kept movements were not computed again: one line per direction, kept ones first
    assert len(record.rows) == 16 and record.rows[:len(kept.rows)] == kept.rows
    # the same seed and settings in another folder, run in one go: the same file, byte for byte
    assert (out / "population.csv").read_bytes() == (pop.folder / "population.csv").read_bytes()


@pytest.mark.parametrize("change, says", [
    ({"vary": ["muscles.all.max_forc=normal:1"]}, "--vary muscles.all.max_forc=normal:1: "),
    ({"vary": ["muscles.all.max_force=normal:2rel"], "samples": 8}, "drew"),
    ({"vary": ["muscles.all.max_force=lognormal"]}, "expected a distribution"),
    ({"samples": 1}, "--samples"),
    ({"extra": ["--design", "saltelli"], "samples": 10}, "--samples 10: the saltelli design"),
    ({"extra": ["--backend", "dask"]}, "--backend dask needs --scheduler"),
    ({"extra": ["--duration", "20"]}, "--duration"),
])
def test_bad_input_is_refused_in_one_line_before_anything_is_written(change, says, tmp_path,
                                                                     capsys):
    out = tmp_path / "new"
    argv = _argv(out, change.get("vary", FLAT_VARY), samples=change.get("samples", 2))
    assert cli.main(argv + change.get("extra", [])) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_folder_of_something_else_or_of_other_settings_is_refused(population, flat,
                                                                    capsys):
    _, run = flat
    for out, says in ((run.folder, "holds the result of envelope run"),
                      (population.folder, "holds the result of another envelope population")):
        before = sorted(p.name for p in out.iterdir())
        assert cli.main(_argv(out)) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err, err
        assert sorted(p.name for p in out.iterdir()) == before


def test_a_sample_short_of_its_border_movements_is_flagged():
    """The flag compares each envelope extreme with its border movement's: 9.77 mm of border
    protrusion and 4.97 mm of envelope (the issue's sample) is 4.8 mm short, flagged; an
    envelope beyond its border (laterotrusion of stops past the contact border) is not."""
    table = pd.DataFrame({
        "protrusion_mm": [4.97, 9.8, np.nan], "border_protrusion_mm": [9.77, 9.9, np.nan],
        "laterotrusion_left_mm": [17.1, 10.0, np.nan],
        "border_laterotrusion_left_mm": [12.6, 12.5, np.nan],
        "laterotrusion_right_mm": [17.1, 12.0, np.nan],
        "border_laterotrusion_right_mm": [12.6, 12.5, np.nan]})
    flags = population_mod.short_of_border(table)
    assert flags["protrusion_short_of_border_mm"].round(2).tolist()[:2] == [4.8, 0.1]
    assert flags["laterotrusion_short_of_border_mm"].round(2).tolist()[:2] == [-4.5, 2.5]
    assert flags["short_of_border"].tolist() == [True, True, None]  # the failed sample: unknown
