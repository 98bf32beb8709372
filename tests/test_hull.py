"""Tests for envelope.analysis.hull: envelope meshes, metrics, outlines and plots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from envelope.analysis.hull import (
    HullMethod,
    envelope_mesh,
    metrics,
    projection_outline,
    projection_outlines,
)
from envelope.outputs.projection_figures import plot_posselt

R_MM = 10.0


def fibonacci_sphere(n: int = 400, radius: float = R_MM) -> np.ndarray:
    """n nearly uniform points on a sphere of the given radius (mm)."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azimuth = math.pi * (1.0 + math.sqrt(5.0)) * i
    return radius * np.column_stack(
        [np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)]
    )


def u_shape_points(n: int = 3000, seed: int = 0) -> tuple[trimesh.Trimesh, np.ndarray]:
    """Surface samples of a 40x30x20 mm box with a 20x20x20 mm slot cut from one side.

    Solid volume 16000 mm^3, convex hull 24000 mm^3 (the slot, 8000 mm^3, lies
    inside the hull).
    """
    outer = trimesh.creation.box(bounds=[[0, 0, 0], [40, 30, 20]])
    slot = trimesh.creation.box(bounds=[[10, 10, -1], [30, 31, 21]])
    solid = outer.difference(slot, engine="manifold")
    samples, _ = trimesh.sample.sample_surface(solid, n, seed=seed)
    return solid, np.vstack([samples, solid.vertices])


def assert_closed(mesh: trimesh.Trimesh) -> None:
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.volume > 0
    assert len(mesh.split(only_watertight=False)) == 1


@pytest.fixture(scope="module")
def sphere() -> np.ndarray:
    return fibonacci_sphere()


def test_convex_hull_of_sphere_matches_analytic(sphere: np.ndarray) -> None:
    mesh = envelope_mesh(sphere, HullMethod.CONVEX)
    assert_closed(mesh)
    assert mesh.volume == pytest.approx(4.0 / 3.0 * math.pi * R_MM**3, rel=0.02)
    assert mesh.area == pytest.approx(4.0 * math.pi * R_MM**2, rel=0.02)
    assert mesh.metadata["method"] == "convex"
    m = metrics(mesh)
    assert m["volume_cm3"] == pytest.approx(mesh.volume / 1000.0)
    assert m["area_cm2"] == pytest.approx(mesh.area / 100.0)


def test_alpha_shape_of_sphere_is_closed_and_close_to_convex(sphere: np.ndarray) -> None:
    convex = envelope_mesh(sphere, HullMethod.CONVEX)
    alpha = envelope_mesh(sphere, HullMethod.ALPHA, alpha_mm=8.0)
    assert_closed(alpha)
    assert alpha.volume == pytest.approx(convex.volume, rel=0.05)
    assert alpha.metadata["method"] == "alpha"
    # all circumradii are ~10 mm, so alpha must have been raised past 8 mm
    assert alpha.metadata["alpha_mm"] > 8.0
    assert alpha.metadata["alpha_requested_mm"] == 8.0


def test_method_accepts_string(sphere: np.ndarray) -> None:
    assert envelope_mesh(sphere, "convex").metadata["method"] == "convex"
    with pytest.raises(ValueError):
        envelope_mesh(sphere, "spline")


def test_alpha_shape_recovers_non_convex_solid() -> None:
    solid, pts = u_shape_points()
    convex = envelope_mesh(pts, HullMethod.CONVEX)
    alpha = envelope_mesh(pts, HullMethod.ALPHA, alpha_mm=8.0)
    assert_closed(alpha)
    assert convex.volume == pytest.approx(24000.0, rel=1e-6)
    # slot of 8000 mm^3 is excluded; corner fillets of radius ~alpha add a little
    assert alpha.volume < convex.volume - 0.75 * 8000.0
    assert alpha.volume == pytest.approx(solid.volume, rel=0.12)
    assert alpha.metadata["alpha_mm"] == pytest.approx(8.0)
    # no surface point is left outside the shape (alpha shapes keep the extents)
    assert np.allclose(alpha.bounds, solid.bounds)
    # the slot centre is outside, the arms are inside
    inside = alpha.contains(np.array([[20.0, 25.0, 10.0], [5.0, 20.0, 10.0], [35.0, 20.0, 10.0]]))
    assert inside.tolist() == [False, True, True]


