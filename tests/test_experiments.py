"""Experiment files: tables parsed into their owners, extends, grids, the old flat form refused and
converted, and sweeps that run each distinct run once."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from pepper_mj_training.config import (
    Experiment,
    experiment_from_meta,
    experiment_from_tables,
    load_experiment,
)
from pepper_mj_training.old_forms import FLAT_KEYS, convert_file

from pepper_mj.scenes.paper import DEFAULT_SAMPLER
from pepper_mj.task import DEFAULT_TASK
from pepper_mj.worlds.panorama import PanoramaConfig

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "training" / "configs"


def test_the_papers_configs_load_into_their_tables() -> None:
    assert len(load_experiment(CONFIGS / "paper_grid.toml")) == 18
    best = load_experiment(CONFIGS / "paper_best.toml")[0]
    assert (best.network.hidden, best.network.activation, best.algorithm.episodes) == ((200, 100), "sigmoid", 10000)
    a = best.algorithm
    assert (a.learning_rate, a.gamma, a.buffer_size, a.batch_size, a.target_update) == (1e-3, 0.9, 3000, 128, 100)
    assert best.world == PanoramaConfig() and best.world.task.rewards == "paper", "the paper's world, untouched"
    assert {c.network.activation for c in load_experiment(CONFIGS / "paper_table11_activations.toml")} == {
        "relu", "leaky_relu", "sigmoid"}
    names = [r.name for r in load_experiment(CONFIGS / "paper_grid.toml")]
    assert names[:2] == ["grid_hidden150-75_episodes5000_sigmoid", "grid_hidden150-75_episodes5000_relu"], (
        "run names (and so the folders of results/reproduction) as before the tables")


@pytest.mark.parametrize("text, message", [
    ("[network]\nhiden = [1, 2]\n", r"bad.toml:2: network.hiden: unknown key \(known: hidden, activation"),
    ("[algorithm]\ngamma = \"high\"\n", r"bad.toml:2: algorithm.gamma: must be a number, got 'high'"),
    ("[algorithm]\nlearning_rate = nan\n", "bad.toml:2: algorithm.learning_rate: must be finite"),
    ("[world.task]\nrewards = \"identity\"\n", "bad.toml:2: world.task.rewards: must be one of paper, who-to-greet"),
    ("[world.sampler]\nnear_range_m = [0.55, 1.5]\n", "bad.toml:2: world.sampler.near_range_m: must keep d below"),
    ("[wrld]\nmax_episode_steps = 3\n", r"bad.toml:1: wrld: keys outside the tables.*wrld \(not a setting\)"),
    ("[grid]\nhidden = [[4, 4]]\n", r"bad.toml:2: grid.hidden: names no setting: use a path such as"),
    ('extends = "bad.toml"\n', "extends itself"),
])
def test_a_bad_experiment_file_is_one_error_naming_the_table_and_key(tmp_path: Path, text: str, message: str) -> None:
    """FILE:LINE: KEY: why, the grammar of every file a user writes."""
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_experiment(bad)


def test_a_mistake_in_the_file_an_experiment_extends_names_that_file(tmp_path: Path) -> None:
    (tmp_path / "base.toml").write_text("[algorithm]\nepisodes = 20\ngamma = 7\n")
    (tmp_path / "top.toml").write_text('extends = "base.toml"\n[network]\nhidden = [8, 4]\n')
    with pytest.raises(ValueError, match=r"base.toml:3: algorithm.gamma: must be within \[0, 1\], got 7"):
        load_experiment(tmp_path / "top.toml")


FLAT = """name = "flat"
episodes = 70000
hidden = [200, 100]
last_action_input = true
voice_cue = true
identity_reward = true
localiser_errors = true
voice_latch = true
min_height_m = 1.0
near_range_max_m = 1.45
crowd_probability = 0.3

[grid]
seed = [1, 2]
"""


def _refused_then_converted(tmp_path: Path, text: str, moved: dict[str, str]) -> list[Experiment]:
    """A file of an old form is refused in one line naming where each of ``moved``'s keys went, and
    --convert's rewrite of it loads: its runs."""
    old = tmp_path / "old.toml"
    old.write_text(text)
    with pytest.raises(ValueError) as refused:
        load_experiment(old)
    message = str(refused.value)
    assert "\n" not in message and "pepper-mj train --convert" in message
    for key, place in moved.items():
        assert f"{key} -> {place}" in message, message
    converted = tmp_path / "converted.toml"
    converted.write_text(convert_file(old))
    return load_experiment(converted)


