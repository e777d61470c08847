"""The trainer: replay, epsilon, checkpoints (round trip, resume, corruption, pickles), learning."""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from pepper_mj_training.config import TrainConfig, config_from_dict, load_experiment
from pepper_mj_training.replay import ReplayBuffer
from pepper_mj_training.trainer import Trainer, epsilon

from pepper_mj.evaluation import evaluate
from pepper_mj.policy import load
from pepper_mj.qnetwork import FORMAT, CheckpointError, load_checkpoint, save_checkpoint
from pepper_mj.worlds.panorama import PanoramaEnv

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "training" / "configs"
TINY = TrainConfig(
    name="tiny",
    episodes=60,
    hidden=(32, 16),
    buffer_size=500,
    learning_starts=64,
    batch_size=32,
    target_update=20,
    epsilon_decay_steps=300.0,
    eval_every=0,
    checkpoint_every=30,
)


def test_replay_wraps_around_overwriting_the_oldest() -> None:
    buffer = ReplayBuffer(5)
    for i in range(7):
        buffer.add(np.full(6, i), i % 9, float(i), np.full(6, i + 1), i == 6)
    assert (buffer.size, buffer.position) == (5, 2)
    assert buffer.obs[:, 0].tolist() == [5, 6, 2, 3, 4]
    assert buffer.rewards.tolist() == [5, 6, 2, 3, 4]
    assert buffer.terminals.tolist() == [0, 1, 0, 0, 0]
    obs, actions, rewards, next_obs, terminals, slots = buffer.sample(1000, np.random.default_rng(0))
    assert set(rewards.tolist()) == {2, 3, 4, 5, 6}
    np.testing.assert_array_equal(buffer.rewards[slots], rewards)
    np.testing.assert_array_equal(next_obs[:, 0], obs[:, 0] + 1)


def test_epsilon_decays_exponentially_from_max_to_min() -> None:
    cfg = TrainConfig(epsilon_decay_steps=1000.0)
    assert epsilon(cfg, 0) == pytest.approx(0.9)
    assert epsilon(cfg, 1000) == pytest.approx(0.05 + 0.85 / math.e)
    assert epsilon(cfg, 2000) == pytest.approx(0.05 + 0.85 / math.e**2)
    values = [epsilon(cfg, s) for s in range(0, 20000, 500)]
    assert all(a > b for a, b in zip(values, values[1:], strict=False))
    assert epsilon(cfg, 10**6) == pytest.approx(0.05)


def test_save_load_gives_the_same_greedy_actions(tmp_path: Path) -> None:
    trainer = Trainer(TINY, tmp_path / "run")
    policy_file = trainer.run(progress=False, tensorboard=False)
    loaded = load(str(policy_file))
    states = np.random.default_rng(1).uniform(-1, 1, (2000, 6)).astype(np.float32)
    np.testing.assert_array_equal(loaded.act_batch(states), trainer.policy.act_batch(states))
    assert [loaded.act(s) for s in states[:50]] == trainer.policy.act_batch(states[:50]).tolist()


def _weights(path: Path) -> dict[str, torch.Tensor]:
    tensors, _ = load_checkpoint(path)
    return tensors["q"]


