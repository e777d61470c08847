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

from pepper_mj.files import atomic_write_text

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
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "No space left" in done.stderr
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
