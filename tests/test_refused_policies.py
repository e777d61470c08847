"""Policies that cannot be trusted are refused: NaN weights at save and at load, crafted architectures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import torch

from pepper_mj.observation import VOICE_FIELDS
from pepper_mj.policy import load
from pepper_mj.qnetwork import CheckpointError, QNetwork, save_checkpoint

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]


def _checkpoint(path: Path, architecture: dict, poison: float | None = None) -> Path:
    net = QNetwork((16, 8), "sigmoid")
    if poison is not None:
        with torch.no_grad():
            net.head.weight[0, 0] = poison
    save_checkpoint(path, {"q": net.state_dict()}, {"kind": "policy", "architecture": architecture})
    return path


@pytest.mark.parametrize("poison", [float("nan"), float("inf")])
def test_a_non_finite_checkpoint_is_refused_by_load_evaluate_and_robot_run(tmp_path: Path, poison: float) -> None:
    bad = _checkpoint(tmp_path / "bad.pt", {"hidden": [16, 8], "activation": "sigmoid"}, poison)
    with pytest.raises(CheckpointError, match="NaN or infinite"):
        load(str(bad))
    for command in (["evaluate", "--policy", str(bad), "--episodes-per-scenario", "1"],
                    ["robot", "run", "--url", "tcp://127.0.0.1:9", "--policy", str(bad)]):
        done = subprocess.run([*PEPPER_MJ, *command], capture_output=True, text=True, timeout=120)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and "NaN or infinite" in done.stderr, done.stderr


@pytest.mark.parametrize("architecture", [
    {"hidden": [200000, 200000], "activation": "sigmoid"},  # would allocate 160 GB
    {"hidden": [True, True], "activation": "sigmoid"},
    {"hidden": [16], "activation": "sigmoid"},
    {"hidden": [16, 8], "activation": "tanh"},
    ["not", "a", "dict"],
])
def test_a_crafted_architecture_with_a_valid_digest_is_a_clear_error(tmp_path: Path, architecture) -> None:
    path = _checkpoint(tmp_path / "crafted.pt", {"hidden": [16, 8], "activation": "sigmoid"})
    net = QNetwork((16, 8), "sigmoid")
    save_checkpoint(path, {"q": net.state_dict()}, {"kind": "policy", "architecture": architecture})
    with pytest.raises(CheckpointError, match="architecture is malformed|no Q-network"):
        load(str(path))


def test_a_diverging_training_stops_with_a_one_line_error_and_writes_no_policy(tmp_path: Path) -> None:
    config = tmp_path / "diverge.toml"
    config.write_text('name = "diverge"\n[algorithm]\nepisodes = 60\nbuffer_size = 200\nlearning_starts = 64\n'
                      'batch_size = 32\nlearning_rate = 1e30\n[run]\neval_every = 0\ncheckpoint_every = 0\n'
                      '[network]\nhidden = [16, 8]\n')
    out = tmp_path / "run"
    done = subprocess.run([*PEPPER_MJ, "train", "--config", str(config), "--out", str(out), "--no-progress",
                           "--no-tensorboard"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "training diverged in episode" in done.stderr and "learning_rate" in done.stderr
    assert not (out / "policy.pt").exists()


def test_two_trainings_into_one_folder_one_runs_the_other_stops_at_once(tmp_path: Path) -> None:
    import time

    config = tmp_path / "long.toml"
    config.write_text('name = "long"\n[algorithm]\nepisodes = 5000\nbuffer_size = 200\nlearning_starts = 64\n'
                      'batch_size = 32\n[run]\neval_every = 0\ncheckpoint_every = 20\n[network]\nhidden = [16, 8]\n')
    out = tmp_path / "run"
    command = [*PEPPER_MJ, "train", "--config", str(config), "--out", str(out), "--no-progress", "--no-tensorboard"]
    first = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not (out / "checkpoint.pt").exists():
            assert time.monotonic() < deadline and first.poll() is None, "the first run did not start"
            time.sleep(0.05)
        second = subprocess.run([*command, "--seed", "7"], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2 and second.stderr.count("\n") == 1, second.stderr
        assert "is in use by pid" in second.stderr and ".lock" in second.stderr
        assert first.poll() is None, "the first run goes on"
    finally:
        first.kill()  # as kill -9: the lock goes with the process
        first.wait()
    assert "seed = 0" in (out / "config.toml").read_text(), "the second run wrote nothing"
    from pepper_mj.qnetwork import load_checkpoint

    done = load_checkpoint(out / "checkpoint.pt")[1]["episode"]
    more = subprocess.run([*PEPPER_MJ, "train", "--resume", str(out), "--episodes", str(done + 10), "--no-progress",
                           "--no-tensorboard"], capture_output=True, text=True, timeout=300)
    assert more.returncode == 0, more.stderr
    rows = (out / "metrics.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == list(range(1, done + 11)), "one row per episode, none twice"


def test_bad_input_is_one_line_naming_what_is_wrong(tmp_path: Path) -> None:
    text = tmp_path / "notes.pt"
    text.write_text("hello, this is not a checkpoint\n")
    huge = "1" + "0" * 400
    scene = tmp_path / "huge.toml"
    scene.write_text(f'[[scene]]\nname = "a"\n[[scene.people]]\nazimuth_deg = {huge}\ndistance_m = 1\n')
    config = tmp_path / "huge_config.toml"
    config.write_text(f'name = "huge"\nepisodes = {huge}\n')
    for command, expected in (
        (["evaluate", "--policy", str(text)], "not a checkpoint"),
        (["evaluate", "--policy", "builtin:scripted", "--scenes", str(scene)],
         "huge.toml:4: scene[0].people[0].azimuth_deg: must be a number of ordinary size"),
        (["train", "--config", str(config), "--out", str(tmp_path / "run")],
         "huge_config.toml:2: episodes: must be a number of ordinary"),
        (["evaluate", "--policy", "builtin:scripted", "--seed", "9" * 30], "argument --seed"),
        (["evaluate", "--policy", "builtin:scripted", "--episodes-per-scenario", "9" * 20],
         "argument --episodes-per-scenario"),
    ):
        done = subprocess.run([*PEPPER_MJ, *command], capture_output=True, text=True, timeout=120)
        last = done.stderr.strip().splitlines()[-1]  # argparse's usage lines come before its error line
        assert done.returncode == 2 and expected in last and "Traceback" not in done.stderr, done.stderr
    assert not (tmp_path / "run").exists()
    from pepper_mj.worlds.panorama import PanoramaEnv

    with pytest.raises(ValueError, match=r"scene.people\[0\].distance_m: must be a number of ordinary size"):
        PanoramaEnv().reset(options={"scene": {"people": [{"azimuth_deg": 0, "distance_m": int(huge)}]}})


@pytest.mark.parametrize("backend", ["bogus", "glx"])
def test_an_unusable_gl_backend_is_one_line_before_any_evaluation(tmp_path: Path, backend: str) -> None:
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = backend
    out = tmp_path / "report"
    done = subprocess.run([*PEPPER_MJ, "validate", "--policy", "builtin:scripted", "--episodes-per-scenario", "1",
                           "--out", str(out)], capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert f"MUJOCO_GL='{backend}'" in done.stderr and "MUJOCO_GL=egl" in done.stderr
    assert not out.exists(), "nothing was run or written"


@pytest.mark.parametrize("table, key, value, message", [
    ("network", "hidden", [True, True], r"config.network.hidden\[0\]: must be an integer"),
    ("network", "hidden", [0, 8], r"config.network.hidden\[0\]: must be within \[1, 4096\]"),
    ("run", "eval_episodes_per_scenario", 0, r"config.run.eval_episodes_per_scenario: must be within \[1, "),
    ("world.task", "rewards", "identity", "config.world.task.rewards: must be one of paper, who-to-greet"),
])
def test_odd_training_configs_are_refused(table: str, key: str, value, message: str) -> None:
    from pepper_mj_training.config import experiment_from_tables

    *parents, last = table.split(".")
    tables: dict = {}
    inner = tables
    for name in (*parents, last):
        inner = inner.setdefault(name, {})
    inner[key] = value
    with pytest.raises(ValueError, match=message):
        experiment_from_tables(tables, "config")


@pytest.mark.parametrize("url", ["tcp://127.0.0.1:99999", "tcp://127.0.0.1:abc", "http://127.0.0.1:9559"])
def test_robot_serve_refuses_a_listen_url_it_cannot_honour(url: str) -> None:
    pytest.importorskip("qi")
    done = subprocess.run([*PEPPER_MJ, "robot", "serve", "--listen", url], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "--listen must be" in done.stderr, done.stderr


def test_a_seven_input_network_round_trips_and_other_input_counts_are_refused(tmp_path) -> None:
    import numpy as np

    from pepper_mj.policy import DQNPolicy

    net = QNetwork(inputs=7)
    assert net.architecture()["inputs"] == 7 and "inputs" not in QNetwork().architecture()
    assert QNetwork.from_architecture(net.architecture()).inputs == 7
    policy = DQNPolicy(net, "seven")
    assert policy.state == VOICE_FIELDS and policy.q_values(np.zeros(7)).shape == (1, 9)
    for inputs in (5, 9, True, 7.0):
        with pytest.raises(CheckpointError):
            QNetwork.from_architecture({**net.architecture(), "inputs": inputs})
    path = tmp_path / "seven.pt"
    save_checkpoint(path, {"q": net.state_dict()}, {"kind": "policy", "architecture": net.architecture()})
    assert load(str(path)).world_options == {"voice_cue": True}
