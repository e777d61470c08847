"""The virtual Pepper in a hall: one scene for the whole run, people coming and going.

In place of the stager of episodes (:mod:`pepper_mj.naoqi.virtual.staging`),
the robot stands in a :class:`~pepper_mj.hall.world.HallWorld` from the moment
the server starts: JuPedSim's people move at every physics tick, whatever the
client does. ALAnimatedSpeech.say (the bridge's INTERACT) greets the person
whose face or body the robot senses then; if they came for the robot, the
conversation that follows (:meth:`HallWorld.greet`'s phases, played here on
the physics thread's clock), and its goodbye while the person walks off, are
part of the speech, so the call returns when they end (serve with ``--time-factor`` so that the
longest conversation stays within the bridge's 10 s deadline for a speech:
5 or more for the bundled halls). Nothing is judged episode by episode; the
owner's figures come from the hall's records (``robot serve --hall ... --json``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from pepper_mj.actions import Action
from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.world import HallWorld, Phase
from pepper_mj.task import Outcome, Percept, greeted
from pepper_mj.worlds import WorldSpec

log = logging.getLogger("pepper_mj.virtual")


class HallStager:
    """The stager's face (``sim``, ``judging``, ``serial``, ``end``, ``judge_time``, ``judge_terminal``)
    over one hall."""

    finished = False
    scene_start = 0.0
    """The hall is staged once, at robot time 0."""

    def __init__(self, hall: Hall, seed: int, world: WorldSpec, on_stage: Callable[[], None]) -> None:
        self.world = HallWorld(hall, (seed, 0), world.world_config())
        self.sim = self.world.sim
        self.judging = False
        self.serial = 0
        self._on_stage = on_stage
        self._phases: list[tuple[float, Phase]] = []
        """The conversation's phases still to end, each with the robot time it ends at."""

    def person_id(self, slot: int) -> int:
        """The people-perception Id of whoever fills figure slot ``slot``: their visitor's, so a slot
        filled by someone else is someone else to the bridge."""
        visitor = self.world.visitor_in_slot(slot)
        return (-1 if visitor is None else visitor) + 2

    def stage_next(self, clock: float) -> None:
        self.serial += 1
        self._on_stage()

    def start_judging(self, clock: float) -> None:
        self.judging = True

    def end(self, outcome: Outcome, clock: float, faced: int | None = None, note: str | None = None) -> None:
        if outcome is Outcome.FAULT:
            log.error("the hall's physics failed: %s", note)

    def judge_time(self, clock: float, idle_s: float, percept: Percept, seen: int | None) -> None:
        if self._phases and clock >= self._phases[0][0]:
            _, (_, then) = self._phases.pop(0)
            then()
        if self.sim.settled():  # a whole turn taken out between motions, never during one
            self.sim.wrap_base()

    def judge_terminal(self, action: Action, percept: Percept, seen: int | None, effective_at: float) -> float:
        """INTERACT greets whom the robot senses now; returns how long the conversation holds it."""
        if action is not Action.INTERACT or not self.judging:
            return 0.0
        who = self.world.visitor_in_slot(greeted(percept, seen))
        ends = effective_at  # after the words
        for phase in self.world.greet(who, self.world.time_s):
            ends += phase[0]
            self._phases.append((ends, phase))
        return ends - effective_at

    def hall_records(self) -> dict[str, Any]:
        return self.world.records()
