"""Which scene the virtual Pepper shows, and how each one ends: staging and judging.

Scenes are staged one after another (the paper's five scenarios in turn, or
the families of a scene file), each in a :class:`PepperSim` of its family.
A scene ends when the robot speaks (INTERACT), stands up again (RESET:
``goToPosture``), has waited ``wait_judge_s`` without moving where waiting
completes the scene, runs out of time or leaves the task's bounds; the
outcome is judged by the shared task module on the simulator's own percepts.
Judging starts once a client has woken the robot and stood it up, as every
NAOqi program does; the scene is restaged at that moment. After a scene that
did not end in INTERACT or RESET an empty room follows for
``intermission_s``, so a sound held by the client from the last scene cannot
leak into the next.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pepper_mj import settings
from pepper_mj.actions import Action
from pepper_mj.episode import Episode
from pepper_mj.hall.hall_files import Hall
from pepper_mj.scenes.cases import Case, episode_seed
from pepper_mj.scenes.scene import Scene
from pepper_mj.scenes.source import episode_scene
from pepper_mj.task import COMPLETIONS, Outcome, Percept
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.pepper_sim import PepperSim

log = logging.getLogger("pepper_mj.virtual")
knob = settings.knob
ENDS_THE_SCENE = frozenset({Outcome.INTERACTED, Outcome.WRONG_INTERACT, Outcome.RETURNED, Outcome.WRONG_RESET})


@dataclass(frozen=True)
class VirtualConfig:
    """How scenes are staged and judged (robot seconds, i.e. simulated time)."""

    seed: int = knob(0, low=0, high=2**63 - 1)
    time_factor: float = knob(1.0, above=0.0, high=1000.0)
    """Robot seconds per wall second."""
    wait_judge_s: float = knob(3.0, above=0.0)
    """A scene that waiting completes ends after this long without a motion command."""
    scene_timeout_s: float = knob(90.0, above=0.0)
    intermission_s: float = knob(15.0, low=0.0)
    episodes: int = knob(0, low=0)
    """Stop staging after this many judged scenes (0 = forever)."""
    world: WorldSpec = field(default_factory=lambda: WorldSpec("mujoco"))
    """The MuJoCo world whose simulated robot, task and scene sampler the scenes are staged with."""
    hall: Hall | None = None
    """A hall to stand in for the whole run instead of scenes (``robot serve --hall``)."""

    def __post_init__(self) -> None:
        settings.check(self)


PEOPLE_PER_STAGING = 1000
"""Room for a scene's people between the Ids of two stagings."""


