"""The paper's five scenarios (Section III.C) as declarative scenes, and their sampler.

A :class:`Scene` says what is physically there: people (bearing from the
robot's start heading, positive left; distance to their vertical axis;
stature), sound sources, and which :class:`~pepper_mj.task.Outcome` the robot
should end with. Both worlds build from the same scene: the panorama projects
it to angles, the MuJoCo world places bodies.

The sampler follows the paper's generation (Section IV.B.2) and its rules:
a person's body is inside the view when the robot faces them (B_y within
mu_y +- 22), the face sits above the body within 2 deg in x, and a person who
is present with a sound is aligned with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pepper_mj import spec
from pepper_mj.observation import sonar_state
from pepper_mj.task import DEFAULT_TASK, Outcome

SCENARIOS = (1, 2, 3, 4, 5)
SCENARIO_NAMES = {
    1: "sound with a person present",
    2: "sound but person in front",
    3: "sound but no person at the source",
    4: "no sound but person in front",
    5: "no sound and no person",
}


@dataclass(frozen=True)
class Person:
    """A standing person; ``speaking`` makes their mouth the active sound source."""

    azimuth_deg: float
    distance_m: float
    height_m: float = 1.70
    speaking: bool = False

    @property
    def face_height_m(self) -> float:
        return spec.FACE_HEIGHT_FRACTION * self.height_m

    @property
    def body_height_m(self) -> float:
        return spec.BODY_HEIGHT_FRACTION * self.height_m


@dataclass(frozen=True)
class Sound:
    """A sound with nobody at its source (a door, a radio)."""

    azimuth_deg: float
    distance_m: float = 2.0


@dataclass(frozen=True)
class Scene:
    """What is around the robot at the start of an episode."""

    people: tuple[Person, ...] = ()
    sounds: tuple[Sound, ...] = ()
    expected: Outcome = Outcome.IDLE
    scenario: int = 0  # 1..5 for the paper's scenarios, 0 for any other scene

    @property
    def sound_azimuth_deg(self) -> float | None:
        """Bearing of the active sound source: a speaking person first, else the first sound."""
        for person in self.people:
            if person.speaking:
                return person.azimuth_deg
        return self.sounds[0].azimuth_deg if self.sounds else None


def elevation_deg(target_height_m: float, distance_m: float, eye_height_m: float = spec.CAMERA_HEIGHT_M) -> float:
    """Elevation of a point seen from the camera at the robot's axis (positive up)."""
    return math.degrees(math.atan2(target_height_m - eye_height_m, distance_m))


def panorama_face(person: Person) -> tuple[float, float]:
    """(F_x, F_y): the face on the paper's 360 x 135 panorama, x = bearing."""
    return person.azimuth_deg, spec.VIEW_REFERENCE_Y_DEG + elevation_deg(person.face_height_m, person.distance_m)


def panorama_body(person: Person) -> tuple[float, float]:
    """(B_x, B_y): the body centre on the panorama."""
    return person.azimuth_deg, spec.VIEW_REFERENCE_Y_DEG + elevation_deg(person.body_height_m, person.distance_m)


def expected_outcome(person: Person) -> Outcome:
    """Interact with a person within range, keep watching one beyond it."""
    close = sonar_state(person.distance_m) <= DEFAULT_TASK.interaction_distance
    return Outcome.INTERACTED if close else Outcome.WATCHING


@dataclass(frozen=True)
class SamplerConfig:
    """Ranges the scenario sampler draws from (uniformly)."""

    near_distance_m: tuple[float, float] = (0.8, 1.4)
    """Within interaction range (d < 0.5 is r < 1.5 m), kept clear of the 1.5 m edge."""
    far_distance_m: tuple[float, float] = (1.6, 3.0)
    """Beyond interaction range."""
    near_probability: float = 0.5
    height_m: tuple[float, float] = (1.5, 1.95)
    """Adult statures; issue scenes add children."""
    front_bearing_deg: float = 20.0
    """A person 'in front' (scenarios 2, 4) stands within this bearing."""
    off_view_deg: float = 30.0
    """Scenario 1's speaker and scenario 2's sound are at least this far from the front / person."""
    body_view_margin_deg: float = 21.0
    """|B_y - 65| stays within this (the paper's rule is mu_y +- 22; the view half-height is 21.85)."""

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            for v in np.atleast_1d(value):
                if not math.isfinite(float(v)):
                    raise ValueError(f"SamplerConfig.{name} must be finite, got {value!r}")
        for name in ("near_distance_m", "far_distance_m", "height_m"):
            low, high = getattr(self, name)
            if not 0 < low <= high:
                raise ValueError(f"SamplerConfig.{name} must be 0 < low <= high, got {(low, high)}")
        if not 0.0 <= self.near_probability <= 1.0:
            raise ValueError(f"SamplerConfig.near_probability must be in [0, 1], got {self.near_probability}")


DEFAULT_SAMPLER = SamplerConfig()


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _bearing_outside(rng: np.random.Generator, centre: float, exclusion: float) -> float:
    """A bearing uniform on the circle except within ``exclusion`` deg of ``centre``."""
    return spec.wrap_deg(centre + float(rng.choice((-1.0, 1.0))) * float(rng.uniform(exclusion, 180.0)))


def _person(rng: np.random.Generator, azimuth: float, cfg: SamplerConfig, speaking: bool) -> Person:
    near = rng.random() < cfg.near_probability
    for _ in range(1000):
        person = Person(
            azimuth_deg=azimuth,
            distance_m=_uniform(rng, cfg.near_distance_m if near else cfg.far_distance_m),
            height_m=_uniform(rng, cfg.height_m),
            speaking=speaking,
        )
        if abs(panorama_body(person)[1] - spec.VIEW_REFERENCE_Y_DEG) <= cfg.body_view_margin_deg:
            return person
    raise ValueError(f"no person of height {cfg.height_m} m fits the view at the sampled distances")


def sample_scene(scenario: int, rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER) -> Scene:
    """Draw one episode's scene for paper scenario 1..5."""
    if scenario == 1:
        person = _person(rng, _bearing_outside(rng, 0.0, cfg.off_view_deg), cfg, speaking=True)
        return Scene(people=(person,), expected=expected_outcome(person), scenario=1)
    if scenario == 2:
        person = _person(rng, _uniform(rng, (-cfg.front_bearing_deg, cfg.front_bearing_deg)), cfg, speaking=False)
        sound = Sound(_bearing_outside(rng, person.azimuth_deg, cfg.off_view_deg))
        return Scene(people=(person,), sounds=(sound,), expected=expected_outcome(person), scenario=2)
    if scenario == 3:
        sound = Sound(_uniform(rng, (-180.0, 180.0)))
        return Scene(sounds=(sound,), expected=Outcome.RETURNED, scenario=3)
    if scenario == 4:
        person = _person(rng, _uniform(rng, (-cfg.front_bearing_deg, cfg.front_bearing_deg)), cfg, speaking=False)
        return Scene(people=(person,), expected=expected_outcome(person), scenario=4)
    if scenario == 5:
        return Scene(expected=Outcome.IDLE, scenario=5)
    raise ValueError(f"unknown scenario {scenario!r}: the paper's scenarios are 1..5")


def check_scenario(value: object) -> int:
    """Validate a scenario number given by a user or an ``options`` dict."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) not in SCENARIOS:
        raise ValueError(f"unknown scenario {value!r}: the paper's scenarios are 1..5")
    return int(value)