def test_the_old_flat_form_is_refused_naming_where_each_key_went_and_converts_to_the_same_runs(tmp_path: Path) -> None:
    runs = _refused_then_converted(tmp_path, FLAT, {
        "episodes": "[algorithm] episodes", "last_action_input": "[network] last_action",
        "min_height_m": "[world.sampler] height_m", "identity_reward": "[world.task] rewards"})
    assert [r.name for r in runs] == ["flat_seed1", "flat_seed2"] and [r.algorithm.seed for r in runs] == [1, 2]
    run = runs[0]
    assert run.algorithm.episodes == 70000 and run.network.last_action
    assert (run.world.task.voice_cue, run.world.task.rewards) == (True, "who-to-greet")
    assert run.world.sampler.height_m == (1.0, DEFAULT_SAMPLER.height_m[1])
    assert run.world.sampler.near_range_m == (DEFAULT_SAMPLER.near_range_m[0], 1.45)
    assert run.world.sampler.crowd_probability == 0.3
    converted = tomllib.loads(convert_file(tmp_path / "old.toml"))
    assert converted["world"]["task"] == {"rewards": "who-to-greet", "voice_cue": True}


OLD_TABLES = """name = "cadence"
[algorithm]
episodes = 300
eval_every = 100
eval_episodes_per_scenario = 5
keep_best = true
checkpoint_every = 50
init = "builtin:default"
init_member = 2

[grid]
"algorithm.checkpoint_every" = [50, 150]
"""


def test_the_old_tables_form_is_refused_naming_where_each_key_went_and_converts(tmp_path: Path) -> None:
    """The run's cadence and its start moved out of [algorithm] (SB3 keeps its callbacks apart from the
    algorithm's arguments); --convert rewrites a file, and a checkpoint of that form reads as before."""
    runs = _refused_then_converted(tmp_path, OLD_TABLES, {
        "[algorithm] eval_every": "[run] eval_every", "[algorithm] keep_best": "[run] keep_best",
        "[algorithm] init": "[init] policy", "[algorithm] init_member": "[init] member"})
    assert [r.run.checkpoint_every for r in runs] == [50, 150]
    for run in runs:
        assert (run.algorithm.episodes, run.run.eval_every, run.run.eval_episodes_per_scenario) == (300, 100, 5)
        assert run.run.keep_best and (run.init.policy, run.init.member) == ("builtin:default", 2)
    meta = tomllib.loads(OLD_TABLES)
    meta.pop("grid")
    assert experiment_from_meta(meta, "checkpoint") == runs[0].with_settings(name="cadence")


@pytest.mark.parametrize("flags", [{"identity_reward": True}, {"identity_reward": True, "voice_latch": True}])
def test_reward_flag_combinations_no_kept_policy_trains_with_are_not_converted(tmp_path: Path, flags: dict) -> None:
    flat = tmp_path / "flags.toml"
    flat.write_text("".join(f"{key} = true\n" for key in flags))
    with pytest.raises(ValueError, match="a reward set no kept policy trains with"):
        convert_file(flat)


def test_every_flat_key_has_a_place_in_the_tables() -> None:
    experiment = Experiment().to_tables()
    for key, path in FLAT_KEYS.items():
        table = experiment
        *parents, last = path.split(".")
        for parent in parents:
            table = table[parent]
        assert last in table, (key, path)


def test_a_checkpoint_of_the_flat_form_is_read_as_the_same_experiment() -> None:
    flat = {"name": "old", "episodes": 5000, "hidden": [150, 75], "activation": "relu", "voice_cue": False,
            "identity_reward": False, "localiser_errors": False, "voice_latch": False, "keep_waiting_probability": 0.0,
            "min_height_m": 1.5, "reset_sound_threshold_deg": 15.0}
    experiment = experiment_from_meta(flat, "checkpoint")
    assert experiment == load_experiment(CONFIGS / "paper_table10_leaky.toml")[0].with_settings(
        name="old", **{"network.activation": "relu"})


