"""Inputs a Q-network computes for itself (the range, centred and body-centred flags, its last action or move),
in torch, in the numpy policy, in the trainer's replay and in checkpoints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from pepper_mj_training.trainer import Trainer
from tiny_runs import tiny

from pepper_mj.policy import load
from pepper_mj.qnetwork import CheckpointError, NetworkConfig, save_checkpoint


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

    trainer = Trainer(tiny(world__task__voice_cue=True, network__range_input=True, algorithm__episodes=30),
                      tmp_path / "run")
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
    trainer = Trainer(tiny(world__task__voice_cue=True, network__range_input=True, network__centred_input=True,
                           algorithm__episodes=20), tmp_path)
    trainer.run(progress=False, tensorboard=False)
    rows = trainer.replay.obs[: trainer.replay.size]
    np.testing.assert_array_equal(rows[:, 8], np.where(np.hypot(rows[:, 0], rows[:, 1]) < 0.25, 1.0, -1.0))
    assert load(str(tmp_path / "policy.pt")).nets[0].centred_input == 0.25


def test_the_body_centred_input_flags_a_body_across_the_middle_with_no_face(tmp_path: Path) -> None:
    """The watching step of a world whose camera resolves faces only so far (``task.body_watched``):
    +1 where no face is seen and |bx| < 0.25, -1 at or beyond it, with a face in view and for no body;
    torch and the numpy policy agree, and the trainer stores it after the range and centred flags."""
    from pepper_mj.policy import DQNPolicy
    from pepper_mj.qnetwork import QNetwork

    net = QNetwork((16, 8), inputs=8, range_input=0.5, centred_input=0.25, body_centred_input=0.25)
    states = np.zeros((5, 8), dtype=np.float32)
    states[:, :4] = [(-1, -1, 0.24, 0.3), (-1, -1, -0.25, 0.0), (-1, -1, -0.1, -0.4), (0.0, 0.1, 0.0, 0.2),
                     (-1, -1, -1, -1)]  # body 0.24 off, 0.25 off, 0.1 off; a face in view; nobody
    states[:, 5] = 0.7
    np.testing.assert_array_equal(net.network_input(states)[:, 10], [1, -1, 1, -1, -1])
    assert net.features == 11
    with torch.no_grad():
        expected = net(torch.from_numpy(states)).numpy()
    np.testing.assert_allclose(DQNPolicy(net).q_values(states), expected, rtol=1e-5, atol=1e-5)
    assert net.architecture()["body_centred_input"] == 0.25 and "body_centred_input" not in QNetwork().architecture()
    trainer = Trainer(tiny(world__task__voice_cue=True, world__task__motion_cue=True, network__range_input=True,
                           network__centred_input=True, network__body_centred_input=True, algorithm__episodes=20),
                      tmp_path)
    trainer.run(progress=False, tensorboard=False)
    rows = trainer.replay.obs[: trainer.replay.size]
    no_face = (rows[:, 0] == -1) & (rows[:, 1] == -1)
    np.testing.assert_array_equal(rows[:, 10], np.where(no_face & (np.abs(rows[:, 2]) < 0.25), 1.0, -1.0))
    assert load(str(tmp_path / "policy.pt")).nets[0].body_centred_input == 0.25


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

    assert policy.memory
    first = policy.act(states[0])
    assert first == int(np.argmax(policy.q_values(states[:1], [NO_ACTION])))
    second_q = policy.q_values(states[1:2], [first])
    assert policy.act(states[1]) == int(np.argmax(second_q))
    policy.reset()
    assert policy.act(states[0]) == first, "reset forgets the last action"
    with pytest.raises(TypeError, match="one state at a time"):
        policy.act_batch(states)

    trainer = Trainer(tiny(world__task__voice_cue=True, network__last_action=True, algorithm__episodes=30),
                      tmp_path / "run")
    reloaded = load(str(trainer.run(progress=False, tensorboard=False)))
    rows = trainer.replay.size
    obs, actions, next_obs = (trainer.replay.obs[:rows], trainer.replay.actions[:rows], trainer.replay.next_obs[:rows])
    np.testing.assert_array_equal(next_obs[:, 7:].argmax(axis=1), actions)  # s' holds the action that led to it
    assert np.all(next_obs[:, 7:].sum(axis=1) == 1) and np.any(obs[:, 7:].sum(axis=1) == 0), "episode starts: none"
    assert reloaded.memory
    for policy_ in (reloaded, trainer.policy):
        policy_.reset()
    assert [reloaded.act(s) for s in states] == [trainer.policy.act(s) for s in states]


def test_with_last_move_a_wait_keeps_the_memory_so_a_still_world_keeps_waiting(tmp_path: Path) -> None:
    """A network built to WAIT unless its last action was WAIT, then to turn the head: remembering
    the WAIT itself it alternates WAIT and HEAD_RIGHT in a still world (what a candidate did over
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
    with pytest.raises(ValueError, match="NetworkConfig.last_move: says what the last-action input remembers"):
        NetworkConfig(last_move=True)

    trainer = Trainer(tiny(world__task__voice_cue=True, network__last_action=True, network__last_move=True,
                           algorithm__episodes=30), tmp_path / "run")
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


@pytest.mark.parametrize("key", ["range_input", "centred_input", "body_centred_input"])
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
