"""envelope compare: overlap of meshes, self-comparison, outputs, and refusal of bad folders."""

from __future__ import annotations

import json
import math
import shutil

import pandas as pd
import pytest
import trimesh

from envelope.analysis import comparison
from envelope.studies import compare
from envelope.explore import manifest
from envelope.cli import main

ACCURACY_MM = comparison.SAMPLE_EDGE_MM / math.sqrt(3)  # the documented Hausdorff bound


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    """One small envelope (40 directions, 0.3 s movements), as `envelope run` writes it (no
    figures: a comparison reads the meshes and tables and draws its own)."""
    out = tmp_path_factory.mktemp("compare") / "default"
    assert main(["run", "--config", "configs/koolstra2001.toml", "--directions", "40",
                 "--midline-directions", "0", "--refine-tolerance-mm", "0",
                 "--duration", "0.3", "--workers", "1", "--no-figures", "--out", str(out)]) == 0
    return out


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_boxes_overlap_exactly():
    """Two 10 mm cubes, one shifted 3 mm along x: intersection 700 mm3, each one-sided
    difference 300 mm3, Jaccard 700/1300, Hausdorff 3 mm between the surfaces."""
    a = trimesh.creation.box(extents=(10, 10, 10))
    b = a.copy()
    b.apply_translation((3, 0, 0))
    m = comparison.pair_metrics(a, b)
    assert m["intersection_volume_cm3"] == pytest.approx(0.7, rel=1e-9)
    assert m["a_minus_b_volume_cm3"] == pytest.approx(0.3, rel=1e-9)
    assert m["b_minus_a_volume_cm3"] == pytest.approx(0.3, rel=1e-9)
    assert m["union_volume_cm3"] == pytest.approx(1.3, rel=1e-9)
    assert m["jaccard"] == pytest.approx(7 / 13, rel=1e-9)
    assert m["hausdorff_mm"] == pytest.approx(3.0, abs=ACCURACY_MM)


def test_hausdorff_is_directed_both_ways():
    """A 8 mm cube inside a 10 mm one: inner surface to outer 1 mm, outer corner to inner
    corner sqrt(3) mm; Jaccard 512/1000."""
    outer = trimesh.creation.box(extents=(10, 10, 10))
    inner = trimesh.creation.box(extents=(8, 8, 8))
    m = comparison.pair_metrics(inner, outer)
    assert m["hausdorff_a_to_b_mm"] == pytest.approx(1.0, abs=ACCURACY_MM)
    assert m["hausdorff_b_to_a_mm"] == pytest.approx(math.sqrt(3), abs=ACCURACY_MM)
    assert m["hausdorff_mm"] == m["hausdorff_b_to_a_mm"]
    assert m["jaccard"] == pytest.approx(0.512, rel=1e-9)
    assert m["a_minus_b_volume_cm3"] == pytest.approx(0.0, abs=1e-12)


def test_an_envelope_compared_with_itself_differs_in_nothing(result, tmp_path, capsys):
    out = tmp_path / "self"
    assert main(["compare", str(result), str(result), "--out", str(out)]) == 0
    table = pd.read_csv(out / "comparison.csv")
    assert table["kind"].tolist() == ["envelope", "envelope", "pair"]
    pair = table[table["kind"] == "pair"].iloc[0]
    deltas = [c for c in table if c.startswith("delta_")]
    assert {"delta_volume_cm3", "delta_max_opening_mm", "delta_border_protrusion_mm"} <= set(
        deltas)
    assert all(pair[c] == 0.0 for c in deltas)
    assert pair["jaccard"] == 1.0
    assert pair["hausdorff_mm"] == 0.0
    assert pair["a_minus_b_volume_cm3"] == 0.0 and pair["b_minus_a_volume_cm3"] == 0.0
    volume = pd.read_csv(result / "metrics.csv").set_index("source").loc[
        "envelope_alpha", "volume_cm3"]
    assert pair["intersection_volume_cm3"] == pytest.approx(volume, rel=1e-5)
    columns = json.loads((out / "comparison.columns.json").read_text())["columns"]
    assert list(columns) == list(table.columns)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["kind"] == "comparison" and len(manifest["inputs"]) == 2
    assert manifest["inputs"][0]["config_hash"] == json.loads(
        (result / "manifest.json").read_text())["config_hash"]
    assert "manifold3d" in manifest["versions"]
    for suffix in (".png", ".svg"):
        assert (out / f"posselt_overlay{suffix}").stat().st_size > 0
    assert "Jaccard 1.000" in capsys.readouterr().out


