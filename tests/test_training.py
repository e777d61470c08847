"""The trainer: replay, epsilon, checkpoints (round trip, resume, corruption, pickles), learning."""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from pepper_mj_training.config import TrainConfig
from pepper_mj_training.replay import ReplayBuffer
from pepper_mj_training.trainer import Trainer, epsilon
from tiny_runs import TINY, tiny

from pepper_mj.evaluation import evaluate
from pepper_mj.policy import load
from pepper_mj.qnetwork import FORMAT, CheckpointError, load_checkpoint, save_checkpoint
from pepper_mj.worlds import WorldSpec

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "training" / "configs"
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
    interrupted = Trainer(tiny(algorithm__episodes=30), tmp_path / "resumed")
    interrupted.run(progress=False, tensorboard=False)
    resumed = Trainer.resume(tmp_path / "resumed", episodes=TINY.algorithm.episodes)
    assert resumed.episode == 30 and resumed.learner_steps > 0
    resumed.run(progress=False, tensorboard=False)
    a, b = _weights(tmp_path / "straight" / "policy.pt"), _weights(tmp_path / "resumed" / "policy.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert (tmp_path / "straight/metrics.csv").read_text() == (tmp_path / "resumed/metrics.csv").read_text()
    assert straight.global_step == resumed.global_step and straight.learner_steps == resumed.learner_steps


def test_a_checkpoint_from_before_the_target_memo_resumes(tmp_path: Path) -> None:
    """Such a checkpoint keeps Adam's moments under "adam" and has no memo: the run goes on, recomputing."""
    run = tmp_path / "old"
    Trainer(tiny(algorithm__episodes=30), run).run(progress=False, tensorboard=False)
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
    trainer = Trainer(tiny(algorithm__episodes=400, run__checkpoint_every=0), tmp_path / "tiny")
    trainer.run(progress=False, tensorboard=False)
    result = evaluate(trainer.policy, WorldSpec("panorama"), 50, seed=5, progress=False)
    random = evaluate(load("builtin:random"), WorldSpec("panorama"), 50, seed=5, progress=False)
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
    with pytest.raises(CheckpointError, match="no such checkpoint"):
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
    assert meta["config"]["algorithm"]["seed"] == 3 and meta["episode"] == 200
    again = subprocess.run(
        [sys.executable, "-m", "pepper_mj", "train", "--config", str(CONFIGS / "paper_best.toml"), "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    assert again.returncode == 2 and "already holds a run" in again.stderr


def test_learning_rate_anneals_and_the_best_evaluation_is_kept(tmp_path: Path) -> None:
    cfg = tiny(algorithm__episodes=40, algorithm__final_learning_rate=1e-4, run__eval_every=20,
               run__eval_episodes_per_scenario=2, run__keep_best=True)
    trainer = Trainer(cfg, tmp_path / "run")
    trainer.run(progress=False, tensorboard=False)
    assert trainer.learner.learning_rate == pytest.approx(1e-4)
    assert (tmp_path / "run" / "best.pt").is_file()
    assert [e["episode"] for e in trainer.evaluations] == [20, 40]
    assert any(e.get("best") for e in trainer.evaluations)
    load(str(tmp_path / "run" / "best.pt"))