def test_resume_is_bit_identical_to_an_uninterrupted_run(tmp_path: Path) -> None:
    straight = Trainer(TINY, tmp_path / "straight")
    straight.run(progress=False, tensorboard=False)
    interrupted = Trainer(replace(TINY, episodes=30), tmp_path / "resumed")
    interrupted.run(progress=False, tensorboard=False)
    resumed = Trainer.resume(tmp_path / "resumed", episodes=TINY.episodes)
    assert resumed.episode == 30 and resumed.learner_steps > 0
    resumed.run(progress=False, tensorboard=False)
    a, b = _weights(tmp_path / "straight" / "policy.pt"), _weights(tmp_path / "resumed" / "policy.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert (tmp_path / "straight/metrics.csv").read_text() == (tmp_path / "resumed/metrics.csv").read_text()
    assert straight.global_step == resumed.global_step and straight.learner_steps == resumed.learner_steps


def test_a_checkpoint_from_before_the_target_memo_resumes(tmp_path: Path) -> None:
    """Such a checkpoint keeps Adam's moments under "adam" and has no memo: the run goes on, recomputing."""
    run = tmp_path / "old"
    Trainer(replace(TINY, episodes=30), run).run(progress=False, tensorboard=False)
    tensors, meta = load_checkpoint(run / "checkpoint.pt")
    learner = tensors.pop("learner")
    tensors["adam"] = {k: learner[k] for k in ("adam_m", "adam_v")}
    save_checkpoint(run / "checkpoint.pt", tensors, meta)
    resumed = Trainer.resume(run, episodes=40)
    np.testing.assert_array_equal(resumed.learner.adam_m, learner["adam_m"].numpy())
    assert np.isnan(resumed.learner.memo.keys).all()
    resumed.run(progress=False, tensorboard=False)
    assert resumed.episode == 40


def test_a_tiny_task_is_learned(tmp_path: Path) -> None:
    """Smoke test: a few hundred episodes learn 'nobody, no sound: wait' (random: 1 in 9 per step),
    with Q(s, WAIT) well above every other action's value."""
    trainer = Trainer(replace(TINY, episodes=400, checkpoint_every=0), tmp_path / "tiny")
    trainer.run(progress=False, tensorboard=False)
    result = evaluate(trainer.policy, PanoramaEnv, "panorama", 50, seed=5, progress=False)
    random = evaluate(load("builtin:random"), PanoramaEnv, "panorama", 50, seed=5, progress=False)
    assert result.scenarios[5].success_rate == 1.0 > random.scenarios[5].success_rate
    nothing = np.array([[-1, -1, -1, -1, -2, 1]], dtype=np.float32)
    q = trainer.policy.q_values(nothing)[0]
    assert q[0] > q[1:].max() + 10.0


def _checkpoint(tmp_path: Path) -> Path:
    path = tmp_path / "ck.pt"
    save_checkpoint(path, {"q": {"w": torch.arange(6.0)}}, {"architecture": {"hidden": [1, 1]}})
    return path


def test_truncated_or_empty_checkpoints_are_refused(tmp_path: Path) -> None:
    path = _checkpoint(tmp_path)
    data = path.read_bytes()
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated"):
        load_checkpoint(truncated)
    empty = tmp_path / "empty.pt"
    empty.write_bytes(b"")
    with pytest.raises(CheckpointError, match="empty"):
        load_checkpoint(empty)
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "missing.pt")


def test_edited_checkpoints_fail_the_integrity_check(tmp_path: Path) -> None:
    path = _checkpoint(tmp_path)
    payload = torch.load(path, weights_only=True)
    payload["tensors"]["q"]["w"][0] = 42.0  # someone edits a weight and saves again
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="integrity"):
        load_checkpoint(path)