def test_the_metrics_measure_the_mesh_they_are_given_not_its_convex_hull() -> None:
    """The volume and area in metrics.csv are the alpha shape's own: for the U-shaped solid
    (16.0 cm3, 52.0 cm2; its convex hull 24.0 cm3) the 8 mm alpha shape measures 17.2 cm3 and
    51.1 cm2 (its fillets); exactly the mesh's numbers in cm3 and cm2."""
    solid, pts = u_shape_points()
    alpha = envelope_mesh(pts, HullMethod.ALPHA, alpha_mm=8.0)
    m = metrics(alpha)
    assert m["volume_cm3"] == pytest.approx(alpha.volume / 1000.0, rel=1e-12)
    assert m["area_cm2"] == pytest.approx(alpha.area / 100.0, rel=1e-12)
    assert m["volume_cm3"] == pytest.approx(solid.volume / 1000.0, rel=0.12)
    assert m["volume_cm3"] < 0.8 * alpha.convex_hull.volume / 1000.0


def test_larger_alpha_fills_slot() -> None:
    _, pts = u_shape_points(1500)
    small = envelope_mesh(pts, HullMethod.ALPHA, alpha_mm=6.0)
    large = envelope_mesh(pts, HullMethod.ALPHA, alpha_mm=15.0)
    assert_closed(large)
    assert small.volume < large.volume
    assert large.volume > 0.95 * 24000.0


def test_alpha_on_noisy_cloud_is_robust() -> None:
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(400, 3)) * [6.0, 4.0, 12.0]
    for alpha_mm in (1.0, 3.0, 8.0):
        mesh = envelope_mesh(pts, HullMethod.ALPHA, alpha_mm=alpha_mm)
        assert_closed(mesh)
        assert mesh.metadata["alpha_mm"] >= alpha_mm
        assert mesh.metadata["point_coverage"] >= 0.95


BOX_LO = np.array([-6.0, -4.0, -40.0])
BOX_HI = np.array([9.0, 5.0, 3.0])
METRIC_KEYS = {
    "volume_cm3",
    "area_cm2",
    "max_opening_mm",
    "max_opening_distance_mm",
    "protrusion_mm",
    "retrusion_mm",
    "laterotrusion_left_mm",
    "laterotrusion_right_mm",
}


def assert_box_extents(m: dict[str, float]) -> None:
    assert set(m) == METRIC_KEYS
    assert m["max_opening_mm"] == pytest.approx(40.0, abs=1e-12)
    assert m["max_opening_distance_mm"] == pytest.approx(math.sqrt(9.0**2 + 5.0**2 + 40.0**2))
    assert m["protrusion_mm"] == pytest.approx(9.0, abs=1e-12)
    assert m["retrusion_mm"] == pytest.approx(6.0, abs=1e-12)
    assert m["laterotrusion_left_mm"] == pytest.approx(5.0, abs=1e-12)
    assert m["laterotrusion_right_mm"] == pytest.approx(4.0, abs=1e-12)


def test_box_metrics_are_exact_convex() -> None:
    # box x -6..9, y -4..5, z -40..3 mm: opening 40, protrusion 9, retrusion 6,
    # left 5, right 4
    corners = trimesh.creation.box(bounds=[BOX_LO, BOX_HI]).vertices
    rng = np.random.default_rng(1)
    interior = BOX_LO + rng.random((200, 3)) * (BOX_HI - BOX_LO)
    mesh = envelope_mesh(np.vstack([corners, interior]), HullMethod.CONVEX)
    m = metrics(mesh)
    size = BOX_HI - BOX_LO
    assert m["volume_cm3"] == pytest.approx(np.prod(size) / 1000.0, rel=1e-9)
    area = 2.0 * (size[0] * size[1] + size[1] * size[2] + size[0] * size[2])
    assert m["area_cm2"] == pytest.approx(area / 100.0, rel=1e-9)
    assert_box_extents(m)


def test_box_metrics_alpha() -> None:
    box = trimesh.creation.box(bounds=[BOX_LO, BOX_HI])
    samples, _ = trimesh.sample.sample_surface(box, 3000, seed=2)
    mesh = envelope_mesh(np.vstack([box.vertices, samples]), HullMethod.ALPHA, alpha_mm=8.0)
    assert_closed(mesh)
    m = metrics(mesh)
    assert_box_extents(m)
    assert m["volume_cm3"] == pytest.approx(box.volume / 1000.0, rel=0.03)


@pytest.mark.parametrize("method", list(HullMethod))
def test_stl_roundtrip(tmp_path: Path, method: HullMethod) -> None:
    _, pts = u_shape_points(1500)
    mesh = envelope_mesh(pts, method)
    path = tmp_path / f"envelope_{method.value}.stl"
    mesh.export(path)
    assert path.read_bytes()[:5] != b"solid"  # binary STL
    loaded = trimesh.load(path)
    assert loaded.is_watertight
    assert loaded.volume == pytest.approx(mesh.volume, rel=1e-6)


