"""Output files: a regular file is replaced atomically; a device, a FIFO or a symlink stays what it is."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from pepper_mj.files import FolderLock, atomic_write_text

EVALUATE = [sys.executable, "-m", "pepper_mj", "evaluate", "--policy", "builtin:scripted",
            "--episodes-per-scenario", "1", "--no-progress", "--json"]


def test_a_regular_file_is_replaced_and_a_new_path_created(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "out.json"
    atomic_write_text(target, "one")
    atomic_write_text(target, "two")
    assert target.read_text() == "two" and [p.name for p in target.parent.iterdir()] == ["out.json"]


def test_evaluate_json_into_a_fifo_writes_through_it(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[str] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    reader.start()
    done = subprocess.run([*EVALUATE, str(fifo)], capture_output=True, text=True, timeout=120)
    reader.join(timeout=30)
    assert done.returncode == 0, done.stderr
    assert stat.S_ISFIFO(fifo.lstat().st_mode), "still a FIFO"
    assert json.loads(got[0])["total"]["episodes"] == 5


def test_a_fifo_nobody_reads_is_a_one_line_error_not_a_hang(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    done = subprocess.run([*EVALUATE, str(fifo)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "no reader" in done.stderr
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


@pytest.mark.skipif(os.geteuid() != 0, reason="mknod of a character device needs root")
def test_evaluate_json_into_a_device_node_leaves_the_node(tmp_path: Path) -> None:
    null = tmp_path / "null"
    os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # the same device as /dev/null
    full = tmp_path / "full"
    os.mknod(full, 0o666 | stat.S_IFCHR, os.makedev(1, 7))  # /dev/full: every write fails
    done = subprocess.run([*EVALUATE, str(null)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert stat.S_ISCHR(null.lstat().st_mode) and null.lstat().st_rdev == os.makedev(1, 3)
    done = subprocess.run([*EVALUATE, str(full)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "no space left" in done.stderr.lower()
    assert stat.S_ISCHR(full.lstat().st_mode) and full.lstat().st_rdev == os.makedev(1, 7)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full", "null"], "no stray temporary files"


def test_evaluate_json_through_a_symlink_keeps_the_link(tmp_path: Path) -> None:
    real = tmp_path / "results" / "eval.json"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "latest.json"
    link.symlink_to(real)
    done = subprocess.run([*EVALUATE, str(link)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert link.is_symlink() and link.resolve() == real
    assert json.loads(real.read_text())["total"]["episodes"] == 5


def test_a_directory_is_refused(tmp_path: Path) -> None:
    with pytest.raises(IsADirectoryError, match="is a directory"):
        atomic_write_text(tmp_path, "x")


def test_output_paths_are_checked_before_any_work(tmp_path: Path) -> None:
    import time

    afile = tmp_path / "afile"
    afile.write_text("in the way")
    commands = (
        (["validate", "--policy", "builtin:scripted", "--out", str(afile / "sub")], "is a file, not a folder"),
        (["demo", "--out", str(afile / "d")], "is a file, not a folder"),
        (["evaluate", "--policy", "builtin:scripted", "--json", str(tmp_path)], "is a folder; give a file name"),
        (["robot", "run", "--url", "tcp://127.0.0.1:9", "--policy", "builtin:scripted", "--json",
          str(afile / "x.json")], "is a file, not a folder"),
        (["train", "--config", "training/configs/paper_best.toml", "--out", str(afile)], "is not a folder"),
    )
    for command, text in commands:
        started = time.monotonic()
        done = subprocess.run([sys.executable, "-m", "pepper_mj", *command], capture_output=True, text=True,
                              timeout=120, cwd=Path(__file__).resolve().parents[1])
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and text in done.stderr, done.stderr
        assert time.monotonic() - started < 30, "refused before any work"
    assert afile.read_text() == "in the way"


def test_temporary_files_a_killed_writer_left_are_removed_on_the_next_write(tmp_path: Path) -> None:
    import socket

    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead = int(done.stdout)  # that process has ended
    host = socket.gethostname()
    target = tmp_path / "checkpoint.pt"
    left = tmp_path / f".checkpoint.pt.{host}.{dead}.x1y2.tmp"
    writing = tmp_path / f".checkpoint.pt.{host}.{os.getpid()}.z3w4.tmp"  # a live writer's: kept
    elsewhere = tmp_path / f".checkpoint.pt.otherhost.{dead}.q5r6.tmp"  # another host's: not ours to judge
    for path in (left, writing, elsewhere):
        path.write_bytes(b"x" * 1000)
    atomic_write_text(target, "new")
    assert target.read_text() == "new"
    assert not left.exists() and writing.exists() and elsewhere.exists()


SCENES = """
[[scene]]
name = "{0}-near"
expected = "interacted"
[[scene.people]]
azimuth_deg = 0
distance_m = 1.1

