"""The Double DQN update, written out on numpy arrays.

Why not ``loss.backward()`` and ``torch.optim.Adam``: for a 6-200-100-9 MLP
and a batch of 128 the arithmetic is small (3 forward passes and one backward
pass), and autograd's bookkeeping plus the optimizer's Python cost about as
much again; the same update on flat numpy arrays, with BLAS for the matrix
products and compiled loops (``training/kernels.py``) for the element-wise
rest, is three times as fast (``benchmarks/train_speed.py`` prints both,
docs/benchmarks.md explains). The maths is checked against
torch autograd and ``torch.optim.Adam`` in ``tests/test_learner.py`` (same
loss and gradients to 1e-4, parameters to 5 % of one Adam step).

Parameters live in one flat float32 vector per network; the torch
:class:`~pepper_mj.qnetwork.QNetwork` modules are rebound to views of it, so
``state_dict()`` and checkpoints always hold the learner's current weights.
"""

from __future__ import annotations

import numpy as np
import torch
from pepper_mj_training import kernels

from pepper_mj import mlp
from pepper_mj.actions import N_ACTIONS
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
        memo_storage: np.ndarray | None = None,
    ) -> None:
        """``memo_storage``: the replay memory's s' array; the target net's values on it are memoised (TargetMemo)."""
        self.online, self.target = online, target
        self.flat = bind_flat(online)
        self.target_flat = bind_flat(target)
        self.target_flat[:] = self.flat
        self.params = numpy_params(online)
        self.target_params = numpy_params(target)
        self.activation, self.dueling = online.activation, online.dueling
        self._activation_code = kernels.ACTIVATION_CODES[self.activation]
        self.learning_rate, self.gamma = learning_rate, gamma
        self.loss, self.max_grad_norm = loss, max_grad_norm
        self.adam_m = np.zeros_like(self.flat)
        self.adam_v = np.zeros_like(self.flat)
        self.adam_step = 0
        self._grad = np.zeros_like(self.flat)
        self._grad_views = _views_like(self._grad, self.params)
        self.memo = TargetMemo(memo_storage, N_ACTIONS) if memo_storage is not None else None

    def sync_target(self) -> None:
        self.target_flat[:] = self.flat
        if self.memo is not None:
            self.memo.refill(self.target_values)

    def greedy_action(self, obs: np.ndarray) -> int:
        """argmax_a Q_online(obs, a) for one state, as the trainer's epsilon-greedy step needs it."""
        return kernels.greedy_action(*self.params, self._activation_code, mlp.LEAKY_SLOPE, self.dueling, obs)

    def target_values(self, next_obs: np.ndarray) -> np.ndarray:
        return mlp.forward(self.target_params, self.activation, self.dueling, next_obs)

    def td_targets(self, rewards: np.ndarray, next_obs: np.ndarray, terminals: np.ndarray) -> np.ndarray:
        """Double DQN: y = r + gamma * Q_target(s', argmax_a Q_online(s', a)); y = r at a terminal s'."""
        online_next = mlp.forward(self.params, self.activation, self.dueling, next_obs)
        return self._targets(online_next, rewards, self.target_values(next_obs), terminals)

    def _targets(self, online_next: np.ndarray, rewards, next_values: np.ndarray, terminals) -> np.ndarray:
        return kernels.double_dqn_targets(online_next, next_values, rewards, terminals, self.gamma)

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
        d_q = np.empty((n, q_both.shape[1]), dtype=np.float32)
        loss = kernels.td_loss_and_grad(q_both, actions, y, self.loss == "huber", d_q)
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
        code = self._activation_code
        d_z2 = kernels.output_layer_backward(d_out, h2, w3, code, mlp.LEAKY_SLOPE, gw3, gb3, gb2)
        np.matmul(d_z2.T, h1, out=gw2)
        kernels.first_layer_backward(d_z2 @ w2, h1, x, code, mlp.LEAKY_SLOPE, gw1, gb1)

    def _adam_step(self) -> None:
        """torch.optim.Adam's update (no weight decay, no amsgrad), on the flat vector."""
        g = self._grad
        if self.max_grad_norm > 0:
            norm = float(np.sqrt(np.dot(g, g)))
            if norm > self.max_grad_norm:
                g *= self.max_grad_norm / (norm + 1e-6)
        self.adam_step += 1
        beta1, beta2 = self.BETAS
        kernels.adam_step(
            self.flat, g, self.adam_m, self.adam_v, self.learning_rate, beta1, beta2, self.EPS, self.adam_step
        )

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
    """Q_target(s', .) for every replay slot, valid until the target net next changes.

    The target net changes only at a sync, so between syncs its values on a
    stored s' are fixed. With the paper's settings 100 updates sample 12 800
    rows from 3 000 slots: computing all 3 000 at the sync in one batch, and
    afterwards only the slots overwritten since, does less than a quarter of
    the target net's work and gives the same numbers up to the float rounding
    of a matrix product. An entry is valid while the s' it was computed for is
    still what its slot holds (the key).
    """

    def __init__(self, storage: np.ndarray, n_outputs: int) -> None:
        """``storage``: the replay memory's s' array (slots, 6), read at each refill."""
        self.storage = storage
        self.keys = np.full(storage.shape, np.nan, dtype=np.float32)  # NaN equals nothing
        self.values = np.zeros((len(storage), n_outputs), dtype=np.float32)

    def refill(self, compute) -> None:
        """After a sync: the new target net's values on everything the memory holds."""
        self.keys[...] = self.storage
        self.values[...] = compute(self.keys)

    def lookup(self, slots: np.ndarray, next_obs: np.ndarray, compute) -> np.ndarray:
        """The values of ``next_obs`` (stored in ``slots``), computing the ones not remembered."""
        stale = kernels.stale_memo_rows(self.keys, slots, next_obs)
        if len(stale):
            self.values[slots[stale]] = compute(next_obs[stale])
        return self.values[slots]


def _views_like(flat: np.ndarray, like: list[np.ndarray]) -> list[np.ndarray]:
    views, offset = [], 0
    for p in like:
        views.append(flat[offset : offset + p.size].reshape(p.shape))
        offset += p.size
    return views
