"""The Double DQN update, written out on numpy arrays.

Why not ``loss.backward()`` and ``torch.optim.Adam``: for a 6-200-100-9 MLP
and a batch of 128 the arithmetic is small (3 forward passes and one backward
pass), and autograd's bookkeeping plus the optimizer's Python cost about as
much again; the same update on flat numpy arrays is twice as fast
(``benchmarks/train_speed.py`` prints both, docs/benchmarks.md explains). The maths is checked against
torch autograd and ``torch.optim.Adam`` in ``tests/test_learner.py`` (same
loss and gradients to 1e-4, parameters to 5 % of one Adam step).

Parameters live in one flat float32 vector per network; the torch
:class:`~pepper_mj.qnetwork.QNetwork` modules are rebound to views of it, so
``state_dict()`` and checkpoints always hold the learner's current weights.
"""

from __future__ import annotations

import numpy as np
import torch

from pepper_mj import mlp
from pepper_mj.actions import N_ACTIONS
from pepper_mj.observation import FIELDS
from pepper_mj.qnetwork import QNetwork, numpy_params


def bind_flat(net: QNetwork) -> np.ndarray:
    """Move the network's parameters into one flat float32 vector and return it (shared memory)."""
    params = list(net.parameters())
    flat = np.concatenate([p.detach().numpy().ravel() for p in params]).astype(np.float32)
    offset = 0
    for p in params:
        n = p.numel()
        p.data = torch.from_numpy(flat[offset : offset + n].reshape(tuple(p.shape)))
        offset += n
    return flat


def _activation_grad(dh: np.ndarray, h: np.ndarray, activation: str) -> np.ndarray:
    """dL/dz from dL/dh through the activation, written in its output h (z > 0 exactly where h > 0)."""
    if activation == "sigmoid":
        out = 1.0 - h
        out *= h
        out *= dh
        return out
    if activation == "relu":
        return dh * (h > 0)
    return dh * np.where(h > 0, 1.0, mlp.LEAKY_SLOPE).astype(np.float32)


