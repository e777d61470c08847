"""Units of work: what a worker of any engine runs, and what it loads once per process.

Evaluations hand out blocks of episodes, halls hours of service, sweeps whole
training runs; each is a small picklable :class:`Work` whose ``run`` takes the
worker's :class:`Loaded`: the policies it loaded (by spec, read once per
process) and the worlds it built (by spec and count). Every engine runs works
through :func:`run_work`, so a worker never reads a checkpoint twice and a
driver never re-reads a file it has parsed: a work carries what was read
(a hall, a world spec), not where it lies.
"""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym

from pepper_mj.policy import Policy, load
from pepper_mj.worlds import WorldSpec

KEPT_POLICIES = 4
"""How many policies a worker keeps loaded (a hall compares a few; a sweep evaluates one per run)."""


class Loaded:
    """What one process has loaded for its works: policies by spec, and the worlds of the last world spec."""

    def __init__(self, *policies: Policy) -> None:
        self._policies: dict[str, Policy] = {p.spec: p for p in policies}
        self._world: tuple[WorldSpec, int] | None = None
        self._envs: list[gym.Env] = []

    def policy(self, spec: str) -> Policy:
        """The policy ``spec`` names, loaded the first time it is asked for."""
        if spec not in self._policies:
            while len(self._policies) >= KEPT_POLICIES:
                del self._policies[next(iter(self._policies))]
            self._policies[spec] = load(spec)
        return self._policies[spec]

    def keep(self, policy: Policy) -> None:
        """Keep ``policy``, loaded by the caller, for the works of this process that name its spec."""
        self._policies.pop(policy.spec, None)
        self._policies[policy.spec] = policy

    def envs(self, world: WorldSpec, width: int) -> list[gym.Env]:
        """``width`` instances of ``world``, built once while the works ask for the same."""
        if self._world != (world, width):
            self.close()
            self._world, self._envs = (world, width), [world.make() for _ in range(width)]
        return self._envs

    def close(self) -> None:
        for env in self._envs:
            env.close()
        self._world, self._envs = None, []


class Work(Protocol):
    """A unit of work: picklable, and run with what its worker has loaded."""

    def run(self, loaded: Loaded) -> Any: ...


WORKER = Loaded()
"""This process's loads, when it works for an engine."""


def run_work(work: Work) -> Any:
    """A worker's side of every engine: ``work`` run with this process's loads."""
    return work.run(WORKER)
