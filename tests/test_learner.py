"""The hand-written Double DQN update against torch autograd and torch.optim.Adam."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from pepper_mj_training.learner import DoubleDQNLearner, TargetMemo

from pepper_mj.policy import DQNPolicy
from pepper_mj.qnetwork import QNetwork


def _batch(seed: int, n: int = 32):
    rng = np.random.default_rng(seed)
    obs = rng.uniform(-1, 1, (n, 6)).astype(np.float32)
    next_obs = rng.uniform(-1, 1, (n, 6)).astype(np.float32)
    actions = rng.integers(0, 9, n)
    rewards = rng.normal(0, 5, n).astype(np.float32)
    terminals = (rng.random(n) < 0.3).astype(np.float32)
    return obs, actions, rewards, next_obs, terminals


def _torch_reference(online: QNetwork, target: QNetwork, optimizer, batch, gamma: float, loss_kind: str, clip: float):
    obs, actions, rewards, next_obs, terminals = (torch.from_numpy(np.asarray(a)) for a in batch)
    with torch.no_grad():
        next_actions = online(next_obs).argmax(1, keepdim=True)
        y = rewards + gamma * (1 - terminals) * target(next_obs).gather(1, next_actions).squeeze(1)
    q = online(obs).gather(1, actions.unsqueeze(1)).squeeze(1)
    loss = F.mse_loss(q, y) if loss_kind == "mse" else F.smooth_l1_loss(q, y)
    optimizer.zero_grad()
    loss.backward()
    if clip > 0:
        torch.nn.utils.clip_grad_norm_(online.parameters(), clip)
    optimizer.step()
    return loss.item()


@pytest.mark.parametrize(
    "activation, dueling, loss_kind, clip",
    [
        ("sigmoid", False, "mse", 0.0),
        ("relu", False, "mse", 0.0),
        ("leaky_relu", False, "huber", 0.0),
        ("sigmoid", True, "mse", 0.0),
        ("relu", True, "huber", 1.0),
    ],
)
def test_updates_match_torch_autograd_and_adam(activation: str, dueling: bool, loss_kind: str, clip: float) -> None:
    torch.manual_seed(0)
    ref_online = QNetwork((20, 10), activation, dueling)
    ref_target = copy.deepcopy(ref_online)
    with torch.no_grad():  # a target that differs from the online net, as after some training
        for p in ref_target.parameters():
            p.add_(0.05 * torch.randn_like(p))
    optimizer = torch.optim.Adam(ref_online.parameters(), lr=1e-2)
    online, target = copy.deepcopy(ref_online), copy.deepcopy(ref_target)
    learner = DoubleDQNLearner(online, target, learning_rate=1e-2, gamma=0.9, loss=loss_kind, max_grad_norm=clip)
    learner.target_flat[:] = np.concatenate([p.detach().numpy().ravel() for p in ref_target.parameters()])
    for step in range(5):
        batch = _batch(step)
        # start each step from torch's parameters, so the gradients compare one step's maths
        learner.flat[:] = np.concatenate([p.detach().numpy().ravel() for p in ref_online.parameters()])
        expected = _torch_reference(ref_online, ref_target, optimizer, batch, 0.9, loss_kind, clip)
        got = learner.update(*batch)
        assert got == pytest.approx(expected, rel=1e-5, abs=1e-6)
        torch_grad = np.concatenate([p.grad.numpy().ravel() for p in ref_online.parameters()])
        np.testing.assert_allclose(learner._grad, torch_grad, rtol=1e-4, atol=1e-6)
        # Adam divides by sqrt(v): where a gradient stays near 0, float rounding of that
        # gradient moves the step by a fraction of the learning rate (1e-2 here), so
        # parameters are compared to 5 % of one step
        for mine, theirs in zip(online.parameters(), ref_online.parameters(), strict=False):
            np.testing.assert_allclose(mine.detach().numpy(), theirs.detach().numpy(), atol=5e-4)


def test_double_dqn_target_on_a_hand_made_batch() -> None:
    """Online net picks the next action, target net values it; terminals take r alone."""
    online, target = QNetwork((4, 4)), QNetwork((4, 4))
    learner = DoubleDQNLearner(online, target, learning_rate=1e-3, gamma=0.9)
    # make both nets ignore their input: online prefers action 2, target values actions 0..8 as 10*a
    for flat in (learner.flat, learner.target_flat):
        flat[:] = 0.0
    online.head.bias.data[:] = torch.tensor([0, 0, 5, 0, 0, 0, 0, 0, 1], dtype=torch.float32)
    target.head.bias.data[:] = torch.arange(9, dtype=torch.float32) * 10
    rewards = np.array([1.0, -1.0, 100.0], dtype=np.float32)
    terminals = np.array([0.0, 0.0, 1.0], dtype=np.float32)
    next_obs = np.zeros((3, 6), dtype=np.float32)
    y = learner.td_targets(rewards, next_obs, terminals)
    # Double DQN: r + 0.9 * Q_target(s', argmax Q_online) = r + 0.9 * 20; plain DQN would use max Q_target = 80
    np.testing.assert_allclose(y, [1 + 0.9 * 20, -1 + 0.9 * 20, 100.0])


def test_torch_modules_share_the_learners_weights() -> None:
    online, target = QNetwork((8, 8)), QNetwork((8, 8))
    learner = DoubleDQNLearner(online, target, learning_rate=1e-2, gamma=0.9)
    before = {k: v.clone() for k, v in online.state_dict().items()}
    learner.update(*_batch(0))
    after = online.state_dict()
    assert any(not torch.equal(before[k], after[k]) for k in before), "the module sees the update"
    assert all(torch.equal(a, b) for a, b in zip(target.state_dict().values(), before.values(), strict=False))
    learner.sync_target()
    assert all(torch.equal(a, b) for a, b in zip(target.state_dict().values(), after.values(), strict=False))


def test_target_memo_fills_every_slot_at_a_sync_then_recomputes_only_overwritten_ones() -> None:
    stored = np.arange(24, dtype=np.float32).reshape(4, 6)  # the replay memory's s' column, slots 0..3
    memo = TargetMemo(stored, n_outputs=9)
    computed: list[np.ndarray] = []

    def compute(rows: np.ndarray) -> np.ndarray:
        computed.append(rows.copy())
        return np.repeat(rows.sum(axis=1, keepdims=True), 9, axis=1)  # any function of s'

    slots = np.array([2, 0, 2, 2])
    got = memo.lookup(slots, stored[slots], compute)  # before any sync nothing is remembered
    np.testing.assert_array_equal(got[:, 0], stored[slots].sum(axis=1))
    np.testing.assert_array_equal(computed[-1], stored[[2, 0]])  # slot 2, sampled three times, computed once
    memo.refill(compute)  # the target net changed: everything, in one batch
    np.testing.assert_array_equal(computed[-1], stored)
    memo.lookup(np.array([0, 3, 1]), stored[[0, 3, 1]], compute)
    assert len(computed) == 2, "remembered"
    stored[1] = -1.0  # slot 1 overwritten by a new transition
    got = memo.lookup(np.array([1, 2, 1]), stored[[1, 2, 1]], compute)
    np.testing.assert_array_equal(computed[-1], stored[[1]])
    np.testing.assert_array_equal(got[:, 0], stored[[1, 2, 1]].sum(axis=1))


def test_learning_with_the_memo_equals_learning_without_it() -> None:
    """The same updates (overwritten slots, target syncs) give the same losses and weights, to float rounding."""
    torch.manual_seed(3)
    base = QNetwork((24, 12))
    plain = DoubleDQNLearner(copy.deepcopy(base), copy.deepcopy(base), learning_rate=1e-2, gamma=0.9)
    rng = np.random.default_rng(0)
    memory = _batch(99, n=50)
    memo = DoubleDQNLearner(
        copy.deepcopy(base), copy.deepcopy(base), learning_rate=1e-2, gamma=0.9, memo_storage=memory[3]
    )
    for step in range(60):
        if step % 3 == 0:  # a new transition overwrites a slot
            slot = rng.integers(50)
            for stored, new in zip(memory, _batch(step, n=1), strict=True):
                stored[slot] = new[0]
        slots = rng.integers(0, 50, 16)
        batch = [a[slots] for a in memory]
        assert memo.update(*batch, slots=slots) == pytest.approx(plain.update(*batch), rel=1e-5, abs=1e-6)
        if step % 10 == 9:
            plain.sync_target()
            memo.sync_target()
    np.testing.assert_allclose(memo.flat, plain.flat, atol=1e-5)


@pytest.mark.parametrize("activation", ["sigmoid", "relu", "leaky_relu"])
@pytest.mark.parametrize("dueling", [False, True])
def test_the_trainers_compiled_greedy_action_equals_the_policys(activation: str, dueling: bool) -> None:
    torch.manual_seed(1)
    online = QNetwork((40, 20), activation, dueling)
    with torch.no_grad():  # spread the Q-values as after training, so ties are rare
        for p in online.parameters():
            p.mul_(4.0)
    learner = DoubleDQNLearner(online, copy.deepcopy(online), learning_rate=1e-3, gamma=0.9)
    states = np.random.default_rng(2).uniform(-1, 1, (500, 6)).astype(np.float32)
    expected = DQNPolicy(online).act_batch(states)
    np.testing.assert_array_equal([learner.greedy_action(s) for s in states], expected)