class Stager:
    """The staged scene, its simulator, and the record of every judged scene.

    ``on_stage`` is called after every (re)staging, so the robot can reset what
    belongs to a scene (base velocity, the wave, the percept schedule), and
    ``on_record`` with all the records after each judged scene.
    """

    def __init__(
        self,
        cases: Sequence[Case],
        config: VirtualConfig,
        on_stage: Callable[[], None],
        on_record: Callable[[list[dict[str, Any]]], None],
    ) -> None:
        self.cases = list(cases)
        self.config = config
        self.records: list[dict[str, Any]] = []
        self.judging = False
        self.serial = 0
        """Counts stagings, so a blocking call can tell that its scene is gone."""
        self._on_stage = on_stage
        self._on_record = on_record
        self.world = config.world.world_config()
        self.sim = PepperSim(self.world.sim)
        self.episode = Episode(Scene(), self.world.task, self.world.max_episode_steps)
        """The staged scene's task (judged by robot time here, not by steps)."""
        self._case_index = -1
        self._episode_counts = [0] * len(self.cases)
        self._scene_start = 0.0
        self._intermission_until: float | None = None
        self._pending: tuple[Outcome, int | None, float] | None = None  # outcome, greeted, robot time

    @property
    def finished(self) -> bool:
        n = self.config.episodes
        return n > 0 and len(self.records) >= n

    @property
    def scene_start(self) -> float:
        return self._scene_start

    def person_id(self, person: int) -> int:
        """The people-perception Id of the staged scene's person ``person``: a new one for every staging,
        as NAOqi gives everyone it starts tracking a new Id."""
        return PEOPLE_PER_STAGING * self.serial + person + 1

    def _stage(self, seed: int, options: dict[str, Any], clock: float) -> None:
        """Stage the scene ``options`` asks for, drawn and then heard with one generator seeded
        ``seed``, as the MuJoCo env's ``reset(seed=seed, options=options)`` does."""
        rng = np.random.default_rng(seed)
        scene = episode_scene(options, rng, self.world.sampler)
        self.sim.stage(scene, rng)
        self.episode = Episode(scene, self.world.task, self.world.max_episode_steps)
        self._scene_start = clock
        self._pending = None
        self.serial += 1
        self._on_stage()

    def _stage_empty(self, clock: float) -> None:
        self._stage(0, {"scene": Scene()}, clock)

    def stage_next(self, clock: float) -> None:
        if self.finished:
            self._stage_empty(clock)
            self._case_index = -2
            return
        self._case_index = (self._case_index + 1) % len(self.cases)
        self.restage(clock)

    def restage(self, clock: float) -> None:
        """Stage the current case's next episode again (the run starts now)."""
        case = self.cases[self._case_index]
        index = self._episode_counts[self._case_index]
        seed = episode_seed(self.config.seed, case.seed_key, index)
        self._stage(seed, case.options(seed), clock)
        log.info("staged %s (episode %d), expecting %s", case.key, index, self.sim.scene.expected.value)

    def staged_case(self) -> Case | None:
        return self.cases[self._case_index] if self._case_index >= 0 and self._intermission_until is None else None

    def start_judging(self, clock: float) -> None:
        """The first stand-up after wakeUp: judging begins, on a freshly staged scene."""
        self.judging = True
        if self.staged_case() is not None:
            self.restage(clock)

    # -- judging ------------------------------------------------------------------------
    def end(self, outcome: Outcome, clock: float, faced: int | None = None, note: str | None = None) -> None:
        """Record how the staged scene ended (``faced``: whose face the deciding percept held)."""
        case = self.staged_case()
        if case is None or not self.judging:
            return
        scene = self.sim.scene
        record = {
            "scene": str(case.key),
            "expected": scene.expected.value,
            "outcome": outcome.value,
            "greeted": faced,
            "target": scene.target,
            "success": self.episode.success(outcome, faced),
            "robot_seconds": round(clock - self._scene_start, 3),
        }
        if note:
            record["note"] = note
        self._episode_counts[self._case_index] += 1
        self.records.append(record)
        self._on_record(self.records)
        log.info("scene %s: %s with %s (expected %s with %s)", case.key, outcome.value, faced,
                 scene.expected.value, scene.target)
        if outcome in ENDS_THE_SCENE:
            self.stage_next(clock)
        else:
            self._stage_empty(clock)
            self._intermission_until = clock + self.config.intermission_s

    def judge_time(self, clock: float, idle_s: float, percept: Percept, seen: int | None) -> None:
        """Once per tick: a pending terminal outcome, the intermission, bounds, waiting, time-outs
        (``percept`` sensed at most one period ago; ``seen``: whose face or body it holds)."""
        if self._pending is not None and clock >= self._pending[2]:
            outcome, faced, _ = self._pending
            self._pending = None
            self.end(outcome, clock, faced)
            return
        if self._intermission_until is not None:
            if clock >= self._intermission_until:
                self._intermission_until = None
                self.stage_next(clock)
            return
        if not self.judging or self._pending is not None or self.staged_case() is None:
            return
        if self.episode.out_of_bounds(self.sim.commanded_pose()):
            self.end(Outcome.BOUNDARY, clock)
            return
        scene_time = clock - self._scene_start
        waiting, faced = None, None
        if idle_s >= self.config.wait_judge_s or scene_time >= self.config.scene_timeout_s:
            waiting, faced = self.episode.verdict(percept, seen, Action.WAIT)  # sensed at most one period ago
        if waiting is not None and waiting.terminated and waiting.outcome in COMPLETIONS:
            self.end(waiting.outcome, clock, faced)
        elif scene_time >= self.config.scene_timeout_s:
            done = waiting is not None and waiting.outcome in COMPLETIONS
            self.end(waiting.outcome if done else Outcome.TIMEOUT, clock, faced)

    def judge_terminal(self, action: Action, percept: Percept, seen: int | None, effective_at: float) -> float:
        """INTERACT or RESET: judged on the percept at the moment of the call, effective after it (the
        call lasts no longer than its own motion here: 0 more seconds)."""
        if not self.judging or self._pending is not None or self.staged_case() is None:
            return 0.0
        result, faced = self.episode.verdict(percept, seen, action)
        self._pending = (result.outcome, faced, effective_at)
        return 0.0


def episode_summary(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Success per scene over the judged episodes."""
    out: dict[str, dict[str, float]] = {}
    for rec in records:
        row = out.setdefault(rec["scene"], {"episodes": 0, "successes": 0})
        row["episodes"] += 1
        row["successes"] += int(rec["success"])
    for row in out.values():
        row["success_rate"] = row["successes"] / row["episodes"]
    return out
