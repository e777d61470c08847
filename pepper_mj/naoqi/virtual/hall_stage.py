"""The virtual Pepper in a hall: one scene for the whole run, people coming and going.

In place of the stager of episodes (:mod:`pepper_mj.naoqi.virtual.staging`),
the robot stands in a :class:`~pepper_mj.hall.scene.HallScene` from the moment
the server starts: JuPedSim's people move at every physics tick, whatever the
client does. ALAnimatedSpeech.say (the bridge's INTERACT) greets the person
whose face or body the robot senses then; if they came for the robot, the
conversation that follows, and its goodbye while the person walks off, are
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
from pepper_mj.hall.scene import FAREWELL_S, HallScene, hall_config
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
        config = world.world_config()
        self.scene = HallScene(hall, (seed, 0), hall_config(hall, config.sim.hearing, config))
        self.sim = self.scene.sim
        self.judging = False
        self.serial = 0
        self._on_stage = on_stage
        self._talking: tuple[float, float | None] | None = None  # when the conversation ends; its goodbye

    def stage_next(self, clock: float) -> None:
        self.serial += 1
        self._on_stage()

    def start_judging(self, clock: float) -> None:
        self.judging = True

    def end(self, outcome: Outcome, clock: float, faced: int | None = None, note: str | None = None) -> None:
        if outcome is Outcome.FAULT:
            log.error("the hall's physics failed: %s", note)

    def judge_time(self, clock: float, idle_s: float, percept: Percept, seen: int | None) -> None:
        if self._talking is not None:
            ends, goodbye = self._talking
            if goodbye is not None and clock >= goodbye:
                self.scene.say_goodbye()
                self._talking = (ends, None)
            elif clock >= ends:
                self.scene.conversation_over()
                self._talking = None
        if self.sim.settled():  # a whole turn taken out between motions, never during one
            self.sim.wrap_base()

    def judge_terminal(self, action: Action, percept: Percept, seen: int | None, effective_at: float) -> float:
        """INTERACT greets whom the robot senses now; returns how long the conversation holds it."""
        if action is not Action.INTERACT or not self.judging:
            return 0.0
        who = self.scene.visitor_in_slot(greeted(percept, seen))
        talk = self.scene.greet(who, self.scene.time_s)
        if not talk:
            return 0.0
        self._talking = (effective_at + talk + FAREWELL_S, effective_at + talk)  # the words, the talk, goodbye
        return talk + FAREWELL_S

    def hall_records(self) -> dict[str, Any]:
        return self.scene.records()