class DoubleDQNLearner:
    """Online and target networks, Adam state, and the update of Algorithm 1."""

    BETAS = (0.9, 0.999)
    EPS = 1e-8

    def __init__(
        self,
        online: QNetwork,
        target: QNetwork,
        learning_rate: float,
        gamma: float,
        loss: str = "mse",
        max_grad_norm: float = 0.0,
        memo_slots: int = 0,
    ) -> None:
        """``memo_slots`` > 0: remember the target net's values per replay slot (:class:`TargetMemo`)."""
        self.online, self.target = online, target
        self.flat = bind_flat(online)
        self.target_flat = bind_flat(target)
        self.target_flat[:] = self.flat
        self.params = numpy_params(online)
        self.target_params = numpy_params(target)
        self.activation, self.dueling = online.activation, online.dueling
        self.learning_rate, self.gamma = learning_rate, gamma
        self.loss, self.max_grad_norm = loss, max_grad_norm
        self.adam_m = np.zeros_like(self.flat)
        self.adam_v = np.zeros_like(self.flat)
        self.adam_step = 0
        self._grad = np.zeros_like(self.flat)
        self._tmp = np.zeros_like(self.flat)
        self._grad_views = _views_like(self._grad, self.params)
        self.memo = TargetMemo(memo_slots, N_ACTIONS) if memo_slots else None

    def sync_target(self) -> None:
        self.target_flat[:] = self.flat
        if self.memo is not None:
            self.memo.forget()

    def target_values(self, next_obs: np.ndarray) -> np.ndarray:
        return mlp.forward(self.target_params, self.activation, self.dueling, next_obs)

    def td_targets(self, rewards: np.ndarray, next_obs: np.ndarray, terminals: np.ndarray) -> np.ndarray:
        """Double DQN: y = r + gamma * Q_target(s', argmax_a Q_online(s', a)); y = r at a terminal s'."""
        online_next = mlp.forward(self.params, self.activation, self.dueling, next_obs)
        return self._targets(online_next, rewards, self.target_values(next_obs), terminals)

    def _targets(self, online_next: np.ndarray, rewards, next_values: np.ndarray, terminals) -> np.ndarray:
        rows = np.arange(len(rewards))
        return rewards + self.gamma * (1.0 - terminals) * next_values[rows, online_next.argmax(axis=1)]

    def update(self, obs, actions, rewards, next_obs, terminals, slots: np.ndarray | None = None) -> float:
        """One gradient step on a minibatch; returns the loss before the step.

        The online net runs once over s and s' stacked (one matrix product per layer
        instead of two); the gradient flows from the s rows only. ``slots``: the
        transitions' replay slots, for the memo of target values.
        """
        n = len(actions)
        cache: list = []
        q_both = mlp.forward(self.params, self.activation, self.dueling, np.concatenate((obs, next_obs)), cache)
        if self.memo is not None and slots is not None:
            next_values = self.memo.lookup(slots, next_obs, self.target_values)
        else:
            next_values = self.target_values(next_obs)
        y = self._targets(q_both[n:], rewards, next_values, terminals)
        rows = np.arange(n)
        error = q_both[rows, actions] - y
        if self.loss == "mse":
            loss = float(np.mean(error * error))
            d_taken = (2.0 / n) * error
        else:  # huber (smooth L1, beta 1), as torch.nn.functional.smooth_l1_loss
            absolute = np.abs(error)
            loss = float(np.mean(np.where(absolute < 1.0, 0.5 * error * error, absolute - 0.5)))
            d_taken = np.clip(error, -1.0, 1.0) / n
        d_q = np.zeros((n, q_both.shape[1]), dtype=np.float32)
        d_q[rows, actions] = d_taken
        self._backward(d_q, [c[:n] for c in cache])
        self._adam_step()
        return loss

    def _backward(self, d_q: np.ndarray, cache: list) -> None:
        x, h1, h2 = cache
        w1, b1, w2, b2, w3, b3 = self.params
        gw1, gb1, gw2, gb2, gw3, gb3 = self._grad_views
        if self.dueling:  # q = V + A - mean(A)
            d_out = np.empty((len(d_q), d_q.shape[1] + 1), dtype=np.float32)
            d_out[:, 0] = d_q.sum(axis=1)
            d_out[:, 1:] = d_q - d_q.mean(axis=1, keepdims=True)
        else:
            d_out = d_q
        np.matmul(d_out.T, h2, out=gw3)
        gb3[:] = d_out.sum(axis=0)
        d_z2 = _activation_grad(d_out @ w3, h2, self.activation)
        np.matmul(d_z2.T, h1, out=gw2)
        gb2[:] = d_z2.sum(axis=0)
        d_z1 = _activation_grad(d_z2 @ w2, h1, self.activation)
        np.matmul(d_z1.T, x, out=gw1)
        gb1[:] = d_z1.sum(axis=0)

    def _adam_step(self) -> None:
        """torch.optim.Adam's update (no weight decay, no amsgrad), on the flat vector."""
        g = self._grad
        if self.max_grad_norm > 0:
            norm = float(np.sqrt(np.dot(g, g)))
            if norm > self.max_grad_norm:
                g *= self.max_grad_norm / (norm + 1e-6)
        beta1, beta2 = self.BETAS
        self.adam_step += 1
        tmp = self._tmp
        self.adam_m *= beta1
        np.multiply(g, 1.0 - beta1, out=tmp)
        self.adam_m += tmp
        self.adam_v *= beta2
        np.multiply(g, g, out=tmp)
        tmp *= 1.0 - beta2
        self.adam_v += tmp
        step_size = self.learning_rate / (1.0 - beta1**self.adam_step)
        np.sqrt(self.adam_v, out=tmp)
        tmp *= 1.0 / np.sqrt(1.0 - beta2**self.adam_step)
        tmp += self.EPS
        np.divide(self.adam_m, tmp, out=tmp)
        tmp *= step_size
        self.flat -= tmp

    def state(self) -> dict[str, np.ndarray]:
        """Adam's moments and the memo: what a resumed run needs to continue bit-identically."""
        state = {"adam_m": self.adam_m, "adam_v": self.adam_v}
        if self.memo is not None:
            state.update(memo_keys=self.memo.keys, memo_values=self.memo.values)
        return state

    def restore(self, state: dict[str, np.ndarray], adam_step: int) -> None:
        self.adam_m[:] = state["adam_m"]
        self.adam_v[:] = state["adam_v"]
        self.adam_step = adam_step
        if self.memo is not None and "memo_keys" in state:  # absent in checkpoints older than the memo
            self.memo.keys[...] = state["memo_keys"]
            self.memo.values[...] = state["memo_values"]


class TargetMemo:
    """Q_target(s', .) per replay slot, valid until the target net next changes.

    The target net changes only at a sync, so between syncs its values on a
    stored s' are fixed. With the paper's settings 100 updates sample 12 800
    rows from 3 000 slots: remembering each slot's values, computed the first
    time the slot is sampled after a sync or after it was overwritten, does
    less than a quarter of the target net's work and gives the same numbers up
    to the float rounding of a matrix product. An entry is valid while the s'
    it was computed for is still what the slot holds.
    """

    def __init__(self, slots: int, n_outputs: int) -> None:
        self.keys = np.full((slots, len(FIELDS)), np.nan, dtype=np.float32)  # NaN equals nothing
        self.values = np.zeros((slots, n_outputs), dtype=np.float32)

    def forget(self) -> None:
        self.keys.fill(np.nan)

    def lookup(self, slots: np.ndarray, next_obs: np.ndarray, compute) -> np.ndarray:
        """The values of ``next_obs`` (stored in ``slots``), computing the ones not remembered."""
        stale = (self.keys[slots] != next_obs).any(axis=1)
        if stale.any():
            new_slots, first = np.unique(slots[stale], return_index=True)
            rows = next_obs[stale][first]
            self.values[new_slots] = compute(rows)
            self.keys[new_slots] = rows
        return self.values[slots]


def _views_like(flat: np.ndarray, like: list[np.ndarray]) -> list[np.ndarray]:
    views, offset = [], 0
    for p in like:
        views.append(flat[offset : offset + p.size].reshape(p.shape))
        offset += p.size
    return views
