"""envelope sweep: resume after an interruption, reuse, rows equal to separate runs, failed runs,
bad input; and the half-strength envelope against the default."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from envelope.explore import manifest
from envelope.explore import run as explore
from envelope.explore.record import MOVEMENTS_FILE
from envelope.outputs.style import path_words
from envelope.studies import sweep
from envelope.studies.envelope import RUNS
from envelope.cli import main

# no figures: the runs' tables and meshes are the same without (tests/test_api.py), and
# these tests are about the movements and tables (the sweep's own figures are still drawn)
SETTINGS = ["--directions", "40", "--midline-directions", "0", "--refine-tolerance-mm", "0",
            "--duration", "0.3", "--workers", "1", "--no-figures"]
SCALE = "muscles.all.max_force"
ARGS = ["sweep", "--config", "configs/koolstra2001.toml", "--scale", f"{SCALE}=0.5,1", *SETTINGS]
STOP = 10  # movements of the second run finished before the interruption
HULL = ["volume_cm3", "max_opening_mm", "max_opening_distance_mm", "protrusion_mm",
        "retrusion_mm", "laterotrusion_left_mm", "laterotrusion_right_mm"]


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The sweep of all muscles at 0.5 and 1.0 x max force: interrupted in its second run,
    resumed, then run a third time. Records which runs and movements each invocation did."""
    out = tmp_path_factory.mktemp("sweep") / "s"
    argv = [*ARGS, "--out", str(out)]
    log = SimpleNamespace(out=out, builds=[], movements=[])
    real_build, real_direction = sweep.build_result, explore.run_direction

    def build(cfg, settings, folder, workers, progress, figures):
        log.builds[-1].append(folder.name)

        def interrupting(done, total, failed):
            progress(done, total, failed)
            if log.interrupt and len(log.builds[-1]) == 2 and done == STOP:
                raise KeyboardInterrupt

        return real_build(cfg, settings, folder, workers, progress=interrupting,
                          figures=figures)

    def direction(*args):
        log.movements[-1].append(args[3])
        return real_direction(*args)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sweep, "build_result", build)
        mp.setattr(explore, "run_direction", direction)
        for interrupt, status in ((True, 130), (False, 0), (False, 0)):
            log.interrupt = interrupt
            log.builds.append([])
            log.movements.append([])
            assert main(argv) == status
            if interrupt:
                log.after_interrupt = _snapshot(out / RUNS)
    log.table = pd.read_csv(out / "sweep.csv")
    return log


def test_an_interrupted_sweep_resumes_without_recomputing(swept):
    first, second = swept.builds[0]
    assert len(swept.movements[0]) == 40 + STOP
    # resumed: the finished run is reused, the interrupted one computes only what is missing
    assert swept.builds[1] == [second]
    assert sorted(swept.movements[1]) == list(range(STOP, 40))
    kept, now = swept.after_interrupt, _snapshot(swept.out / RUNS)
    assert {p: b for p, b in now.items() if p.parts[0] == first} == {
        p: b for p, b in kept.items() if p.parts[0] == first}  # the finished run untouched
    record = Path(second, MOVEMENTS_FILE)
    assert now[record].startswith(kept[record])  # appended to, never rewritten
    ids = [json.loads(x)["direction_id"] for x in now[record].splitlines()]
    assert sorted(ids) == list(range(40))


def test_a_finished_sweep_reuses_every_run(swept):
    assert swept.builds[2] == [] and swept.movements[2] == []
    assert swept.table["run_status"].tolist() == ["reused", "reused"]