def test_a_failed_save_leaves_the_previous_checkpoint_intact(tmp_path: Path, monkeypatch) -> None:
    path = _checkpoint(tmp_path)
    before = path.read_bytes()

    def crash(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(path, {"q": {"w": torch.zeros(6)}}, {})
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ck.pt"], "no temporary file left behind"
    assert torch.equal(load_checkpoint(path)[0]["q"]["w"], torch.arange(6.0))


class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_a_pickle_payload_is_never_executed(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    evil = tmp_path / "evil.pt"
    buffer = io.BytesIO()
    torch.save({"format": FORMAT, "meta": "{}", "tensors": {"q": _Payload(marker)}, "digest": ""}, buffer)
    evil.write_bytes(buffer.getvalue())
    with pytest.raises(CheckpointError, match="refused"):
        load_checkpoint(evil)
    assert not marker.exists()
    proc = subprocess.run(
        [sys.executable, "-m", "pepper_mj", "evaluate", "--policy", str(evil), "--no-progress"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2 and "refused" in proc.stderr and "Traceback" not in proc.stderr
    assert not marker.exists()


def test_cli_train_writes_a_checkpoint_that_policy_load_accepts(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "pepper_mj", "train", "--config", str(CONFIGS / "paper_best.toml"),
         "--episodes", "200", "--seed", "3", "--out", str(out), "--no-progress"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    for name in ("checkpoint.pt", "policy.pt", "metrics.csv", "curves.png", "config.toml"):
        assert (out / name).is_file(), name
    assert list(out.glob("events.out.tfevents.*")), "TensorBoard events"
    policy = load(str(out / "policy.pt"))
    assert policy.act(np.zeros(6, dtype=np.float32)) in range(9)
    _, meta = load_checkpoint(out / "checkpoint.pt")
    assert meta["config"]["seed"] == 3 and meta["episode"] == 200
    again = subprocess.run(
        [sys.executable, "-m", "pepper_mj", "train", "--config", str(CONFIGS / "paper_best.toml"), "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    assert again.returncode == 2 and "already holds a run" in again.stderr


def test_configs_load_and_name_bad_keys(tmp_path: Path) -> None:
    assert len(load_experiment(CONFIGS / "paper_grid.toml")) == 18
    best = load_experiment(CONFIGS / "paper_best.toml")[0]
    assert (best.hidden, best.activation, best.episodes) == ((200, 100), "sigmoid", 10000)
    assert (best.learning_rate, best.gamma, best.buffer_size, best.batch_size, best.target_update) == (
        1e-3, 0.9, 3000, 128, 100)
    assert {c.activation for c in load_experiment(CONFIGS / "paper_table11_activations.toml")} == {
        "relu", "leaky_relu", "sigmoid"}
    with pytest.raises(ValueError, match="unknown key 'hiden'"):
        config_from_dict({"hiden": [1, 2]})
    with pytest.raises(ValueError, match="gamma"):
        config_from_dict({"gamma": "high"})
    bad = tmp_path / "bad.toml"
    bad.write_text("learning_rate = nan\n")
    with pytest.raises(ValueError, match="learning_rate must be finite"):
        load_experiment(bad)


def test_the_range_edge_options_reach_the_interaction_edge_in_training_only() -> None:
    """Paper-faithful configs keep the sampler's 0.15 m margins; the options draw up to the d = 0.5 edge."""
    from pepper_mj.scenarios import DEFAULT_SAMPLER, sample_scene
    from pepper_mj.task import Outcome

    assert TrainConfig().world_config().sampler == DEFAULT_SAMPLER
    edge = TrainConfig(near_range_max_m=1.48, far_range_min_m=1.52, min_height_m=1.0).world_config().sampler
    rng = np.random.default_rng(0)
    ranges = {True: [], False: []}
    for _ in range(3000):
        scene = sample_scene(4, rng, edge)
        person = scene.people[0]
        ranges[scene.expected is Outcome.INTERACTED].append(person.sonar_range_m)
    assert 1.45 < max(ranges[True]) <= 1.48 and 1.52 <= min(ranges[False]) < 1.55
    for bad in ({"near_range_max_m": 1.5}, {"far_range_min_m": 1.4}, {"near_range_max_m": 0.5}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            TrainConfig(**bad)


def test_a_reset_margin_and_keep_waiting_reach_the_training_world_only() -> None:
    """``keep_waiting_probability`` reaches the training panorama; ``reset_sound_threshold_deg`` the
    training task only: a RESET 10 deg off the sound is
    Eq. 4's return for the paper's judge and wrong for a run that asks for a 7.5 deg margin."""
    from pepper_mj.actions import Action
    from pepper_mj.observation import Observation
    from pepper_mj.task import DEFAULT_TASK, Outcome, Percept, Pose, judge

    assert TrainConfig().world_config().task.reset_sound_threshold_deg == 15.0
    assert TrainConfig(keep_waiting_probability=0.2).world_config().keep_waiting_probability == 0.2
    task = TrainConfig(reset_sound_threshold_deg=7.5).world_config().task
    for bearing, margin_outcome in ((10.0, Outcome.WRONG_RESET), (-7.0, Outcome.RETURNED)):
        at = Percept(Observation(theta=bearing / 180.0), Pose(0.0, 0.0, 65.0))
        assert judge(at, Action.RESET, at, task).outcome is margin_outcome
        assert judge(at, Action.RESET, at, DEFAULT_TASK).outcome is Outcome.RETURNED
    for bad in (0.0, -5.0, 20.0):
        with pytest.raises(ValueError, match="reset_sound_threshold_deg"):
            TrainConfig(reset_sound_threshold_deg=bad)
    with pytest.raises(ValueError, match="keep_waiting_probability"):
        TrainConfig(keep_waiting_probability=1.5)


def test_sweep_runs_each_distinct_run_once_and_resumes(tmp_path: Path) -> None:
    base = ("episodes = 20\nhidden = [16, 8]\nbuffer_size = 200\nlearning_starts = 64\nbatch_size = 32\n"
            "eval_every = 0\ncheckpoint_every = 0\n")
    (tmp_path / "one.toml").write_text('name = "one"\nactivation = "relu"\n' + base)
    (tmp_path / "grid.toml").write_text('name = "grid"\n' + base + '[grid]\nactivation = ["relu", "sigmoid"]\n')
    out = tmp_path / "sweep"
    command = [sys.executable, "-m", "pepper_mj", "sweep", "--config", str(tmp_path / "one.toml"),
               str(tmp_path / "grid.toml"), "--seeds", "0", "--workers", "1", "--out", str(out),
               "--episodes-per-scenario", "4"]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    import json

    rows = json.loads((out / "summary.json").read_text())["runs"]
    assert sorted((r["name"], r["activation"]) for r in rows) == [("grid_sigmoid", "sigmoid"), ("one", "relu")]
    assert all(r["evaluation"]["episodes_per_scenario"] == 4 for r in rows)
    again = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "(2 already done)" in again.stdout


def test_learning_rate_anneals_and_the_best_evaluation_is_kept(tmp_path: Path) -> None:
    cfg = replace(TINY, episodes=40, final_learning_rate=1e-4, eval_every=20, eval_episodes_per_scenario=2,
                  keep_best=True)
    trainer = Trainer(cfg, tmp_path / "run")
    trainer.run(progress=False, tensorboard=False)
    assert trainer.learner.learning_rate == pytest.approx(1e-4)
    assert (tmp_path / "run" / "best.pt").is_file()
    assert [e["episode"] for e in trainer.evaluations] == [20, 40]
    assert any(e.get("best") for e in trainer.evaluations)
    load(str(tmp_path / "run" / "best.pt"))


def test_the_range_input_flags_d_within_the_interaction_range_in_every_forward_pass(tmp_path: Path) -> None:
    """Eq. 7's step at d = 0.5 as the network reads it: +1 at d <= 0.5, -1 beyond; the torch module,
    the numpy policy and a reloaded checkpoint give the same Q-values, and the trainer stores it."""
    from pepper_mj.policy import DQNPolicy
    from pepper_mj.qnetwork import QNetwork

    net = QNetwork((16, 8), inputs=7, range_input=0.5)
    states = np.zeros((3, 7), dtype=np.float32)
    states[:, 5] = (0.5, np.nextafter(np.float32(0.5), np.float32(1)), 0.2)
    np.testing.assert_array_equal(net.network_input(states)[:, 7], [1.0, -1.0, 1.0])
    assert net.network_input(states).shape == (3, 8) and net.features == 8
    with torch.no_grad():
        expected = net(torch.from_numpy(states)).numpy()
    np.testing.assert_allclose(DQNPolicy(net).q_values(states), expected, rtol=1e-5, atol=1e-5)
    assert net.architecture()["range_input"] == 0.5
    assert "range_input" not in QNetwork((16, 8), inputs=7).architecture(), "older checkpoints stay as they were"

    trainer = Trainer(replace(TINY, voice_cue=True, range_input=True, episodes=30), tmp_path / "run")
    policy = load(str(trainer.run(progress=False, tensorboard=False)))
    assert trainer.replay.obs.shape[1] == 8 and set(np.unique(trainer.replay.obs[: trainer.replay.size, 7])) <= {-1, 1}
    flags = trainer.replay.obs[: trainer.replay.size]
    np.testing.assert_array_equal(flags[:, 7], np.where(flags[:, 5] <= 0.5, 1.0, -1.0))
    grid = np.random.default_rng(2).uniform(-1, 1, (500, 7)).astype(np.float32)
    np.testing.assert_array_equal(policy.act_batch(grid), trainer.policy.act_batch(grid))


def test_the_centred_input_flags_a_face_within_eq7s_circle(tmp_path: Path) -> None:
    """Eq. 7's other step: +1 where l_f = hypot(fx, fy) < 0.25, -1 at or beyond it and for no face;
    torch and the numpy policy agree, and the trainer stores the flag after the range flag."""
    from pepper_mj.policy import DQNPolicy
    from pepper_mj.qnetwork import QNetwork

    net = QNetwork((16, 8), inputs=7, range_input=0.5, centred_input=0.25)
    states = np.zeros((4, 7), dtype=np.float32)
    states[:, :2] = [(0.15, -0.19), (0.15, -0.2), (0.0, 0.0), (-1.0, -1.0)]  # l_f 0.242, 0.25, 0, no face
    states[:, 5] = 0.3
    np.testing.assert_array_equal(net.network_input(states)[:, 7:], [[1, 1], [1, -1], [1, 1], [1, -1]])
    with torch.no_grad():
        expected = net(torch.from_numpy(states)).numpy()
    np.testing.assert_allclose(DQNPolicy(net).q_values(states), expected, rtol=1e-5, atol=1e-5)
    assert net.architecture()["centred_input"] == 0.25 and "centred_input" not in QNetwork().architecture()
    trainer = Trainer(replace(TINY, voice_cue=True, range_input=True, centred_input=True, episodes=20), tmp_path)
    trainer.run(progress=False, tensorboard=False)
    rows = trainer.replay.obs[: trainer.replay.size]
    np.testing.assert_array_equal(rows[:, 8], np.where(np.hypot(rows[:, 0], rows[:, 1]) < 0.25, 1.0, -1.0))
    assert load(str(tmp_path / "policy.pt")).nets[0].centred_input == 0.25


def test_the_last_action_input_is_a_one_hot_the_policy_and_the_trainer_keep(tmp_path: Path) -> None:
    """One step of memory: the network reads its previous action as a one-hot (none at an episode's
    start). Torch, the numpy policy and a reloaded checkpoint agree; the policy asks one state at a
    time and forgets at reset; the trainer's replay holds the action that led to each state."""
    from pepper_mj.actions import N_ACTIONS, NO_ACTION, Action
    from pepper_mj.policy import DQNPolicy
    from pepper_mj.qnetwork import QNetwork

    net = QNetwork((16, 8), inputs=7, range_input=0.5, last_action=True)
    states = np.random.default_rng(1).uniform(-1, 1, (4, 7)).astype(np.float32)
    last = np.array([NO_ACTION, 0, 1, 8])
    features = net.network_input(states, last)
    assert features.shape == (4, 7 + 1 + N_ACTIONS) == (4, net.features)
    np.testing.assert_array_equal(features[:, 8:].sum(axis=1), [0, 1, 1, 1])
    assert features[2, 8 + Action.BODY_LEFT] == 1.0 and features[3, 8 + Action.INTERACT] == 1.0
    with torch.no_grad():
        expected = net(torch.from_numpy(states), torch.from_numpy(last)).numpy()
    policy = DQNPolicy(net)
    np.testing.assert_allclose(policy.q_values(states, last), expected, rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="last action"):
        net.network_input(states)
    assert net.architecture()["last_action"] is True and "last_action" not in QNetwork().architecture()

    assert not policy.batched
    first = policy.act(states[0])
    assert first == int(np.argmax(policy.q_values(states[:1], [NO_ACTION])))
    second_q = policy.q_values(states[1:2], [first])
    assert policy.act(states[1]) == int(np.argmax(second_q))
    policy.reset()
    assert policy.act(states[0]) == first, "reset forgets the last action"
    with pytest.raises(TypeError, match="one state at a time"):
        policy.act_batch(states)

    trainer = Trainer(replace(TINY, voice_cue=True, last_action_input=True, episodes=30), tmp_path / "run")
    reloaded = load(str(trainer.run(progress=False, tensorboard=False)))
    rows = trainer.replay.size
    obs, actions, next_obs = (trainer.replay.obs[:rows], trainer.replay.actions[:rows], trainer.replay.next_obs[:rows])
    np.testing.assert_array_equal(next_obs[:, 7:].argmax(axis=1), actions)  # s' holds the action that led to it
    assert np.all(next_obs[:, 7:].sum(axis=1) == 1) and np.any(obs[:, 7:].sum(axis=1) == 0), "episode starts: none"
    assert reloaded.memory and not reloaded.batched
    for policy_ in (reloaded, trainer.policy):
        policy_.reset()
    assert [reloaded.act(s) for s in states] == [trainer.policy.act(s) for s in states]


def test_with_last_move_a_wait_keeps_the_memory_so_a_still_world_keeps_waiting(tmp_path: Path) -> None:
    """A network built to WAIT unless its last action was WAIT, then to turn the head: remembering
    the WAIT itself it alternates WAIT and HEAD_RIGHT in a still world (what greet_13-14 did over
    qi); with ``last_move`` the WAIT leaves the memory as it was and it waits at every step. The
    trainer's replay remembers alike, and the architecture says so."""
    from pepper_mj.actions import NO_ACTION, Action
    from pepper_mj.policy import DQNPolicy
    from pepper_mj.qnetwork import QNetwork

    def waits_unless_it_waited(last_move: bool) -> QNetwork:
        net = QNetwork((4, 4), inputs=7, last_action=True, last_move=last_move)
        with torch.no_grad():
            for p in net.parameters():
                p.zero_()
            net.body[0].weight[0, 7 + Action.WAIT] = 20.0  # hidden 1: 1 after a WAIT, 0.5 otherwise
            net.body[2].weight[0, 0], net.body[2].bias[0] = 20.0, -15.0  # hidden 2: ~1 after a WAIT, ~0 otherwise
            net.head.weight[Action.WAIT, 0], net.head.bias[Action.WAIT] = -10.0, 10.0
            net.head.weight[Action.HEAD_RIGHT, 0] = 10.0
        return net

    still = np.zeros(7, dtype=np.float32)
    plain, moves = DQNPolicy(waits_unless_it_waited(False)), DQNPolicy(waits_unless_it_waited(True))
    assert [plain.act(still) for _ in range(4)] == [Action.WAIT, Action.HEAD_RIGHT] * 2
    assert [moves.act(still) for _ in range(4)] == [Action.WAIT] * 4
    net = moves.nets[0]
    assert net.remember(Action.HEAD_RIGHT, Action.WAIT) == Action.HEAD_RIGHT
    assert net.remember(Action.HEAD_RIGHT, Action.BODY_LEFT) == Action.BODY_LEFT
    assert net.remember(NO_ACTION, Action.WAIT) == NO_ACTION and plain.nets[0].remember(3, Action.WAIT) == Action.WAIT
    assert net.architecture()["last_move"] is True and "last_move" not in plain.nets[0].architecture()
    with pytest.raises(ValueError, match="last_move"):
        QNetwork(inputs=7, last_move=True)
    with pytest.raises(ValueError, match="last_move_input"):
        TrainConfig(last_move_input=True)

    trainer = Trainer(replace(TINY, voice_cue=True, last_action_input=True, last_move_input=True, episodes=30),
                      tmp_path / "run")
    reloaded = load(str(trainer.run(progress=False, tensorboard=False)))
    rows = trainer.replay.size
    obs, actions, next_obs = (trainer.replay.obs[:rows], trainer.replay.actions[:rows], trainer.replay.next_obs[:rows])
    waited = actions == Action.WAIT
    assert waited.any() and (~waited).any()
    np.testing.assert_array_equal(next_obs[~waited, 7:].argmax(axis=1), actions[~waited])
    np.testing.assert_array_equal(next_obs[waited, 7:], obs[waited, 7:])  # a WAIT: what was there before
    assert reloaded.nets[0].last_move and reloaded.memory


@pytest.mark.parametrize("bad", [{"last_move": 1}, {"last_move": True, "last_action": False}])
def test_a_malformed_last_move_in_a_checkpoint_is_refused(tmp_path: Path, bad: dict) -> None:
    from pepper_mj.qnetwork import QNetwork

    net = QNetwork((4, 4), inputs=7, last_action=True, last_move=True)
    path = tmp_path / "policy.pt"
    save_checkpoint(path, {"q": net.state_dict()}, {"kind": "policy", "architecture": {**net.architecture(), **bad}})
    with pytest.raises(CheckpointError, match="last_move"):
        load(str(path))


@pytest.mark.parametrize("key", ["range_input", "centred_input"])
@pytest.mark.parametrize("bad", [True, 0.0, 1.0, 1.5, "0.5"])
def test_a_malformed_threshold_input_in_a_checkpoint_is_refused(tmp_path: Path, bad: object, key: str) -> None:
    from pepper_mj.qnetwork import QNetwork

    net = QNetwork((4, 4), inputs=7, range_input=0.5, centred_input=0.25)
    path = tmp_path / "policy.pt"
    save_checkpoint(path, {"q": net.state_dict()}, {"kind": "policy", "architecture": {**net.architecture(),
                                                                                      key: bad}})
    with pytest.raises(CheckpointError, match=key):
        load(str(path))


@pytest.mark.parametrize("bad", [1, "yes", None])
def test_a_malformed_last_action_in_a_checkpoint_is_refused(tmp_path: Path, bad: object) -> None:
    from pepper_mj.qnetwork import QNetwork

    net = QNetwork((4, 4), inputs=7, last_action=True)
    path = tmp_path / "policy.pt"
    save_checkpoint(path, {"q": net.state_dict()}, {"kind": "policy", "architecture": {**net.architecture(),
                                                                                      "last_action": bad}})
    with pytest.raises(CheckpointError, match="last_action"):
        load(str(path))
