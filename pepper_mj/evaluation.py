"""The paper's test protocol (Section IV.B.3) over any world and any policy.

Five scenarios x N episodes (200 in the paper). Episode ``i`` of scenario ``k``
is reset with a seed derived from (seed, k, i), so every policy meets the same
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

from pepper_mj.engines import Engine
from pepper_mj.policy import Policy
from pepper_mj.scenarios import SCENARIOS
from pepper_mj.task import wrong_person

EnvFactory = Callable[..., gym.Env]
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

    world: str
    policy: str
    seed: int
    episodes_per_scenario: int
    scenarios: dict[int | str, ScenarioStats]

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
            "world": self.world,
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


def episode_seed(seed: int, scenario: int, index: int) -> int:
    """Reset seed of episode ``index`` of ``scenario`` in an evaluation seeded ``seed``."""
    return int(np.random.SeedSequence([seed, scenario, index]).generate_state(1)[0])


@dataclass(frozen=True)
class Case:
    """One row of an evaluation: a paper scenario, or a family from a scene file."""

    key: int | str
    seed_key: int
    family: Any = None  # a pepper_mj.scene_files.SceneFamily, or None for a paper scenario

    def options(self, episode_seed_: int) -> dict[str, Any]:
        if self.family is None:
            return {"scenario": self.key}
        return {"scene": self.family.sample(np.random.default_rng(episode_seed_))}


def paper_cases(scenarios: Sequence[int] = SCENARIOS) -> list[Case]:
    return [Case(k, k) for k in scenarios]


def family_cases(families: Sequence[Any]) -> list[Case]:
    """Cases of a scene file's families; each family's world gets its sensors and task options."""
    return [Case(f.name, 1000 + i, f) for i, f in enumerate(families)]


def world_options(policy: Policy) -> dict[str, Any]:
    """What a world factory is called with for ``policy``: the voice cue if it reads one (a factory
    for the paper's policies is called with nothing)."""
    return {"voice_cue": True} if getattr(policy, "voice_cue", False) else {}


def evaluate(
    policy: Policy,
    env_factory: EnvFactory,
    world: str,
    episodes_per_scenario: int = 200,
    seed: int = 0,
    scenarios: Sequence[int] = SCENARIOS,
    progress: bool = True,
    cases: Sequence[Case] | None = None,
    engine: Engine | None = None,
) -> Evaluation:
    """Run the test protocol; ``env_factory()`` makes one (unwrapped) world instance (scenes bring
    their own sensors and waiting rule, so the instances serve every case), and
    ``env_factory(voice_cue=True)`` one for a policy that reads the voice cue.

    The episodes are cut into blocks (one lockstep batch of a batched policy, one episode
    otherwise). Without an ``engine`` (or with the serial one) the blocks run here on
    ``env_factory``'s worlds; with a local or Ray engine they run in its workers, which rebuild
    the world by name and the policy from ``policy.name``. Each episode is seeded by its index
    and the tallies are summed in case and episode order, so every engine gives the same JSON.
    """
    if episodes_per_scenario < 1:
        raise ValueError(f"episodes per scenario must be at least 1, got {episodes_per_scenario}")
    from tqdm.auto import tqdm

    cases = list(cases) if cases is not None else paper_cases(scenarios)
    # a batched policy's block is one lockstep batch (its numbers may depend on the batch, so every
    # engine batches alike); other policies play their episodes one by one, a block is just a share
    width = min(episodes_per_scenario, LOCKSTEP_BATCH) if policy.batched else 1
    size = width if policy.batched else min(episodes_per_scenario, EPISODES_PER_SHARE)
    blocks = [
        Block(world, policy.name, case, seed, start, min(start + size, episodes_per_scenario), width,
              policy.voice_cue)
        for case in cases
        for start in range(0, episodes_per_scenario, size)
    ]
    bar = tqdm(
        total=episodes_per_scenario * len(cases),
        desc=f"evaluate {policy.name} in {world}" + (f" ({engine.name}, {engine.workers} workers)" if engine else ""),
        unit="ep",
        disable=None if progress else True,  # None: off when stderr is not a terminal
        leave=False,
    )
    results: dict[tuple[int | str, int], list[Record]] = {}
    try:
        if engine is None or engine.name == "serial":
            envs = [env_factory(**world_options(policy)) for _ in range(width)]
            try:
                for block in blocks:
                    results[block.key] = block.run(envs, policy)
                    bar.update(len(results[block.key]))
            finally:
                for env in envs:
                    env.close()
        else:
            for key, records in engine.map_unordered(run_block, blocks):
                results[key] = records
                bar.update(len(records))
    finally:
        bar.close()
    stats = {c.key: ScenarioStats() for c in cases}
    for block in blocks:  # canonical order, whatever order the blocks finished in
        for record in results[block.key]:
            stats[block.case.key].add(*record)
    return Evaluation(world, policy.name, seed, episodes_per_scenario, stats)


@dataclass(frozen=True)
class Block:
    """Episodes ``start``..``stop`` of one case: the unit a worker evaluates."""

    world: str
    policy: str
    case: Case
    seed: int
    start: int
    stop: int
    width: int
    voice_cue: bool = False

    @property
    def key(self) -> tuple[int | str, int]:
        return self.case.key, self.start

    def run(self, envs: list[gym.Env], policy: Policy) -> list[Record]:
        seeds = [episode_seed(self.seed, self.case.seed_key, i) for i in range(self.start, self.stop)]
        options = [self.case.options(s) for s in seeds]
        if policy.batched:
            return _run_lockstep(envs[: len(seeds)], policy, seeds, options)
        return [_run_episode(envs[0], policy, s, o) for s, o in zip(seeds, options, strict=True)]


_WORKER_CACHE: dict[str, Any] = {}


def run_block(block: Block) -> tuple[tuple[int | str, int], list[Record]]:
    """A worker's side of a sharded evaluation: the block's policy and worlds, built once per process."""
    from pepper_mj.policy import load
    from pepper_mj.worlds import make_world

    if _WORKER_CACHE.get("policy_spec") != block.policy:
        _WORKER_CACHE.update(policy_spec=block.policy, policy=load(block.policy))
    world = (block.world, block.width, block.voice_cue)
    if _WORKER_CACHE.get("world") != world:
        for env in _WORKER_CACHE.get("envs", []):
            env.close()
        _WORKER_CACHE.update(world=world,
                             envs=[make_world(block.world, block.voice_cue) for _ in range(block.width)])
    return block.key, block.run(_WORKER_CACHE["envs"], _WORKER_CACHE["policy"])


def _record(steps: int, positive: int, info: dict) -> Record:
    return (steps, positive, info["outcome"], bool(info["is_success"]), float(info.get("robot_time_s", 0.0)),
            wrong_person(info))


def _run_episode(env: gym.Env, policy: Policy, seed: int, options: dict) -> Record:
    obs, _ = env.reset(seed=seed, options=options)
    policy.reset(seed)
    steps = positive = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        steps += 1
        positive += reward > 0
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