def test_tidy_tables_split_the_comparison_and_the_paper_tables_hold_the_clinical_measures(
        result, tmp_path):
    """envelopes.csv and pairs.csv are comparison.csv's envelope and pair rows under their own
    column names (no empty cells of the other kind); table.md and table.tex have one row per
    envelope with the clinical measures rounded as printed (0.1 mm, 0.01 cm3)."""
    out = tmp_path / "tidy"
    assert main(["compare", str(result), str(result), str(result), "--out", str(out),
                 "--label", "2001 jaw", "--label", "the same | again", "--label",
                 "50% & more"]) == 0
    table = pd.read_csv(out / "comparison.csv")
    envelopes = pd.read_csv(out / "envelopes.csv")
    pairs = pd.read_csv(out / "pairs.csv")
    assert envelopes["envelope"].tolist() == [1, 2, 3]
    assert pairs[["a", "b"]].values.tolist() == [[1, 2], [1, 3], [2, 3]]
    rows = table[table["kind"] == "envelope"].reset_index(drop=True)
    metrics = [c for c in envelopes if c not in ("envelope", "config_name", "label",
                                                  "config_hash", "result_dir")]
    assert envelopes["label"].tolist() == ["2001 jaw", "the same | again", "50% & more"]
    assert table["label_a"].dropna().tolist()[:3] == envelopes["label"].tolist()
    assert "interincisal_opening_mm" in metrics and "volume_cm3" in metrics
    # an integral value reads back as an integer where no empty cell makes the column float
    pd.testing.assert_frame_equal(envelopes[metrics], rows[metrics], check_dtype=False)
    assert not any(c.startswith("delta_") or c.endswith(("_a", "_b")) for c in envelopes)
    assert {"jaccard", "hausdorff_mm", "delta_interincisal_opening_mm"} <= set(pairs)
    assert not any(c in pairs for c in metrics)  # differences only, under delta_
    for name in ("envelopes", "pairs"):
        sidecar = json.loads((out / f"{name}.columns.json").read_text())["columns"]
        assert list(sidecar) == list(pd.read_csv(out / f"{name}.csv").columns)
    clinical = pd.read_csv(result / "metrics.csv").set_index("source").loc["envelope_alpha"]
    md = (out / "table.md").read_text().splitlines()
    assert md[0].startswith("| Envelope | Opening (mm) | Protrusion (mm) |")
    assert md[1].startswith("|:---|---:|")
    assert len([line for line in md if line.startswith("| #")]) == 3
    cells = md[2].strip("|").split("|")
    assert cells[0].strip() == "#1 2001 jaw"
    assert cells[1].strip() == f"{clinical['interincisal_opening_mm']:.1f}"
    assert cells[-1].strip() == f"{clinical['volume_cm3']:.2f}"
    # after the first, each value with its change against the first: none here
    assert md[3].startswith("| #2 the same \\| again | ")  # a pipe in a label escaped
    again = md[3].split(" | ")
    assert again[1] == f"{clinical['interincisal_opening_mm']:.1f} (+0.0, +0.0%)"
    assert md[-1].startswith("Table: Clinical measures") and "against envelope #1" in md[-1]
    tex = (out / "table.tex").read_text()
    assert tex.count("\\toprule") == tex.count("\\midrule") == tex.count("\\bottomrule") == 1
    assert "\\begin{tabular}{lrrrrrrr}" in tex and tex.count("\\#") == 4  # rows, caption
    assert f"{clinical['protrusion_contact_mm']:.1f}" in tex
    assert "\\caption{Clinical measures" in tex and "\\label{tab:envelope-measures}" in tex
    assert "50\\% \\& more" in tex  # a label escaped for LaTeX
    with pytest.raises(compare.CompareError, match="2 labels for 3 envelopes"):
        compare.compare_folders([result] * 3, tmp_path / "few", labels=["a", "b"])


