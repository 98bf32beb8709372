"""A result folder is sacred: a command writes a folder only when it is empty or its own result
(the same command and key, nothing but its files, no symbolic link anywhere under it); every
refusal comes before anything in the folder changes and leaves it byte for byte as it was; the
record refuses ambiguity; workers end with their parent. Each case of the issue that asked for
this is a test here; a property-based test mixes runs, interruptions, damage and refusals."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import envelope as ev
from envelope.cli import main
from envelope.config.loader import load_config
from envelope.explore.ownership import FolderError
from envelope.explore.record import MOVEMENTS_FILE, RUN_KEY_FILE
from envelope.explore.settings import RunSettings
from envelope.studies.envelope import build_result

from conftest import CEY_TOML, KOOLSTRA_TOML, ROOT

#: a small run: 8 directions of 0.2 s, no midline goals, no refinement (~10 s with figures)
SMALL = ["--directions", "8", "--midline-directions", "0", "--refine-tolerance-mm", "0",
         "--duration", "0.2", "--workers", "1"]
OTHER = ["--directions", "6", "--midline-directions", "0", "--refine-tolerance-mm", "0",
         "--duration", "0.2", "--workers", "1"]


def snapshot(folder: Path) -> dict:
    """Every entry under ``folder``: (kind, bytes or link target), links not followed."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_symlink():
            out[rel] = ("link", os.readlink(p))
        elif p.is_dir():
            out[rel] = ("dir", None)
        else:
            out[rel] = ("file", p.read_bytes())
    return out


def run(out: Path, *options: str, config: Path = KOOLSTRA_TOML) -> int:
    return main(["run", "--config", str(config), *(options or SMALL), "--out", str(out)])


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished small run of the 2001 jaw, as `envelope run` writes it."""
    out = tmp_path_factory.mktemp("folders") / "A"
    assert run(out) == 0
    return out


def _copy(finished: Path, tmp_path: Path, name: str = "A") -> Path:
    folder = tmp_path / name
    shutil.copytree(finished, folder, symlinks=True)
    return folder


def _refused(argv: list[str], folder: Path, capsys, *words: str) -> str:
    """Run ``argv``: exit 2, one line naming the folder and ``words``, the folder unchanged."""
    before = snapshot(folder)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(folder) in err and all(w in err for w in words), err
    assert snapshot(folder) == before
    return err


# -- the folder ------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, words", [
    (OTHER, ["holds the result of another envelope run"]),  # other settings
    # the same run: its own folder (workers and figures not keyed)
    ([*SMALL[:-2], "--workers", "2", "--no-figures"], None),
])
def test_a_run_of_other_settings_is_refused_before_anything_changes(finished, tmp_path, capsys,
                                                                    argv, words):
    """The run that removed another run's manifest before it refused (its border movements
    computed first) now refuses at once, the folder byte for byte as it was; the same run
    reuses the folder."""
    folder = _copy(finished, tmp_path)
    if words is None:
        assert main(["run", "--config", str(KOOLSTRA_TOML), *argv, "--out", str(folder)]) == 0
        assert ev.load_result(folder).manifest["run_key"] == json.loads(
            (finished / "manifest.json").read_text())["run_key"]
        return
    _refused(["run", "--config", str(KOOLSTRA_TOML), *argv, "--out", str(folder)], folder,
             capsys, *words)


def test_another_config_is_refused_even_without_the_record(finished, tmp_path, capsys):
    """A copy of a run without movements.jsonl and run_key.json: its manifest still says
    whose it is; cey's run was written over it."""
    folder = _copy(finished, tmp_path)
    (folder / MOVEMENTS_FILE).unlink()
    (folder / RUN_KEY_FILE).unlink()
    _refused(["run", "--config", str(CEY_TOML), *SMALL, "--out", str(folder)], folder, capsys,
             "holds the result of another envelope run", "manifest.json")