def test_the_shipped_default_is_trained_by_the_recipe_in_the_tree() -> None:
    """Each member's config, as shipped beside ``default.pt``, is ``default.toml`` or
    ``default_2.toml`` (its ``extends``), setting for setting; only the run's name differs (members 1
    and 2 are the runs' best checkpoints, 3 and 4 their last)."""
    shipped = ROOT / "pepper_mj" / "policies"
    for member, recipe in ((1, "default.toml"), (2, "default_2.toml"), (3, "default.toml"), (4, "default_2.toml")):
        (trained,) = load_experiment(shipped / f"default-{member}.toml")
        (tree,) = load_experiment(CONFIGS / recipe)
        assert trained.with_settings(name=tree.name) == tree
    first, second = (load_experiment(CONFIGS / name)[0] for name in ("default.toml", "default_2.toml"))
    assert second.with_settings(name=first.name, **{"algorithm.seed": 117, "world.sampler.crowd_probability": 0.3}
                                ) == first, "default_2 extends default: its seed and its share of crowds"


def test_the_range_edge_options_reach_the_interaction_edge_in_training_only() -> None:
    """Paper-faithful configs keep the sampler's 0.15 m margins; a recipe draws up to the d = 0.5 edge."""
    from pepper_mj.scenes.paper import sample_scene
    from pepper_mj.task import Outcome

    edge = experiment_from_tables({"world": {"sampler": {"near_range_m": [0.55, 1.48], "far_range_m": [1.52, 2.8],
                                                         "height_m": [1.0, 1.95]}}}, "edge").world.sampler
    rng = np.random.default_rng(0)
    ranges = {True: [], False: []}
    for _ in range(3000):
        scene = sample_scene(4, rng, edge)
        ranges[scene.expected is Outcome.INTERACTED].append(scene.people[0].sonar_range_m)
    assert 1.45 < max(ranges[True]) <= 1.48 and 1.52 <= min(ranges[False]) < 1.55


def test_a_reset_margin_reaches_the_training_task_only() -> None:
    """``reset_sound_threshold_deg`` of ``[world.task]``: a RESET 10 deg off the sound is Eq. 4's return
    for the paper's judge and wrong for a run that asks for a 7.5 deg margin."""
    from pepper_mj.actions import Action
    from pepper_mj.observation import Observation
    from pepper_mj.rewards import judge
    from pepper_mj.task import Outcome, Percept, Pose

    task = experiment_from_tables({"world": {"task": {"reset_sound_threshold_deg": 7.5}}}, "margin").world.task
    for bearing, margin_outcome in ((10.0, Outcome.WRONG_RESET), (-7.0, Outcome.RETURNED)):
        at = Percept(Observation(theta=bearing / 180.0), Pose(0.0, 0.0, 65.0))
        assert judge(at, Action.RESET, at, task).outcome is margin_outcome
        assert judge(at, Action.RESET, at, DEFAULT_TASK).outcome is Outcome.RETURNED
    for bad in (0.0, -5.0, 200.0):
        with pytest.raises(ValueError, match="reset_sound_threshold_deg"):
            experiment_from_tables({"world": {"task": {"reset_sound_threshold_deg": bad}}}, "margin")


SMALL = """[algorithm]
episodes = 20
buffer_size = 200
learning_starts = 64
batch_size = 32

[run]
eval_every = 0
checkpoint_every = 0

[network]
hidden = [16, 8]
"""


def test_sweep_runs_each_distinct_run_once_and_resumes(tmp_path: Path) -> None:
    (tmp_path / "one.toml").write_text('name = "one"\n' + SMALL + 'activation = "relu"\n')
    grid = '\n[grid]\n"network.activation" = ["relu", "sigmoid"]\n'
    (tmp_path / "grid.toml").write_text('name = "grid"\n' + SMALL + grid)
    out = tmp_path / "sweep"
    command = [sys.executable, "-m", "pepper_mj", "sweep", "--config", str(tmp_path / "one.toml"),
               str(tmp_path / "grid.toml"), "--seeds", "0", "--workers", "1", "--out", str(out),
               "--episodes-per-scenario", "4"]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((out / "summary.json").read_text())["runs"]
    assert sorted((r["name"], r["activation"]) for r in rows) == [("grid_sigmoid", "sigmoid"), ("one", "relu")]
    assert all(r["evaluation"]["episodes_per_scenario"] == 4 for r in rows)
    again = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "(2 already done)" in again.stdout


def test_the_configs_in_the_tree_are_a_users_guide() -> None:
    """The paper's experiments, the shipped default's recipe and an example to copy, each loading."""
    files = sorted(CONFIGS.glob("*.toml"))
    assert len(files) <= 12, [f.name for f in files]
    assert {"paper_best.toml", "paper_grid.toml", "default.toml", "default_2.toml"} <= {f.name for f in files}
    for file in files:
        assert load_experiment(file), file
