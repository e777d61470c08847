"""The paper's test protocol (Section IV.B.3) over any world and any policy.

Five scenarios x N episodes (200 in the paper), or the families of a scene
file. Episode ``i`` of a case is reset with a seed derived from (seed, case, i)
(:func:`pepper_mj.scenes.cases.episode_seed`), so every policy meets the same
scenes. Reported per scenario: success count and rate, mean steps; overall:
the total success rate and the positive reward rate, the share of all steps
whose reward was positive (our reading of the paper's metric).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from pepper_mj.engines import Engine
from pepper_mj.policy import Policy, loadable
from pepper_mj.scenes.cases import Case, episode_seed, paper_cases
from pepper_mj.scenes.scene import SCENARIOS
from pepper_mj.task import wrong_person
from pepper_mj.work import Loaded, run_work
from pepper_mj.worlds import WorldSpec

Record = tuple[int, int, str, bool, float, bool]  # steps, positive steps, outcome, success, robot seconds,
# wrong person (greeted or watched someone other than the target)
LOCKSTEP_BATCH = 200
EPISODES_PER_SHARE = 25  # a worker's task for a one-at-a-time policy: enough to dwarf the task's overhead


@dataclass
class ScenarioStats:
    """Tallies over one scenario's episodes."""

    episodes: int = 0
    successes: int = 0
    steps: int = 0
    positive_steps: int = 0
    robot_seconds: float = 0.0
    interactions: int = 0
    """Episodes that rightly ended in an interaction."""
    interaction_seconds: float = 0.0
    wrong_person: int = 0
    """Episodes that ended greeting or watching someone other than the scene's target."""
    outcomes: Counter = field(default_factory=Counter)

    def add(
        self,
        steps: int,
        positive_steps: int,
        outcome: str,
        success: bool,
        robot_seconds: float = 0.0,
        wrong_person: bool = False,
    ) -> None:
        self.episodes += 1
        self.wrong_person += int(wrong_person)
        self.successes += int(success)
        self.steps += steps
        self.positive_steps += positive_steps
        self.robot_seconds += robot_seconds
        self.outcomes[outcome] += 1
        if success and outcome == "interacted":
            self.interactions += 1
            self.interaction_seconds += robot_seconds

    @property
    def mean_time_to_interaction(self) -> float | None:
        """Robot seconds from the start of an episode to a right interaction, over those episodes."""
        return self.interaction_seconds / self.interactions if self.interactions else None

    @property
    def mean_robot_seconds(self) -> float:
        """Simulated robot time per episode (0 in worlds without a clock, such as the panorama)."""
        return self.robot_seconds / self.episodes if self.episodes else 0.0

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0

    @property
    def mean_steps(self) -> float:
        return self.steps / self.episodes if self.episodes else 0.0


@dataclass
class Evaluation:
    """Results of one evaluation; ``to_json`` gives the evaluation JSON (docs/architecture.md, "Contracts")."""

    world: WorldSpec
    policy: str
    seed: int
    episodes_per_scenario: int
    scenarios: dict[int | str, ScenarioStats]
    first_episodes: dict[int | str, Record] = field(default_factory=dict)
    """Each case's episode 0, as it ran (what a video of it must replay)."""

    @property
    def episodes(self) -> int:
        return sum(s.episodes for s in self.scenarios.values())

    @property
    def successes(self) -> int:
        return sum(s.successes for s in self.scenarios.values())

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0

    @property
    def positive_reward_rate(self) -> float:
        steps = sum(s.steps for s in self.scenarios.values())
        return sum(s.positive_steps for s in self.scenarios.values()) / steps if steps else 0.0

    def to_json(self) -> dict[str, Any]:
        return {
            "world": self.world.name,
            "world_spec": self.world.to_json(),
            "policy": self.policy,
            "seed": self.seed,
            "episodes_per_scenario": self.episodes_per_scenario,
            "scenarios": {
                str(k): {
                    "episodes": s.episodes,
                    "successes": s.successes,
                    "success_rate": s.success_rate,
                    "mean_steps": s.mean_steps,
                    "wrong_person": s.wrong_person,
                }
                for k, s in self.scenarios.items()
            },
            "total": {
                "episodes": self.episodes,
                "successes": self.successes,
                "success_rate": self.success_rate,
                "wrong_person": sum(s.wrong_person for s in self.scenarios.values()),
            },
            "positive_reward_rate": self.positive_reward_rate,
        }


