"""Experience replay as a numpy ring buffer (paper Section III.E, Algorithm 1)."""

from __future__ import annotations

import numpy as np

from pepper_mj.observation import FIELDS


class ReplayBuffer:
    """Fixed-capacity memory of (s, a, r, s', terminal); the oldest transition is overwritten first."""

    def __init__(self, capacity: int, obs_dim: int = len(FIELDS)) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.actions = np.zeros(capacity, dtype=np.int64)
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.terminals = np.zeros(capacity, dtype=np.float32)
        self.position = 0  # where the next transition goes
        self.size = 0

    def add(self, obs: np.ndarray, action: int, reward: float, next_obs: np.ndarray, terminal: bool) -> None:
        i = self.position
        self.obs[i] = obs
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_obs[i] = next_obs
        self.terminals[i] = terminal
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
        """A uniform minibatch (with replacement): obs, actions, rewards, next_obs, terminals, and the slots."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = rng.integers(0, self.size, size=batch_size)
        # ndarray.take: a quarter of fancy indexing's cost for these small arrays
        return (self.obs.take(idx, axis=0), self.actions.take(idx), self.rewards.take(idx),
                self.next_obs.take(idx, axis=0), self.terminals.take(idx), idx)

    def arrays(self) -> dict[str, np.ndarray]:
        """The storage, for checkpoints."""
        return {
            "obs": self.obs,
            "next_obs": self.next_obs,
            "actions": self.actions,
            "rewards": self.rewards,
            "terminals": self.terminals,
        }

    def restore(self, arrays: dict[str, np.ndarray], position: int, size: int) -> None:
        for name, value in arrays.items():
            target = getattr(self, name)
            if value.shape != target.shape:
                raise ValueError(f"replay {name} has shape {value.shape}, expected {target.shape}")
            target[...] = value
        self.position, self.size = position, size
