"""Load once: a hall file is read once per run, a policy once per run and once per worker, on every
engine (the reads counted with an audit hook on ``open``)."""

from __future__ import annotations

import os
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("jupedsim")

from pepper_mj.cli import main  # noqa: E402
from pepper_mj.engines import LocalEngine  # noqa: E402
from pepper_mj.evaluation import Block  # noqa: E402
from pepper_mj.hall.halls import load_hall  # noqa: E402
from pepper_mj.hall.run import Shard  # noqa: E402
from pepper_mj.hall.world import hall_world  # noqa: E402
from pepper_mj.policy import checkpoint_file  # noqa: E402
from pepper_mj.scenes.cases import paper_cases  # noqa: E402
from pepper_mj.work import Loaded, run_work  # noqa: E402
from pepper_mj.worlds import WorldSpec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
WATCHED: dict[str, str] = {}
"""The files whose opens are counted in this process (resolved path -> what it is)."""
OPENS: Counter[str] = Counter()


def _count_opens(event: str, args: tuple) -> None:
    if event == "open" and WATCHED and isinstance(args[0], (str, os.PathLike)):
        what = WATCHED.get(os.path.realpath(args[0]))
        if what is not None:
            OPENS[what] += 1


sys.addaudithook(_count_opens)  # audit hooks stay for the life of the process: it counts only what is WATCHED


@dataclass(frozen=True)
class Counted:
    """A unit of work run with this worker's opens of the watched files counted (in a spawned worker
    too: this module is imported there to unpickle it)."""

    work: Any
    watched: tuple[tuple[str, str], ...]

    def run(self, loaded: Loaded) -> tuple[int, dict[str, int]]:
        WATCHED.update(self.watched)
        self.work.run(loaded)
        return os.getpid(), dict(OPENS)


def _hall_file(tmp_path: Path) -> Path:
    file = tmp_path / "hall.toml"
    file.write_text((ROOT / "halls" / "shop.toml").read_text())
    return file


def test_every_engine_worker_reads_a_policy_once_and_no_hall_file(tmp_path: Path) -> None:
    file = _hall_file(tmp_path)
    hall, world = load_hall(file), hall_world(load_hall(file))
    default = os.path.realpath(checkpoint_file("builtin:default"))
    watched = ((default, "policy"), (os.path.realpath(file), "hall"))
    works = [Counted(Shard(hall, world, spec, 0, hour, 2.0, False), watched)
             for spec in ("builtin:default", "builtin:scripted") for hour in range(4)]
    voiced = WorldSpec("panorama").with_options(voice_cue=True, motion_cue=True)  # as evaluate makes it for the default
    works += [Counted(Block(voiced, "builtin:default", case, 0, 0, 3, 3), watched) for case in paper_cases()]
    with LocalEngine(2) as engine:
        results = list(engine.map_unordered(run_work, works))
    last = {pid: opens for pid, opens in results}  # each worker's count after its last work
    assert len(results) == len(works) and last
    for opens in last.values():
        assert opens.get("hall", 0) == 0, opens  # the shards carry the hall as the driver read it
        assert opens.get("policy", 0) <= 1, opens  # a checkpoint is read once per worker, whatever its works
    assert any(opens.get("policy") == 1 for opens in last.values())  # and it was read (the count counts)


def test_a_hall_run_reads_its_hall_file_once_and_each_policy_once(tmp_path: Path) -> None:
    file = _hall_file(tmp_path)
    WATCHED.update({os.path.realpath(checkpoint_file("builtin:default")): "policy", os.path.realpath(file): "hall"})
    OPENS.clear()
    try:
        code = main(["hall", "--hall", str(file), "--policy", "builtin:default", "--compare", "builtin:scripted",
                     "--hours", "0.005", "--out", str(tmp_path / "out"), "--no-progress", "--engine", "serial"])
    finally:
        WATCHED.clear()
    assert code == 0 and (tmp_path / "out" / "hall.json").is_file()
    assert OPENS == {"hall": 1, "policy": 1}, OPENS
