"""The condylar path: the sagittal condylar inclination and the Bennett angle (geometry of a
path's chord, then the 2001 jaw's border movements: the two sides mirror each other), and
border/paths.csv (the mandible's pose replays the condyles it recorded)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from envelope.analysis import condylar
from envelope.outputs.movements import border_paths, muscle_lines, pose_matrix
from envelope.outputs.tables import write_csv


def _line(direction, length_mm, n=200) -> np.ndarray:
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    return np.linspace(0.0, length_mm, n)[:, None] * u


@pytest.mark.parametrize("angle", [0.0, 15.0, 33.0, 60.0])
def test_a_straight_path_down_the_eminence_has_its_slope_as_inclination(angle):
    a = math.radians(angle)
    chord = condylar.condylar_chord(_line((math.cos(a), 0.0, -math.sin(a)), 9.0))
    # the chord ends where the arc first reaches 5 mm: at most one sample (0.045 mm) beyond
    assert 5.0 <= np.linalg.norm(chord) <= 5.0 + 9.0 / 199 + 1e-12
    got = condylar.path_angles_deg(chord, "left")
    assert got["inclination"] == pytest.approx(angle, abs=1e-9)
    assert got["medial"] == pytest.approx(0.0, abs=1e-9)


def test_the_medial_angle_is_toward_the_midline_on_either_side():
    toward_right = _line((math.cos(0.2), -math.sin(0.2), 0.0), 6.0)  # -y: medial for the left
    assert condylar.path_angles_deg(condylar.condylar_chord(toward_right), "left")["medial"] \
        == pytest.approx(math.degrees(0.2))
    assert condylar.path_angles_deg(condylar.condylar_chord(toward_right), "right")["medial"] \
        == pytest.approx(-math.degrees(0.2))


def test_only_the_first_stretch_counts_and_a_condyle_that_hardly_moved_has_no_angle():
    # 5 mm straight forward, then steeply down: the angle is the first stretch's (0 deg)
    bend = np.vstack([_line((1, 0, 0), 5.0, 101), 5 * np.eye(3)[0] + _line((0, 0, -1), 5.0)])
    assert condylar.path_angles_deg(condylar.condylar_chord(bend), "left")["inclination"] \
        == pytest.approx(0.0, abs=1e-9)
    short = _line((1, 0, -1), 3.0)  # shorter than 5 mm: its whole chord
    assert np.allclose(condylar.condylar_chord(short), short[-1])
    assert condylar.condylar_chord(_line((1, 0, -1), 0.9)) is None  # below 1 mm
    assert all(map(math.isnan, condylar.path_angles_deg(None, "left").values()))


def test_the_2001_jaw_s_condyles_mirror_each_other(border_movements):
    values = condylar.condylar_measures(border_movements)
    assert set(values) == set(condylar.CONDYLAR_MEASURES)
    # a left-right symmetric jaw: the sides agree (measured 0.05 deg apart in protrusion, the
    # LP's tie-breaks; 1e-11 in laterotrusion, mirror movements)
    assert values["condylar_inclination_left_deg"] == pytest.approx(
        values["condylar_inclination_right_deg"], abs=0.5)
    assert values["bennett_angle_left_deg"] == pytest.approx(values["bennett_angle_right_deg"],
                                                             abs=0.5)
    # down the eminence in protrusion, medially in laterotrusion: the signs of the anatomy
    assert 0 < values["condylar_inclination_left_deg"] < 90
    assert 0 < values["bennett_angle_left_deg"] < 45


def test_paths_csv_poses_carry_the_closed_condyles_to_where_they_were(jaw, border_movements,
                                                                       tmp_path):
    cfg = jaw.config
    [path] = write_csv(tmp_path / "paths.csv", border_paths(border_movements, cfg))[:1]
    table = pd.read_csv(path)
    assert list(table["movement"].unique()) == list(border_movements)
    for name, rows in table.groupby("movement", sort=False):
        m = border_movements[name]
        # every 10 ms and the last sample
        assert np.diff(rows["time_s"]).max() == pytest.approx(0.01, abs=1e-3)
        assert rows["time_s"].iloc[-1] == pytest.approx(m.time[-1] - m.time[0], abs=1e-9)
        R = pose_matrix(np.radians(rows[["azimuth_deg", "elevation_deg", "roll_deg"]].to_numpy()))
        t = rows[[f"mandible_translation_{c}_mm" for c in "xyz"]].to_numpy()
        for k, side in enumerate(("left", "right")):
            closed = np.array(cfg.condyle_m[k]) * 1000
            moved = R @ closed + t
            rest = np.asarray(m.rest_condyles[k]) * 1000
            recorded = rows[[f"condyle_{side}_{c}_mm" for c in "xyz"]].to_numpy()
            # the pose reproduces the recorded condyle (6 significant digits of the CSV:
            # measured 1.3e-4 mm)
            np.testing.assert_allclose(moved - rest, recorded, atol=2e-3)


def test_muscle_lines_are_the_config_s(jaw):
    lines = muscle_lines(jaw.config).set_index("muscle")
    assert list(lines.index) == jaw.muscle_names
    mus = jaw.config.muscles[0]
    assert lines.loc[mus.name, ["insertion_x_mm", "insertion_y_mm", "insertion_z_mm"]].tolist() \
        == pytest.approx([v * 1000 for v in mus.insertion_m])
    assert set(lines["insertion_body"]) <= {"mandible", "hyoid"}