def test_a_change_against_the_first_envelope_is_absolute_and_in_per_cent():
    from envelope.outputs import paper_tables

    envelopes = pd.DataFrame({"envelope": [1, 2], "config_name": ["a", "b"],
                              "label": ["weak", "strong"],
                              "interincisal_opening_mm": [40.0, 38.0], "volume_cm3": [9.2, 9.66]})
    header, rows = paper_tables.paper_table(envelopes)
    assert header == ["Envelope", "Opening (mm)", "Volume (cm³)"]
    assert rows == [["#1 weak", "40.0", "9.20"], ["#2 strong", "38.0 (−2.0, −5.0%)",
                                                  "9.66 (+0.46, +5.0%)"]]
    assert "38.0 ($-$2.0, $-$5.0\\%)" in paper_tables.latex(envelopes)


def test_an_older_manifest_without_frame_is_the_current_frame(result, tmp_path):
    old = tmp_path / "old"
    shutil.copytree(result, old)
    manifest = json.loads((old / "manifest.json").read_text())
    del manifest["frame"], manifest["length_unit"]
    (old / "manifest.json").write_text(json.dumps(manifest))
    table = compare.compare_folders([result, old], tmp_path / "out")
    assert table.loc[table["kind"] == "pair", "jaccard"].item() == 1.0


def restamp(folder):
    """Rewrite the manifest over the files as they are now: a folder whose run wrote them so."""
    info = json.loads((folder / "manifest.json").read_text())
    manifest.write(folder, info.pop("command"), info.pop("key"), info,
                   [folder / name for name in info.pop("files")])


def _broken(result, tmp_path, how):
    folder = tmp_path / how
    shutil.copytree(result, folder)
    if how == "incomplete":
        (folder / "manifest.json").unlink()
    elif how == "no_envelope":
        (folder / "envelope.stl").unlink()
    elif how == "failed_envelope":  # an open surface: one face of a box removed
        box = trimesh.creation.box(extents=(10, 10, 10))
        box.update_faces([i for i in range(len(box.faces)) if i != 0])
        box.export(folder / "envelope.stl")
        restamp(folder)
    elif how == "other_frame":
        info = json.loads((folder / "manifest.json").read_text())
        info["length_unit"] = "m"
        (folder / "manifest.json").write_text(json.dumps(info))
    elif how == "manifest_list":
        (folder / "manifest.json").write_text("[]")
    elif how == "altered_metrics":
        (folder / "metrics.csv").write_text("")
    elif how == "empty_metrics":
        (folder / "metrics.csv").write_text("")
        restamp(folder)
    elif how == "truncated_stl":
        stl = folder / "envelope.stl"
        stl.write_bytes(stl.read_bytes()[:-7])
        restamp(folder)
    elif how == "old_manifest":
        info = json.loads((folder / "manifest.json").read_text())
        del info["files"]
        (folder / "manifest.json").write_text(json.dumps(info))
    return folder


@pytest.mark.parametrize("how, words", [
    ("missing", "result folder not found"),
    ("incomplete", "incomplete result folder (no manifest.json"),
    ("no_envelope", "no envelope: missing envelope.stl"),
    ("failed_envelope", "the envelope failed to build"),
    ("other_frame", "different frames or units"),
    ("manifest_list", "manifest.json: expected a JSON object, got list"),
    ("altered_metrics", "metrics.csv was altered"),
    ("empty_metrics", "metrics.csv: not a metrics table"),
    ("truncated_stl", "envelope.stl: not a binary STL mesh"),
    ("old_manifest", "lists no files with their sha256"),
])
def test_bad_folders_exit_2_naming_the_problem_and_delete_nothing(result, tmp_path, capsys,
                                                                  how, words):
    folder = tmp_path / "missing" if how == "missing" else _broken(result, tmp_path, how)
    before = {f: _snapshot(f) for f in (result, folder) if f.exists()}
    out = tmp_path / "out"
    assert main(["compare", str(result), str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
    assert str(folder) in err
    assert before == {f: _snapshot(f) for f in before}
    assert not out.exists()


def test_a_comparison_is_never_written_over_a_result(result, tmp_path, capsys):
    before = _snapshot(result)
    assert main(["compare", str(result), str(result), "--out", str(result)]) == 2
    assert "holds the result of envelope run" in capsys.readouterr().err
    assert _snapshot(result) == before


def test_compare_needs_two_folders(result, capsys):
    assert main(["compare", str(result), "--out", "x"]) == 2
    assert "at least two result folders" in capsys.readouterr().err
