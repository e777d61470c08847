"""Who comes into a hall, by kind, and where each person is in their stay (docs/hall-files.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

Point = tuple[float, float]


class Kind(StrEnum):
    """Who comes into a hall (docs/hall-files.md says what each one does); a traffic table's keys."""

    PASSER_BY = "passer_by"
    VISITOR = "visitor"
    CALLER = "caller"
    CHILD = "child"
    SEATED = "seated"
    RECORDED = "recorded"
    """Someone of a recording, moving as recorded (docs/hall-files.md, "Recorded people")."""


KINDS = (Kind.PASSER_BY, Kind.VISITOR, Kind.CALLER, Kind.CHILD, Kind.SEATED)
"""The kinds a hall's traffic brings in by its shares."""
BODY_RADIUS_M = 0.2
"""A person's radius on the floor (JuPedSim's walkers, and how near a recorded person may pass Pepper)."""
ADULT_STATURE_M = (1.55, 1.90)
"""Adults' statures, drawn uniformly (the halls' visitors and the recordings' people)."""
CHILD_STATURE_M = (1.0, 1.35)
COMING = frozenset({Kind.VISITOR, Kind.CHILD, Kind.CALLER})
"""The kinds that come for the robot."""


class State(StrEnum):
    """Where a person is in their stay (docs/hall-files.md)."""

    WALKING = "walking"
    """To their place (where they stand, call or sit)."""
    QUEUEING = "queueing"
    """To the line."""
    QUEUED = "queued"
    """In the line, waiting their turn."""
    WAITING = "waiting"
    """Stopped in front of the robot, facing it: they want it."""
    CALLING = "calling"
    """Calling the robot from where they stand: they want it."""
    APPROACHING = "approaching"
    """A caller the robot faced, walking up to it."""
    TALKING = "talking"
    """Greeted, in conversation with the robot."""
    SEATED = "seated"
    PAUSED = "paused"
    """A passer-by standing a while on their way, away from the robot."""
    LEAVING = "leaving"
    """On their way to an exit."""
    GONE = "gone"


WANTING = frozenset({State.WAITING, State.CALLING, State.APPROACHING})
"""The states of one who wants the robot (once they have stopped or called)."""
STANDING = (State.WAITING, State.CALLING, State.TALKING, State.SEATED, State.QUEUED)
"""The states of one who stands still: for the robot, in its line, or on a seat."""


@dataclass
class Visitor:
    """One person's stay in the hall, as the owner's figures need it (times in robot seconds)."""

    id: int
    kind: Kind
    entered_s: float
    height_m: float
    build: float
    patience_s: float
    exit: int
    state: State = State.WALKING
    queued_s: float | None = None
    """When they joined the line (None: they never waited their turn)."""
    wanted_s: float | None = None
    """When they started wanting the robot: stopped in front of it, or first called."""
    greeted_s: list[float] = field(default_factory=list)
    left_s: float | None = None
    spot: Point | None = None
    set_off_s: float = 0.0
    """When they set off for their place (someone who cannot reach it gives up)."""
    until_s: float = math.inf
    """When a seated visitor gets up."""
    position: Point = (0.0, 0.0)
    """Where they stand on the floor, as of the last tick."""
    speaking: bool = False
    next_burst_s: float = 0.0
    agent: int = -1
    heading: float = 0.0
    waited_s: float = 0.0
    """How long they have waited for the robot while it was free (what their patience counts)."""
    response_s: float = 0.0
    """How long the robot, free, took to greet them: their waiting, calling and walking up while it
    talked to nobody else."""
    stay_s: float = 0.0
    """How long a seated visitor sits, and which way they face."""
    seat_heading: float = 0.0
    track: int | None = None
    """A recorded person's id in the recording (None: one of JuPedSim's)."""
    following: bool = False
    """A recorded person still moving as recorded (until they answer a greeting)."""
    closest_m: float = math.inf
    """A recorded person's closest approach to Pepper's station."""
    bothered: int = 0
    """How often a recorded person was greeted while not wanting the robot."""

    def record(self, offset_s: float = 0.0) -> dict[str, Any]:
        """Their stay, on a clock starting at ``offset_s``."""
        def at(t: float | None) -> float | None:
            return None if t is None else round(t + offset_s, 2)

        stay = {"id": self.id, "kind": self.kind.value, "entered_s": at(self.entered_s), "queued_s": at(self.queued_s),
                "wanted_s": at(self.wanted_s), "greeted_s": [at(t) for t in self.greeted_s],
                "response_s": round(self.response_s, 2), "left_s": at(self.left_s)}
        if self.track is not None:
            stay |= {"track": self.track, "closest_m": round(self.closest_m, 2), "bothered": self.bothered}
        return stay
