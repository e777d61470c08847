"""``validate`` flows one way: each policy and the scene file read once, and its videos replay the
episodes it evaluated."""

from __future__ import annotations

import json
from pathlib import Path

import pepper_mj.arguments
import pepper_mj.cli
import pepper_mj.validate
from pepper_mj.engines import make_engine
from pepper_mj.evaluation import evaluate
from pepper_mj.policy import load
from pepper_mj.scenes.cases import family_cases, paper_cases
from pepper_mj.scenes.scene_files import load_scene_file
from pepper_mj.validate import episode_videos
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.options import WorldOptions

FAMILIES = ["caller-behind-a-near-silent-one", "door-bangs", "at-the-tablet"]


def test_each_video_replays_the_evaluated_episode_0_of_its_case(tmp_path: Path) -> None:
    """The evaluation's episode 0 of every case, as a worker of a process pool ran it, and the video's
    replay here, from the same world spec and seed, end alike: steps, positive steps, outcome,
    success, robot seconds and whom."""
    policy = load("builtin:default")
    world = WorldSpec("mujoco", options=WorldOptions(keep_waiting=True))
    cases = paper_cases((1, 3)) + family_cases(load_scene_file("lobby", FAMILIES))
    with make_engine("local", 2) as pool:
        evaluation = evaluate(policy, world, 3, seed=11, cases=cases, engine=pool, progress=False)
    videos = episode_videos(policy, world, cases, 11, tmp_path)
    assert set(videos) == set(evaluation.first_episodes) == {case.key for case in cases}
    for key, (name, record) in videos.items():
        assert record == evaluation.first_episodes[key], key
        assert (tmp_path / name).stat().st_size > 0


def test_validate_loads_each_policy_and_reads_the_scene_file_once(tmp_path: Path, monkeypatch) -> None:
    calls: dict[str, list] = {"load": [], "scene_file": []}

    def counted(name: str, real):
        def call(*args, **kwargs):
            calls[name].append(args[0])
            return real(*args, **kwargs)
        return call

    monkeypatch.setattr(pepper_mj.cli, "load", counted("load", pepper_mj.cli.load))
    monkeypatch.setattr(pepper_mj.validate, "load", counted("load", pepper_mj.validate.load))
    monkeypatch.setattr(pepper_mj.arguments, "load_scene_file", counted("scene_file", load_scene_file))
    out = tmp_path / "report"
    args = ["validate", "--policy", "builtin:scripted", "--scenes", "lobby", "--family", FAMILIES[1],
            "--episodes-per-scenario", "1", "--seed", "2", "--out", str(out), "--no-progress"]
    assert pepper_mj.cli.main(args) == 0
    assert sorted(calls["load"]) == ["builtin:basic-awareness", "builtin:random", "builtin:scripted"]
    assert [str(path) for path in calls["scene_file"]] == ["lobby"]
    results = json.loads((out / "results.json").read_text())
    assert results["mujoco"]["world_spec"]["name"] == "mujoco" and set(results["mujoco"]["scenarios"]) == {FAMILIES[1]}