def test_sweep_outputs_and_their_columns(swept):
    t = swept.table
    assert t[f"scale:{SCALE}"].tolist() == [0.5, 1.0]
    assert {"run_dir", "config_hash", "volume_cm3", "border_protrusion_mm",
            "laterotrusion_right_mm", "movements_done", "interincisal_opening_mm",
            "protrusion_contact_mm", "retruded_contact_mm", "hinge_opening_mm"} <= set(t.columns)
    # the counts add up, as each run's manifest records them
    assert (t["movements_settled"] + t["movements_not_settled"] == t["movements_done"]).all()
    assert (t["movements_done"] + t["movements_failed"] == 40).all()
    for _, r in t.iterrows():
        own = json.loads((Path(r["run_dir"]) / "manifest.json").read_text())
        assert r["movements_settled"] == own["settled"]
    for name in ("envelopes.csv", "pairs.csv", "table.md", "table.tex"):
        assert (swept.out / name).stat().st_size > 0
    # each run printed as its change in words, in the sweep table and the paper table
    words = path_words(SCALE)
    assert t["label"].tolist() == [f"koolstra2001: {words} ×{f}" for f in ("0.5", "1")]
    table_md = (swept.out / "table.md").read_text()
    assert f"| #1 koolstra2001: {words} ×0.5 |" in table_md and "%)" in table_md
    assert [p.rsplit("/", 1)[1] for p in t["run_dir"]] == [h[:12] for h in t["config_hash"]]
    columns = json.loads((swept.out / "sweep.columns.json").read_text())["columns"]
    assert list(columns) == list(t.columns)
    assert "factor multiplying" in columns[f"scale:{SCALE}"]
    comparison = pd.read_csv(swept.out / "comparison.csv")
    assert comparison["kind"].tolist() == ["envelope", "envelope", "pair"]
    for name in ("sweep.png", "sweep.svg", "posselt_overlay.png", "manifest.json"):
        assert (swept.out / name).stat().st_size > 0
    recorded = json.loads((swept.out / "sweep.json").read_text())
    assert recorded["scale"] == [f"{SCALE}=0.5,1"] and recorded["settings"]["directions"] == 40


def test_a_run_without_figures_is_not_reused_where_figures_are_asked_for(swept):
    for folder in map(Path, swept.table["run_dir"]):
        info = json.loads((folder / "manifest.json").read_text())
        assert info["figures"] is False and not list(folder.rglob("*.png"))
        assert manifest.holds_run(folder, info["run_key"])  # --no-figures again: reused
        assert not manifest.holds_run(folder, info["run_key"], figures=True)  # built again


def test_sweep_rows_equal_the_separate_runs(swept, tmp_path):
    """The 1.0 row is the default config's physics: `envelope run` of default.toml with the same
    settings gives the same metrics, to the last digit written."""
    out = tmp_path / "default"
    assert main(["run", "--config", "configs/koolstra2001.toml", *SETTINGS, "--out", str(out)]) == 0
    metrics = pd.read_csv(out / "metrics.csv").set_index("source")
    row = swept.table.set_index(f"scale:{SCALE}").loc[1.0]
    for key, value in metrics.loc["envelope_alpha"].items():
        if isinstance(value, float):
            assert row[key] == value, key
    for key, value in metrics.loc["border_movements"].dropna().items():
        if isinstance(value, float):
            assert row[f"border_{key}"] == value, key
    # and every row is its own run folder's metrics
    for _, r in swept.table.iterrows():
        own = pd.read_csv(f"{r['run_dir']}/metrics.csv").set_index("source")
        assert r["volume_cm3"] == own.loc["envelope_alpha", "volume_cm3"]


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "measured, not noise (configs/koolstra2001.toml, 40 directions, 0.3 s, settled stopping points): "
    "at 0.5 x max force the opening is 29.03 vs 28.66 mm and the max distance 30.10 vs 29.73 "
    "mm; the volume and the other extents are no larger. Active and passive muscle forces both "
    "scale with max force, so the opening, set by the openers' pull against the closers' "
    "passive stretch, barely moves, and the loads that do not scale (the mandible's weight, "
    "ligaments, joint damping) tip it slightly; settled stopping points do move inward (next "
    "test)"))