def test_a_folder_of_files_nobody_wrote_is_refused(tmp_path, capsys):
    """A user's own manifest.json, config.json, endpoints.csv and metrics.csv were all four
    replaced; now nothing says envelope run wrote them."""
    folder = tmp_path / "mine"
    folder.mkdir()
    for name, text in (("manifest.json", '{"mine": true}'), ("config.json", "{}"),
                       ("endpoints.csv", "a\n1\n"), ("metrics.csv", "b\n2\n")):
        (folder / name).write_text(text)
    _refused(["run", "--config", str(KOOLSTRA_TOML), *SMALL, "--out", str(folder)], folder,
             capsys, "holds a manifest.json no envelope command wrote")
    (folder / "manifest.json").unlink()
    _refused(["run", "--config", str(KOOLSTRA_TOML), *SMALL, "--out", str(folder)], folder,
             capsys, "nothing that says envelope run wrote them")


def test_an_unknown_file_is_refused_naming_it(finished, tmp_path, capsys):
    folder = _copy(finished, tmp_path)
    (folder / "notes.txt").write_text("my notes")
    _refused(["run", "--config", str(KOOLSTRA_TOML), *SMALL, "--out", str(folder)], folder,
             capsys, "notes.txt", "does not write")


def test_a_comparison_folder_is_not_a_run_folder(finished, tmp_path, capsys):
    cmp_out = tmp_path / "cmp"
    assert main(["compare", str(finished), str(finished), "--out", str(cmp_out)]) == 0
    _refused(["run", "--config", str(KOOLSTRA_TOML), *SMALL, "--out", str(cmp_out)], cmp_out,
             capsys, "holds the result of envelope compare")
    # and a comparison of other envelopes is not written over it either
    other = _copy(finished, tmp_path, "B")
    _refused(["compare", str(finished), str(other), "--out", str(cmp_out)], cmp_out, capsys,
             "holds the result of another envelope compare")


@pytest.mark.parametrize("command", [
    ["simulate", "--goal", "0", "0", "-5", "--duration", "0.05"],
    ["border", "--distance", "60"],
])
def test_simulate_and_border_refuse_an_envelope_folder(finished, tmp_path, capsys, command):
    folder = _copy(finished, tmp_path)
    _refused([command[0], "--config", str(KOOLSTRA_TOML), *command[1:], "--out", str(folder)],
             folder, capsys, "holds the result of envelope run")


def test_a_record_that_is_a_folder_or_cannot_be_written_is_refused(finished, tmp_path, capsys):
    folder = _copy(finished, tmp_path)
    (folder / MOVEMENTS_FILE).unlink()
    (folder / MOVEMENTS_FILE).mkdir()
    _refused(["run", "--config", str(KOOLSTRA_TOML), *SMALL, "--out", str(folder)], folder,
             capsys, "movements.jsonl", "is a folder")
    immutable = _copy(finished, tmp_path, "immutable")
    record = immutable / MOVEMENTS_FILE
    if subprocess.run(["chattr", "+i", str(record)], capture_output=True).returncode:
        return  # this file system has no immutable files (tmpfs): the folder case above holds
    try:
        _refused(["run", "--config", str(KOOLSTRA_TOML), *SMALL, "--out", str(immutable)],
                 immutable, capsys, "movements.jsonl", "cannot be written")
    finally:
        subprocess.run(["chattr", "-i", str(record)], check=True)


@pytest.mark.parametrize("planted", ["endpoints.csv", ".lock", MOVEMENTS_FILE, "border",
                                     "manifest.json.tmp", "report.html"])
def test_no_symbolic_link_is_followed(finished, tmp_path, capsys, planted):
    """A link planted in an output folder: the command refuses, and the file behind the link
    is untouched (run overwrote it, truncated it, appended to it, or wrote figures there)."""
    folder = _copy(finished, tmp_path)
    target = tmp_path / "private"
    target.mkdir() if planted == "border" else target.write_text("secret\n")
    victim = folder / planted
    if victim.is_dir():
        shutil.rmtree(victim)
    else:
        victim.unlink(missing_ok=True)
    victim.symlink_to(target)
    before = target.read_text() if target.is_file() else sorted(os.listdir(target))
    _refused(["run", "--config", str(KOOLSTRA_TOML), *SMALL, "--out", str(folder)], folder,
             capsys, "symbolic link", planted)
    if planted in ("endpoints.csv", "report.html"):  # report refuses it too
        _refused(["report", str(folder)], folder, capsys, "symbolic link")
    after = target.read_text() if target.is_file() else sorted(os.listdir(target))
    assert after == before