[[scene]]
name = "{0}-empty"
expected = "idle"
"""


def test_a_validate_rerun_killed_mid_way_leaves_the_earlier_report_whole(tmp_path: Path) -> None:
    import time

    from pepper_mj.policy import load
    from pepper_mj.scenes.cases import family_cases
    from pepper_mj.scenes.scene_files import load_scene_file
    from pepper_mj.validate import validate

    out = tmp_path / "val"
    first, second = tmp_path / "first.toml", tmp_path / "second.toml"
    first.write_text(SCENES.format("first"))
    second.write_text(SCENES.format("second"))
    validate(load("builtin:scripted"), out, 1, cases=family_cases(load_scene_file(first)), baselines=(),
             progress=False)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".lock"}
    assert {"report.md", "episode-first-near.mp4", "episode-first-empty.mp4"} <= set(before)
    rerun = subprocess.Popen([sys.executable, "-m", "pepper_mj", "validate", "--policy", "builtin:random",
                              "--scenes", str(second), "--episodes-per-scenario", "1", "--out", str(out),
                              "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not list(out.glob(".staging-*/episode-*")) and time.monotonic() < deadline and rerun.poll() is None:
        time.sleep(0.05)
    rerun.kill()
    rerun.wait()
    assert list(out.glob(".staging-*")), "the rerun was killed while it wrote its videos"
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".lock"}
    assert after == before, "the earlier report and its videos, unchanged and alone"
    validate(load("builtin:random"), out, 1, cases=family_cases(load_scene_file(second)), baselines=(),
             progress=False)
    names = {p.name for p in out.iterdir()}
    assert "episode-second-near.mp4" in names and not any(n.startswith("episode-first") for n in names)
    assert not any(n.startswith(".staging-") for n in names), "the killed run's half is gone"
    assert "builtin:random" in (out / "report.md").read_text()


def test_demo_keeps_to_the_folder_lock(tmp_path: Path) -> None:
    """While another command holds the report folder, ``demo --out`` into it stops at once, in one line."""
    out = tmp_path / "shared"
    with FolderLock(out):
        done = subprocess.run([sys.executable, "-m", "pepper_mj", "demo", "--out", str(out), "--episodes-per-scenario",
                               "1", "--no-progress"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "is in use by pid" in done.stderr, done.stderr
    assert sorted(p.name for p in out.iterdir()) == [".lock"], "nothing was written"


def _evaluate_into(target: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*EVALUATE, str(target)], capture_output=True, text=True, timeout=120)


def test_a_symlink_loop_as_json_or_out_is_one_line_before_any_work(tmp_path: Path) -> None:
    loop = tmp_path / "loop.json"
    os.symlink(loop, loop)
    done = _evaluate_into(loop)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "is a symlink loop" in done.stderr, done.stderr
    assert "Success" not in done.stdout, "nothing ran"
    folder = tmp_path / "report"
    os.symlink(folder, folder)
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "validate", "--policy", "builtin:scripted", "--out",
                           str(folder)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "is a symlink loop" in done.stderr, done.stderr


def test_a_long_file_name_keeps_its_result_and_a_too_long_one_is_refused_first(tmp_path: Path) -> None:
    long = tmp_path / ("r" * 245 + ".json")
    done = _evaluate_into(long)
    assert done.returncode == 0, done.stderr
    assert json.loads(long.read_text())["total"]["episodes"] == 5
    assert [p.name for p in tmp_path.iterdir()] == [long.name], "no temporary file left"
    too_long = tmp_path / ("r" * 256 + ".json")
    done = _evaluate_into(too_long)
    assert done.returncode == 2 and "longer than this file system takes (255)" in done.stderr
    assert "Success" not in done.stdout


def test_a_replaced_file_keeps_its_mode_and_a_read_only_or_linked_one_is_refused_first(tmp_path: Path) -> None:
    private = tmp_path / "private.json"
    private.write_text("{}")
    private.chmod(0o600)
    assert _evaluate_into(private).returncode == 0
    assert stat.S_IMODE(private.stat().st_mode) == 0o600 and json.loads(private.read_text())["total"]
    frozen = tmp_path / "frozen.json"
    frozen.write_text("kept")
    frozen.chmod(0o444)
    done = _evaluate_into(frozen)
    assert done.returncode == 2 and "is read-only" in done.stderr and frozen.read_text() == "kept"
    linked, other = tmp_path / "linked.json", tmp_path / "other.json"
    linked.write_text("kept")
    os.link(linked, other)
    done = _evaluate_into(linked)
    assert done.returncode == 2 and "has 2 hard links" in done.stderr and "Success" not in done.stdout
    assert linked.read_text() == other.read_text() == "kept" and linked.stat().st_ino == other.stat().st_ino


def test_a_fifo_nobody_reads_is_found_before_the_work(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    done = _evaluate_into(fifo)
    assert done.returncode == 2 and "no reader" in done.stderr and "Success" not in done.stdout, "before the work"


def test_a_folders_new_set_keeps_modes_and_symlinks_as_a_single_file_does(tmp_path: Path) -> None:
    from pepper_mj.files import staged_folder

    out, elsewhere = tmp_path / "report", tmp_path / "elsewhere.md"
    with staged_folder(out) as stage:
        (stage / "hall.json").write_text("first")
        (stage / "report.md").write_text("first")
    (out / "hall.json").chmod(0o600)
    (out / "report.md").rename(elsewhere)
    os.symlink(elsewhere, out / "report.md")
    with staged_folder(out, last=["report.md"]) as stage:
        (stage / "hall.json").write_text("second")
        (stage / "report.md").write_text("second")
    assert (out / "hall.json").read_text() == "second" and stat.S_IMODE((out / "hall.json").stat().st_mode) == 0o600
    assert (out / "report.md").is_symlink() and elsewhere.read_text() == "second"


def test_a_hall_folder_holding_a_hard_linked_file_is_refused_before_any_work(tmp_path: Path) -> None:
    pytest.importorskip("jupedsim")
    out = tmp_path / "hall"
    out.mkdir()
    (out / "hall.json").write_text("kept")
    os.link(out / "hall.json", tmp_path / "copy.json")
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "hall", "--hall", "shop", "--policy",
                           "builtin:scripted", "--hours", "0.01", "--no-progress", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "hall.json has 2 hard links" in done.stderr and (tmp_path / "copy.json").read_text() == "kept"
