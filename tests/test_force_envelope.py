"""The force envelope from the outside: ``envelope force`` and :func:`force_envelope` on the
postures of the opening border and of an envelope's stopping points (tables, polytopes,
figures, manifest, report), :meth:`Jaw.bite_force`, the holding and force columns an envelope
gains, and bad input refused in one line before anything is computed."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

import envelope as ev
from conftest import DEFAULT_TOML, KOOLSTRA_TOML
from envelope.analysis.bite import FORCE_MEASURES
from envelope.cli import main
from envelope.outputs.stl import stl_triangles



@pytest.fixture(scope="module")
def tiny_envelope(tmp_path_factory) -> ev.Envelope:
    """An envelope of 8 directions of the default jaw (no refinement, one process, no
    figures: the force envelope reads its tables)."""
    return ev.run_envelope(KOOLSTRA_TOML, directions=8, duration_s=0.2, midline_directions=0,
                           refine_tolerance_mm=0.0, workers=1, figures=False,
                           out=tmp_path_factory.mktemp("tiny") / "run")


@pytest.fixture(scope="module")
def force_folder(tiny_envelope, tmp_path_factory):
    """``envelope force`` on the tiny envelope: two gapes, two cone directions, a polytope."""
    out = tmp_path_factory.mktemp("force") / "out"
    code = main(["force", "--config", str(KOOLSTRA_TOML), "--out", str(out),
                 "--teeth", "incisor,molar", "--sides", "left,both", "--gapes", "0,20",
                 "--directions", "2", "--polytope-gapes", "20", "--workers", "1",
                 "--envelope", str(tiny_envelope.folder)])
    assert code == 0
    return out


@pytest.mark.slow
def test_an_envelope_carries_the_holding_and_force_measures(tiny_envelope):
    """endpoints.csv and border.csv gain the least effort that holds each settled end posture
    (and endpoints.csv the hyoid's orientation); every metrics.csv row the force measures,
    which compare carries like the clinical measures."""
    ends = tiny_envelope.endpoints
    names = ev.Jaw(KOOLSTRA_TOML).muscle_names
    holding = ["holding_muscle_force_n", *(f"holding_activation_{m}" for m in names)]
    assert set(holding) <= set(ends.columns)
    assert {"hyoid_azimuth_deg", "hyoid_elevation_deg", "hyoid_roll_deg"} <= set(ends.columns)
    settled = ends[ends["status"].isin(["reached", "stopped"])]
    assert len(settled) and settled[holding].notna().all().all()
    assert (settled["holding_muscle_force_n"] > 0).all()
    border = tiny_envelope.border
    assert border[holding].notna().all().all()
    # the least effort never takes more than the muscles' total maximal force
    assert (border["holding_muscle_force_n"] < 3000).all()
    metrics = tiny_envelope.metrics
    for key in FORCE_MEASURES:
        assert metrics[key].notna().all(), key
    assert (metrics["bite_force_molar_n"] > metrics["bite_force_incisor_peak_n"]).all()
    table = ev.compare_envelopes([tiny_envelope, tiny_envelope.folder])
    assert "bite_force_molar_n" in table.columns
    assert "border_bite_force_incisor_20mm_n" in table.columns
    sidecar = json.loads((tiny_envelope.folder / "metrics.columns.json").read_text())
    assert "occlusal normal" in sidecar["columns"]["bite_force_molar_n"]


@pytest.mark.slow
def test_the_force_command_writes_a_complete_folder(force_folder, tiny_envelope):
    """Tables with their column sidecars, the polytopes (npz and an STL in N), the figures,
    the manifest (written last, of kind force) and an HTML report of the folder."""
    gape = pd.read_csv(force_folder / "force_gape.csv")
    assert set(gape["tooth"]) == {"incisor", "molar"}
    assert set(zip(gape["tooth"], gape["side"])) == {("incisor", "midline"), ("molar", "left"),
                                                      ("molar", "both")}
    assert (gape["lp_status"] == "optimal").all()
    assert (gape["vertical_force_n"] > 0).all()
    # the cone's best is at least the force along its axis (the axis is its first direction)
    assert (gape["cone_max_force_n"] >= gape["vertical_force_n"] * (1 - 1e-9)).all()
    # 1e-6 of the largest force (issue 24)
    assert (gape["equilibrium_residual_n"] < 1e-6 * gape["bite_muscle_force_n"]).all()
    cone = pd.read_csv(force_folder / "force_directions.csv")
    assert len(cone) == 2 * len(gape) and set(cone["direction_index"]) == {0, 1}
    stops = pd.read_csv(force_folder / "force_envelope.csv")
    settled = tiny_envelope.endpoints["status"].isin(["reached", "stopped"]).sum()
    assert len(stops) == 3 * settled
    for name in ("force_gape", "force_directions", "force_envelope"):
        columns = json.loads((force_folder / f"{name}.columns.json").read_text())["columns"]
        assert all(columns.values()), name
    with_polytope = gape[gape["polytope_file"].notna()]
    assert len(with_polytope) == 3 and (with_polytope["target_gape_mm"] == 20).all()
    mesh = stl_triangles((force_folder / "polytopes" / "molar_left_gape_20mm.stl").read_bytes())
    data = np.load(force_folder / "polytopes" / "molar_left_gape_20mm.npz")
    assert np.abs(mesh).max() == pytest.approx(np.abs(data["vertices_n"]).max(), rel=1e-6)
    assert float(data["volume_n3"]) == pytest.approx(
        with_polytope.set_index("side").loc["left", "polytope_volume_n3"], rel=1e-5)
    for stem in ("force_gape", "polytopes", "envelope_force"):
        assert (force_folder / f"{stem}.png").is_file() and (force_folder / f"{stem}.svg").is_file()
    info = json.loads((force_folder / "manifest.json").read_text())
    assert info["kind"] == "force" and info["envelope"]["settled_stops"] == settled
    assert "polytopes/molar_left_gape_20mm.stl" in info["files"]
    assert main(["report", str(force_folder)]) == 0
    page = (force_folder / "report.html").read_text()
    assert "Force envelope: koolstra2001" in page and "force_gape.csv" in page


@pytest.mark.slow
def test_force_envelope_from_python(force_folder, tmp_path):
    """force_envelope returns the folder's tables and polytopes; a mobile-hyoid jaw works the
    same way (its hyoid's equations in the statics)."""
    result = ev.force_envelope(DEFAULT_TOML, out=tmp_path / "mobile", teeth=["molar"],
                               sides="left", gapes_mm=[5, 25], directions=0,
                               polytope_gapes_mm=[25], workers=1)
    assert result.directions is None and result.stops is None
    assert list(result.gape["target_gape_mm"]) == [5.0, 25.0]
    assert (result.gape["vertical_force_n"] > 0).all()
    mesh = result.polytope("molar", "left", 25)
    assert mesh.is_volume and mesh.volume > 0
    with pytest.raises(KeyError, match="molar_left_gape_5mm"):
        result.polytope("molar", "left", 5)


def test_bite_force_from_python():
    """Jaw.bite_force: the largest force along the occlusal normal (or a direction), at rest,
    at a gape of the opening border or at a movement's end; mirror images on the symmetric
    jaw; the working and balancing condyle."""
    jaw = ev.Jaw(KOOLSTRA_TOML)
    left = jaw.bite_force("molar", "left", gape_mm=10)
    right = jaw.bite_force("molar", "right", gape_mm=10)
    assert left.status == "optimal" and left.force_n > 0 and left.tilt_deg == 0.0
    assert left.force_n == pytest.approx(right.force_n, rel=1e-3)  # 0.1 % (issue 24)
    assert left.working_condyle_load_n == pytest.approx(right.working_condyle_load_n, rel=1e-3)
    assert math.isnan(jaw.bite_force("incisor").working_condyle_load_n)
    assert jaw.bite_force("incisor").side == "midline"
    tilted = jaw.bite_force("molar", "left", gape_mm=10, direction=left.occlusal_normal
                            + np.array([0.3, 0.0, 0.0]))
    assert 0 < tilted.tilt_deg < 20
    moved = jaw.simulate(goal_mm=(0, 0, -20))
    at_end = jaw.bite_force("canine", "both", start=moved)
    assert at_end.gape_mm == pytest.approx(-moved.final_incisor_mm[2] - 2.5)
    assert set(at_end.activation) == set(jaw.muscle_names)
    assert at_end.residual_n < 1e-6 * at_end.muscle_force_n


@pytest.mark.parametrize("call, words", [
    (lambda jaw: jaw.bite_force("wisdom"), ["tooth", "incisor, canine, premolar, molar"]),
    (lambda jaw: jaw.bite_force("incisor", "left"), ["side", "midline"]),
    (lambda jaw: jaw.bite_force("molar", "middle"), ["side", "left, right, both"]),
    (lambda jaw: jaw.bite_force(gape_mm=200), ["gape_mm", "80"]),
    (lambda jaw: jaw.bite_force(gape_mm=79), ["gape_mm 79", "beyond the opening border"]),
    (lambda jaw: jaw.bite_force(direction=(0, 0, 0)), ["direction", "not all zero"]),
    (lambda jaw: jaw.bite_force(friction=-0.1), ["friction"]),
    (lambda jaw: jaw.bite_force(gape_mm=10, start="x"), ["gape_mm, start", "not both"]),
    (lambda jaw: jaw.bite_force(start="x"), ["start", "Movement"]),
    (lambda jaw: ev.force_envelope(KOOLSTRA_TOML, out="unused", teeth="wisdom"), ["teeth"]),
    (lambda jaw: ev.force_envelope(KOOLSTRA_TOML, out="unused", gapes_mm="5:1:1"),
     ["gapes_mm 5:1:1", "START:STOP:STEP"]),
    (lambda jaw: ev.force_envelope(KOOLSTRA_TOML, out="unused", gapes_mm=[100]),
     ["gapes_mm", "-10 to 80"]),
    (lambda jaw: ev.force_envelope(KOOLSTRA_TOML, out="unused", directions=-1), ["directions"]),
])
def test_bad_bite_input_is_refused(call, words):
    jaw = ev.Jaw(KOOLSTRA_TOML)
    with pytest.raises(ev.InputError) as info:
        call(jaw)
    for w in words:
        assert w in str(info.value)


@pytest.mark.parametrize("argv, words", [
    (["--gapes", "5:1:1"], ["--gapes 5:1:1", "START:STOP:STEP"]),
    (["--gapes", "a,b"], ["--gapes a,b"]),
    (["--teeth", "wisdom"], ["--teeth", "incisor, canine"]),
    (["--sides", "middle"], ["--sides"]),
    (["--directions", "-1"], ["--directions"]),
    (["--friction", "2"], ["--friction"]),
    (["--envelope", "/nonexistent/folder"], ["--envelope /nonexistent/folder", "no such"]),
])
def test_bad_force_arguments_end_in_one_line(argv, words, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["force", "--config", str(KOOLSTRA_TOML), "--out", str(out), *argv])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    for w in words:
        assert w in err
    assert not out.exists()  # refused before anything was made


@pytest.mark.slow
def test_an_envelope_of_another_config_is_refused(tiny_envelope, tmp_path, capsys):
    code = main(["force", "--config", str(DEFAULT_TOML), "--out", str(tmp_path / "out"),
                 "--gapes", "10", "--directions", "0", "--polytope-gapes", "", "--workers", "1",
                 "--envelope", str(tiny_envelope.folder)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "another config" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()