def test_the_report_embeds_only_what_the_manifest_lists(finished, tmp_path):
    folder = _copy(finished, tmp_path)
    (folder / "zz_unlisted.csv").write_text("private,data\n1,2\n")
    page = ev.write_report(folder).read_text()
    assert "zz_unlisted" not in page and "private" not in page
    assert "endpoints" in page  # a listed table is there


def test_an_empty_out_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for command in (["simulate", "--config", str(KOOLSTRA_TOML), "--goal", "0", "0", "-5"],
                    ["run", "--config", str(KOOLSTRA_TOML), *SMALL]):
        assert main([*command, "--out", ""]) == 2
        err = capsys.readouterr().err
        assert "--out: expected a folder path, got ''" in err, err
    assert list(tmp_path.iterdir()) == []  # not the current folder, not results/<name>


def test_a_closed_output_pipe_ends_quietly():
    """`envelope check C | head -1`: the reader goes away after one line."""
    proc = subprocess.run(f"{sys.executable} -m envelope.cli check {KOOLSTRA_TOML} | head -c 1",
                          shell=True, cwd=ROOT, capture_output=True, text=True,
                          executable="/bin/bash")
    assert proc.stderr == "" and proc.returncode == 0


def test_resuming_says_how_many_movements_are_reused_and_computed(tmp_path, capsys):
    out = tmp_path / "r"
    calls = []

    def interrupt(done, total, failed):
        calls.append(done)
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_result(load_config(KOOLSTRA_TOML), RunSettings(8, 60.0, 0.2, 0.0, None, 0), out,
                     workers=1, progress=interrupt, figures=False)
    assert run(out) == 0
    err = capsys.readouterr().err
    assert "resuming: 3 movements of this run recorded, 5 to compute" in err, err


def test_a_finished_refined_run_run_again_reuses_every_round_and_warns_of_nothing(tmp_path,
                                                                                capsys):
    """Each refinement round reads the record for its own directions, and the lines of the
    rounds after it wait for theirs. Before, a finished refined run run again (`make envelope`
    twice) warned at every round but the last that lines were torn or not of this run and
    would be computed again, and then computed nothing."""
    out = tmp_path / "refined"
    options = ["--directions", "16", "--midline-directions", "8", "--refine-tolerance-mm",
               "0.5", "--refine-budget", "8", "--duration", "0.2", "--workers", "1",
               "--no-figures"]
    assert run(out, *options) == 0
    rounds = json.loads((out / "manifest.json").read_text())["refinement"]["rounds"]
    assert len(rounds) > 1 and rounds[-1]["directions"] > 24  # it refined
    record = (out / MOVEMENTS_FILE).read_bytes()
    capsys.readouterr()
    assert run(out, *options) == 0
    err = capsys.readouterr().err
    assert "warning" not in err and "resuming: 24 movements of this run recorded, 0 to compute" \
        in err, err
    assert (out / MOVEMENTS_FILE).read_bytes() == record  # nothing computed again
    assert json.loads((out / "manifest.json").read_text())["refinement"]["rounds"] == rounds


@pytest.mark.slow
def test_workers_end_when_their_parent_is_killed(tmp_path):
    """kill -9 of `envelope run` left its loky workers running 8 s later; they now end within
    the watch interval (0.5 s) and their start-up (measured here under 2 s)."""
    out = tmp_path / "k"
    proc = subprocess.Popen([sys.executable, "-m", "envelope.cli", "run", "--config",
                             str(KOOLSTRA_TOML), "--directions", "60", "--midline-directions",
                             "0", "--refine-tolerance-mm", "0", "--workers", "2", "--out",
                             str(out)], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / MOVEMENTS_FILE).exists() or (out / MOVEMENTS_FILE).read_bytes().count(
                b"\n") < 3:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        group = _group(proc.pid)
        assert len(group) >= 3  # the run and its two workers
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + 10
        while _alive(group - {proc.pid}) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(group - {proc.pid}), "workers outlived their killed parent"
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def _group(pgid: int) -> set[int]:
    """The PIDs of the process group ``pgid`` (from /proc)."""
    pids = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid:
                pids.add(int(entry.name))
    return pids


