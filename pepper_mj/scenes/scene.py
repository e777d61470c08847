"""A scene (what is around the robot at the start of an episode) and the who-to-greet rule.

A :class:`Scene` says what is physically there and which
:class:`~pepper_mj.task.Outcome` the robot should end with, and for whom. Both
worlds build from the same scene: the panorama projects it to angles, the
MuJoCo world places bodies. :func:`first_to_greet` is the one written rule that
names whom the robot is to greet, :func:`who_to_greet` it applied to a scene
(docs/paper-interpretation.md); a hall's moments apply it too.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from pepper_mj import pepper
from pepper_mj.hearing.room import Room
from pepper_mj.observation import sonar_state
from pepper_mj.scenes.people import Obstacle, Person, Sound
from pepper_mj.sensors import SoundModel
from pepper_mj.task import DEFAULT_TASK, Outcome, TaskConfig

SCENARIOS = (1, 2, 3, 4, 5)
SCENARIO_NAMES = {
    1: "sound with a person present",
    2: "sound but person in front",
    3: "sound but no person at the source",
    4: "no sound but person in front",
    5: "no sound and no person",
}


class PanoramaPoints(NamedTuple):
    """A person drawn as the paper draws panorama points (:mod:`pepper_mj.scenes.literal`): face and
    body heights on the 0..135 scale, and how far the face's x is off the body's."""

    face_y: float
    body_y: float
    face_dx: float


@dataclass(frozen=True)
class Scene:
    """What is around the robot at the start of an episode."""

    people: tuple[Person, ...] = ()
    sounds: tuple[Sound, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    expected: Outcome = Outcome.IDLE
    scenario: int = 0  # 1..5 for the paper's scenarios, 0 for any other scene
    target: int | None = None
    """Index of the person the episode concerns (who must be greeted or watched); None for a
    return or a wait. :func:`who_to_greet` gives it unless a scene names it."""
    sound: SoundModel | None = None
    """The sound localiser's errors in this scene (None: the world's own); the MuJoCo world and
    the virtual robot use it, the panorama keeps its exact (or configured) bearing."""
    room: Room | None = None
    """The room the scene stands in, for acoustic hearing (None: the world's own)."""
    keep_waiting: bool = False
    """Waiting does not end the episode (people walk in, sounds drop out): the robot keeps
    waiting until time runs out."""
    points: tuple[PanoramaPoints, ...] | None = None
    """The people as panorama points drawn by the paper's rules (one per person), instead of their
    figures; only the panorama can show such a scene."""

    def task(self, base: TaskConfig) -> TaskConfig:
        """The task a world judges this scene by."""
        return replace(base, wait_ends_episode=False) if self.keep_waiting else base

    def outside(self, room: Room) -> str | None:
        """Who or what of this scene stands outside ``room`` (or within a wall of it), said in a line;
        None when everything is inside."""
        places = [(f"person {i}", p.azimuth_deg, p.distance_m) for i, p in enumerate(self.people)]
        places += [(f"sound {i}", s.azimuth_deg, s.distance_m) for i, s in enumerate(self.sounds)]
        for name, azimuth, distance in places:
            if not room.holds(azimuth, distance):
                size = " x ".join(f"{v:g}" for v in room.size_m or ())
                return f"{name} ({distance:g} m at {azimuth:g} deg) stands outside the {size} m room"
        return None

    @property
    def sound_is_voice(self) -> bool:
        """The active sound source is someone speaking (a voice), not a noise."""
        return any(person.speaking for person in self.people)

    @property
    def sound_azimuth_deg(self) -> float | None:
        """Bearing of the active sound source: a speaking person first, else the first sound."""
        for person in self.people:
            if person.speaking:
                return person.azimuth_deg
        return self.sounds[0].azimuth_deg if self.sounds else None


def check_scenario(value: object) -> int:
    """Validate a scenario number given by a user or an ``options`` dict."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) not in SCENARIOS:
        raise ValueError(f"unknown scenario {value!r}: the paper's scenarios are 1..5")
    return int(value)


def expected_outcome(person: Person) -> Outcome:
    """Interact with a person within range, keep watching one beyond it."""
    close = sonar_state(person.sonar_range_m) <= DEFAULT_TASK.interaction_distance
    return Outcome.INTERACTED if close else Outcome.WATCHING


def in_view_at_start(person: Person) -> bool:
    """The robot can see this person from where it stands: within the camera's width of its start
    heading, and facing it closely enough for a face detector (a turned back shows no face)."""
    return (
        abs(pepper.wrap_deg(person.azimuth_deg)) <= pepper.VIEW_WIDTH_DEG / 2
        and abs(pepper.wrap_deg(person.facing_deg)) <= pepper.FACE_DETECTION_MAX_TURN_DEG
    )


def first_to_greet(tiers: Iterable[Iterable[tuple[Hashable, Person]]]) -> tuple[Hashable, Outcome] | None:
    """The who-to-greet rule's choice (docs/paper-interpretation.md), for a scene and a hall alike: the
    first person of the first tier that holds anyone, greeted (INTERACT) within the interaction range
    and watched (WAIT while centred) beyond it; None when nobody is in any tier.

    The tiers come in priority order, each nearest first, each person as (who, where they stand): those
    calling the robot first, then those it is to attend (in a scene, the people it can see from where
    it stands; in a hall, those waiting in front of it, then those who come to wait there)."""
    for tier in tiers:
        for who, person in tier:
            return who, expected_outcome(person)
    return None


def who_to_greet(scene: Scene) -> tuple[int | None, Outcome]:
    """The person an episode concerns and the outcome it calls for, by :func:`first_to_greet`:

    1. Someone speaking comes first: they are calling for the robot.
    2. Otherwise the nearest person the robot can see from where it stands (``in_view_at_start``).
    3. That person is greeted (INTERACT) within the interaction range and watched (WAIT while
       centred) beyond it.
    4. With nobody to attend, a sound with nobody at it means return (RESET), and nothing at all
       means wait.
    """
    people = list(enumerate(scene.people))
    callers = sorted(((i, p) for i, p in people if p.speaking), key=lambda ip: ip[1].distance_m)
    seen = sorted(((i, p) for i, p in people if in_view_at_start(p)), key=lambda ip: ip[1].distance_m)
    chosen = first_to_greet([callers, seen])
    if chosen is not None:
        return chosen  # type: ignore[return-value]
    return None, Outcome.RETURNED if scene.sounds else Outcome.IDLE
