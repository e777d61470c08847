"""A learned policy: the greedy actions of a Q-network (or an ensemble's mean), from a checkpoint."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pepper_mj.actions import NO_ACTION
from pepper_mj.observation import state_of_size
from pepper_mj.policy.base import Policy
from pepper_mj.threads import single_thread


class DQNPolicy(Policy):
    """Greedy actions of a Q-network (or the mean Q of an ensemble), computed with numpy on
    views of the weights.

    The views share memory with the torch parameters, so a trainer's in-place
    updates are seen at once, and one state costs a few microseconds instead of
    a torch module call. A network that reads its last action (``QNetwork.last_action``) makes
    the policy one with memory: it is asked one state at a time and ``reset`` at every episode
    start, like the hand-written ones.
    """

    def __init__(self, nets, spec: str = "dqn") -> None:
        from pepper_mj.mlp import forward
        from pepper_mj.qnetwork import numpy_params

        self._forward = forward
        self.nets = list(nets) if isinstance(nets, (list, tuple)) else [nets]
        self.spec = spec
        if len({(net.inputs, net.last_action, net.last_move) for net in self.nets}) != 1:
            raise ValueError("an ensemble's members must read the same state (and all or none the last action, "
                             "remembered alike)")
        self.state = state_of_size(self.nets[0].inputs)
        self.memory = self.nets[0].last_action
        """The policy reads its own last action, so it is asked one state at a time."""
        self._inputs = self.nets[0].inputs
        # members that read the state alike share one input per call (an ensemble's usually do)
        self._inputs_of = {}
        for net in self.nets:
            self._inputs_of.setdefault(net.flags, net.network_input)
        self._members = [(numpy_params(n), n.activation, n.dueling, n.flags)
                         for n in self.nets]
        self._last = NO_ACTION

    def reset(self, seed: int | None = None) -> None:
        self._last = NO_ACTION

    def q_values(self, obs: np.ndarray, last_actions: np.ndarray | None = None) -> np.ndarray:
        """Q(s, .) for a (N, 6) batch, (N, 7) or (N, 8) with the cues (averaged over an ensemble's members);
        a policy with memory also takes each row's previous action (-1: none yet)."""
        x = np.asarray(obs, dtype=np.float32).reshape(-1, self._inputs)
        inputs = {key: network_input(x, last_actions) for key, network_input in self._inputs_of.items()}
        if len(self._members) == 1:
            params, activation, dueling, key = self._members[0]
            return self._forward(params, activation, dueling, inputs[key])
        total = sum(self._forward(params, act, duel, inputs[key]) for params, act, duel, key in self._members)
        return total / len(self._members)

    def act(self, obs: np.ndarray) -> int:
        last = np.array([self._last]) if self.memory else None
        action = int(np.argmax(self.q_values(obs, last)[0]))
        self._last = self.nets[0].remember(self._last, action)
        return action

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        if self.memory:
            raise TypeError(f"{self.spec} remembers its last action: ask it one state at a time (act)")
        return np.argmax(self.q_values(obs), axis=1)


def load_checkpoint_policy(path: Path, name: str) -> DQNPolicy:
    """A greedy policy from a checkpoint file (loaded with ``weights_only=True``)."""
    from pepper_mj.qnetwork import networks_from_checkpoint

    single_thread()
    nets, _ = networks_from_checkpoint(path)
    return DQNPolicy(nets, name)