def _alive(pids: set[int]) -> bool:
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            return True
    return False


# -- folder operations mixed at random ---------------------------------------------------------

TINY = RunSettings(directions=8, goal_distance_mm=60.0, duration_s=0.15, refine_tolerance_mm=0.0,
                   midline_directions=0)  # 8: every movement settles (with 6, two do not: flat)
TINY_OTHER = RunSettings(directions=4, goal_distance_mm=60.0, duration_s=0.15,
                         refine_tolerance_mm=0.0, midline_directions=0)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> pd.DataFrame:
    """The endpoints of an uninterrupted tiny run (no figures)."""
    out = tmp_path_factory.mktemp("reference") / "ref"
    build_result(load_config(KOOLSTRA_TOML), TINY, out, workers=1, figures=False)
    return pd.read_csv(out / "endpoints.csv")


OPERATIONS = st.lists(st.sampled_from(["run", "interrupt", "tear", "junk", "duplicate",
                                       "other_settings", "other_config", "unknown_file",
                                       "link", "drop_manifest"]), min_size=1, max_size=5)


@pytest.mark.slow
@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(operations=OPERATIONS)
def test_random_folder_operations_lose_nothing_and_refusals_change_nothing(
        operations, reference, tmp_path_factory):
    """Any sequence of runs, interruptions, damage (torn or junk lines, a duplicate line, a
    dropped manifest) and refused commands (other settings or config, an unknown file, a
    planted link): every refused command leaves the folder as it was, and a final run after
    the user removed what was refused gives the endpoints of an uninterrupted run."""
    out = tmp_path_factory.mktemp("ops") / "f"
    default, cey = load_config(KOOLSTRA_TOML), load_config(CEY_TOML)

    def build(cfg, settings, progress=None):
        build_result(cfg, settings, out, workers=1, progress=progress, figures=False)

    for op in operations:
        record = out / MOVEMENTS_FILE
        if op == "run":
            build(default, TINY)
        elif op == "interrupt":
            def stop(done, total, failed):
                if done >= 2:
                    raise KeyboardInterrupt
            with pytest.raises(KeyboardInterrupt):
                build(default, TINY, stop)
        elif op in ("tear", "junk", "duplicate") and record.is_file() and record.stat().st_size:
            data = record.read_bytes()
            if op == "tear":
                record.write_bytes(data[:-7])
            elif op == "junk":
                record.write_bytes(data + b'{"not": "a movement"}\n')
            else:  # the last line again, its stopping point moved 5 mm
                try:
                    last = json.loads(data.splitlines()[-1])
                except ValueError:  # torn: nothing to duplicate
                    continue
                if isinstance(last, dict) and "incisor_x_mm" in last:
                    last["incisor_x_mm"] += 5.0
                record.write_bytes(data + json.dumps(last).encode() + b"\n")
        elif op == "drop_manifest":
            (out / "manifest.json").unlink(missing_ok=True)
        elif op in ("other_settings", "other_config", "unknown_file", "link"):
            if not out.exists() or not any(out.iterdir()):
                continue  # an empty folder is anybody's
            planted = {"unknown_file": out / "notes.txt", "link": out / "shortcut"}.get(op)
            if op == "unknown_file":
                planted.write_text("mine")
            elif op == "link":
                planted.symlink_to(tmp_path_factory.getbasetemp())
            before = snapshot(out)
            cfg, settings = {"other_settings": (default, TINY_OTHER),
                             "other_config": (cey, TINY)}.get(op, (default, TINY))
            with pytest.raises(FolderError):
                build(cfg, settings)
            assert snapshot(out) == before
            if planted is not None:
                planted.unlink()
    build(default, TINY)
    pd.testing.assert_frame_equal(pd.read_csv(out / "endpoints.csv"), reference)
    assert ev.load_result(out).manifest["directions"] == TINY.directions