def test_half_strength_envelope_is_no_larger(swept):
    """Every muscle at half its max force: volume and every hull extent no larger than the
    default's. Numerical noise of one envelope: repeated runs are bit-identical and mirrored
    directions agree to 1e-5 mm (tests/test_explore.py); tolerance 1e-3 mm and 1e-6 cm3."""
    rows = swept.table.set_index(f"scale:{SCALE}")
    half, full = rows.loc[0.5], rows.loc[1.0]
    larger = {k: (half[k], full[k]) for k in HULL
              if half[k] > full[k] + (1e-6 if k.endswith("cm3") else 1e-3)}
    assert not larger, f"larger at half strength (half, default): {larger}"


def test_half_strength_stopping_points_are_closer_to_rest(swept):
    """Where both movements stopped on the border (status stopped: settled), the half-strength
    jaw stops closer to rest: the median change of the distance from rest is negative. Measured
    median -0.046 mm here (ligaments and joint surfaces stretched less; -0.24 mm before the
    contact-aware controller, which no longer presses the jaw into them); numerical noise
    1e-5 mm, so the test asks for < -0.01 mm."""
    xyz = ["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]
    half, full = (pd.read_csv(Path(d) / "endpoints.csv").set_index("direction_id")
                  for d in swept.table.set_index(f"scale:{SCALE}").loc[[0.5, 1.0], "run_dir"])
    settled = (half["status"] == "stopped") & (full["status"] == "stopped")
    assert settled.sum() >= 10
    radial = ((half.loc[settled, xyz] ** 2).sum(axis=1) ** 0.5
              - (full.loc[settled, xyz] ** 2).sum(axis=1) ** 0.5)
    assert radial.median() < -0.01


def test_a_failed_run_is_recorded_and_the_others_finish(tmp_path, capsys):
    out = tmp_path / "f"
    argv = ["sweep", "--config", "configs/koolstra2001.toml", "--set",
            "joint.contact_stiffness_n_per_m=1,2e6", "--directions", "8",
            "--midline-directions", "0", "--duration", "0.2", "--workers", "1", "--no-figures",
            "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "1 of 2 runs failed" in err and "contact_stiffness_n_per_m=1" in err
    assert "need at least 4 distinct" in err and "Traceback" not in err
    t = pd.read_csv(out / "sweep.csv")
    assert t["run_status"].tolist() == ["failed", "computed"]
    assert pd.read_csv(out / "comparison.csv")["kind"].tolist() == ["envelope"]
    assert (Path(t["run_dir"][0]) / MOVEMENTS_FILE).exists()  # kept for inspection


@pytest.mark.parametrize("extra, words", [
    (["--set", "controller.weigth_x=1,2"], "did you mean controller.weight_x"),
    (["--set", "controller.weight_x=1,abc"],
     "--set controller.weight_x=abc: controller.weight_x: expected a number"),
    (["--scale", "controller.lp=2"], "cannot scale"),
    (["--set", "muscles.all.max_force=-1"], "pcsa_cm2: expected a number > 0"),
    (["--set", "controller.weight_x"], "expected KEY=V1,V2"),
    ([], "at least one --set"),
])
def test_bad_sweep_input_exits_2_and_touches_nothing(swept, capsys, extra, words):
    before = _snapshot(swept.out)
    argv = ["sweep", "--config", "configs/koolstra2001.toml", *extra, *SETTINGS,
            "--out", str(swept.out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
    assert _snapshot(swept.out) == before


def test_a_sweep_folder_of_other_settings_is_refused(swept, capsys):
    before = _snapshot(swept.out)
    argv = [*ARGS[:5], "--midline-directions", "0", "--directions", "24", "--duration", "0.3",
            "--out", str(swept.out)]
    assert main(argv) == 2
    assert "holds the result of another envelope sweep" in capsys.readouterr().err
    assert _snapshot(swept.out) == before