@pytest.mark.parametrize(
    "pts",
    [
        np.zeros((0, 3)),
        np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]),
        np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1, 0]]),  # duplicate
        np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 3, 0]]),  # coplanar
    ],
)
@pytest.mark.parametrize("method", list(HullMethod))
def test_degenerate_input_raises(pts: np.ndarray, method: HullMethod) -> None:
    with pytest.raises(ValueError):
        envelope_mesh(pts, method)


def test_projection_outline_concave_and_convex() -> None:
    solid, pts = u_shape_points()
    # frontal view (y, z) of the U is a full rectangle 30 x 20
    frontal = projection_outline(pts, "frontal")
    assert np.allclose(frontal[0], frontal[-1])
    assert frontal.shape[1] == 2
    # horizontal view (x, y) shows the slot: concave outline area ~ 800 mm^2,
    # convex hull 1200 mm^2
    horizontal = projection_outline(pts, "horizontal", alpha_mm=6.0)
    convex = projection_outline(pts, "horizontal", alpha_mm=None)

    def area(poly: np.ndarray) -> float:
        x, y = poly[:-1, 0], poly[:-1, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    assert area(convex) == pytest.approx(1200.0, rel=1e-6)
    assert area(frontal) == pytest.approx(600.0, rel=0.05)
    assert area(horizontal) == pytest.approx(800.0, rel=0.1)
    assert area(horizontal) > 0  # counter-clockwise
    sag = projection_outline(pts, "sagittal")
    assert sag[:, 0].max() == pytest.approx(40.0) and sag[:, 1].min() == pytest.approx(0.0)
    with pytest.raises(ValueError):
        projection_outline(pts, "coronal-ish")


def test_the_outlines_of_a_flat_cloud_are_those_of_the_planes_it_is_not_flat_on() -> None:
    """Points in the plane z = 0: an outline on the horizontal plane only, each plane's outline
    the one projection_outline gives."""
    pts = fibonacci_sphere(300) * [1.0, 1.0, 0.0]
    for alpha in (None, 6.0):
        outlines = projection_outlines(pts, alpha)
        assert list(outlines) == ["horizontal"]
        assert np.array_equal(outlines["horizontal"], projection_outline(pts, "horizontal", alpha))
    assert list(projection_outlines(fibonacci_sphere(300))) == ["sagittal", "frontal",
                                                                "horizontal"]


def test_plot_posselt_writes_files(tmp_path: Path) -> None:
    _, pts = u_shape_points(1500)
    pts = pts - [20.0, 15.0, 20.0]
    mesh = envelope_mesh(pts, HullMethod.ALPHA)
    paths = plot_posselt(pts, mesh, tmp_path / "run01", "test envelope", metrics(mesh))
    assert [p.suffix for p in paths] == [".png", ".svg"]
    for p in paths:
        assert p.exists() and p.stat().st_size > 1000
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in paths[1].read_bytes()[:2000]
    # extents=None computes the metrics itself
    paths2 = plot_posselt(pts, envelope_mesh(pts, HullMethod.CONVEX), tmp_path / "run02", "convex")
    assert all(p.stat().st_size > 1000 for p in paths2)


def test_the_posselt_box_leads_with_the_clinical_measures_and_names_hull_extremes() -> None:
    """The box: the clinical measures of the envelope, of the border movements and the band,
    then the hull's extremes labelled as such (issue 20: five 'openings' for one jaw)."""
    from envelope.outputs.projection_figures import measures_box

    envelope = {"interincisal_opening_mm": 38.04, "interincisal_opening_mm_p05": 35.1,
                "interincisal_opening_mm_p95": 40.2, "protrusion_contact_mm": 9.0,
                "max_opening_mm": 35.5, "volume_cm3": 9.2, "hinge_opening_mm": float("nan")}
    border = {"interincisal_opening_mm": 32.0, "protrusion_contact_mm": 8.8}
    lines = measures_box(envelope, border)
    assert lines[0].split() == ["clinical", "measures,", "mm", "envelope", "border", "p05-p95"]
    assert lines[1].split() == ["interincisal", "opening", "38.0", "32.0", "35.1-40.2"]
    assert lines[2].split() == ["protrusion,", "teeth", "in", "contact", "9.0", "8.8"]
    assert not any(line.startswith("hinge") for line in lines)  # NaN in both: left out
    extremes = lines.index("hull extremes (stopping points)")
    assert lines[extremes + 1:] == ["lowest point: 35.5 mm", "volume: 9.2 cm³"]
    assert measures_box({"volume_cm3": 9.2}) == ["hull extremes (stopping points)",
                                                 "volume: 9.2 cm³"]