def evaluate(
    policy: Policy,
    world: WorldSpec,
    episodes_per_scenario: int = 200,
    seed: int = 0,
    scenarios: Sequence[int] = SCENARIOS,
    progress: bool = True,
    cases: Sequence[Case] | None = None,
    engine: Engine | None = None,
) -> Evaluation:
    """Run the test protocol of ``policy`` in ``world`` (made as the policy needs it,
    ``world.for_policy``); scenes bring their own sensors and waiting rule, so one world instance
    serves every case.

    The episodes are cut into blocks (one lockstep batch of a policy without memory, a share of
    episodes otherwise). Without an ``engine`` (or with the serial one) the blocks run here, with
    ``policy`` itself; with a local or Ray engine they run in its workers, which build the world from
    its spec and load the policy by its spec, once per process (:mod:`pepper_mj.work`). Each episode
    is seeded by its index and the tallies are summed in case and episode order, so every engine
    gives the same JSON.
    """
    if episodes_per_scenario < 1:
        raise ValueError(f"episodes per scenario must be at least 1, got {episodes_per_scenario}")
    sharded = engine is not None and engine.name != "serial"
    if sharded and not loadable(policy.spec):
        raise ValueError(f"{policy.spec!r} was not loaded from a checkpoint or a built-in name: evaluate it on the "
                         "serial engine")
    world = world.for_policy(policy)
    cases = list(cases) if cases is not None else paper_cases(scenarios)
    blocks = _blocks(world, policy, cases, episodes_per_scenario, seed)
    bar = tqdm(
        total=episodes_per_scenario * len(cases),
        desc=f"evaluate {policy.spec} in {world.name}" + (f" ({engine.name}, {engine.workers} workers)"
                                                           if engine else ""),
        unit="ep",
        disable=None if progress else True,  # None: off when stderr is not a terminal
        leave=False,
    )
    results: dict[tuple[int | str, int], list[Record]] = {}
    try:
        here = Loaded(policy)
        try:
            done = engine.map_unordered(run_work, blocks) if sharded else (block.run(here) for block in blocks)
            for key, records in done:
                results[key] = records
                bar.update(len(records))
        finally:
            here.close()
    finally:
        bar.close()
    stats = {c.key: ScenarioStats() for c in cases}
    for block in blocks:  # canonical order, whatever order the blocks finished in
        for record in results[block.key]:
            stats[block.case.key].add(*record)
    first = {block.case.key: results[block.key][0] for block in blocks if block.start == 0}
    return Evaluation(world, policy.spec, seed, episodes_per_scenario, stats, first)


def _blocks(world: WorldSpec, policy: Policy, cases: list[Case], episodes_per_scenario: int, seed: int
            ) -> list[Block]:
    """The evaluation cut into blocks: a lockstep block is one batch (a batched policy's numbers may
    depend on the batch, so every engine batches alike); a policy with memory plays its episodes one
    by one, and a block is a share of them."""
    width = 1 if policy.memory else min(episodes_per_scenario, LOCKSTEP_BATCH)
    size = min(episodes_per_scenario, EPISODES_PER_SHARE) if policy.memory else width
    return [Block(world, policy.spec, case, seed, start, min(start + size, episodes_per_scenario), width)
            for case in cases for start in range(0, episodes_per_scenario, size)]


@dataclass(frozen=True)
class Block:
    """Episodes ``start``..``stop`` of one case: a unit of work."""

    world: WorldSpec
    policy: str
    case: Case
    seed: int
    start: int
    stop: int
    width: int

    @property
    def key(self) -> tuple[int | str, int]:
        return self.case.key, self.start

    def run(self, loaded: Loaded) -> tuple[tuple[int | str, int], list[Record]]:
        """The block's episodes, with the policy and worlds ``loaded`` keeps: its key and their records."""
        policy, envs = loaded.policy(self.policy), loaded.envs(self.world, self.width)
        seeds = [episode_seed(self.seed, self.case.seed_key, i) for i in range(self.start, self.stop)]
        options = [self.case.options(s) for s in seeds]
        if not policy.memory:
            return self.key, _run_lockstep(envs[: len(seeds)], policy, seeds, options)
        return self.key, [run_episode(envs[0], policy, s, o) for s, o in zip(seeds, options, strict=True)]


def _record(steps: int, positive: int, info: dict) -> Record:
    return (steps, positive, info["outcome"], bool(info["is_success"]), float(info.get("robot_time_s", 0.0)),
            wrong_person(info))


def run_episode(env: gym.Env, policy: Policy, seed: int, options: dict,
                watch: Callable[[], None] | None = None) -> Record:
    """One episode of ``policy`` in ``env`` reset with ``seed`` and ``options``: its record;
    ``watch()`` is called after the reset and after every step (to film it, say)."""
    obs, _ = env.reset(seed=seed, options=options)
    policy.reset(seed)
    steps = positive = 0
    if watch is not None:
        watch()
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        steps += 1
        positive += reward > 0
        if watch is not None:
            watch()
        if terminated or truncated:
            return _record(steps, positive, info)


def _run_lockstep(
    envs: list[gym.Env], policy: Policy, seeds: list[int], options: list[dict]
) -> list[Record]:
    """Run one episode per env side by side, asking the policy for a batch of actions each step."""
    obs = np.stack([env.reset(seed=s, options=o)[0] for env, s, o in zip(envs, seeds, options, strict=True)])
    records: list[Record | None] = [None] * len(envs)
    steps = np.zeros(len(envs), dtype=np.int64)
    positive = np.zeros(len(envs), dtype=np.int64)
    active = list(range(len(envs)))
    while active:
        actions = policy.act_batch(obs[active])
        still = []
        for i, action in zip(active, actions, strict=False):
            o, reward, terminated, truncated, info = envs[i].step(int(action))
            steps[i] += 1
            positive[i] += reward > 0
            if terminated or truncated:
                records[i] = _record(int(steps[i]), int(positive[i]), info)
            else:
                obs[i] = o
                still.append(i)
        active = still
    return [r for r in records if r is not None]
