"""Who comes into a hall, by kind, and where each person is in their stay (docs/hall-files.md)."""

from __future__ import annotations

from enum import StrEnum


class Kind(StrEnum):
    """Who comes into a hall (docs/hall-files.md says what each one does); a traffic table's keys."""

    PASSER_BY = "passer_by"
    VISITOR = "visitor"
    CALLER = "caller"
    CHILD = "child"
    SEATED = "seated"


KINDS = tuple(Kind)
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
    LEAVING = "leaving"
    """On their way to an exit."""
    GONE = "gone"


WANTING = frozenset({State.WAITING, State.CALLING, State.APPROACHING})
"""The states of one who wants the robot (once they have stopped or called)."""
STANDING = (State.WAITING, State.CALLING, State.TALKING, State.SEATED, State.QUEUED)
"""The states of one who stands still: for the robot, in its line, or on a seat."""
