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
import numbers
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from pepper_mj import spec
from pepper_mj.observation import sonar_state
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


# A person's figure as fractions of stature H (build b widens torso and legs; arms sit wider with it):
# part -> (kind, z0, z1, radius, lateral offset). Capsules run vertically from z0*H to z1*H.
FIGURE = {
    "leg_l": ("capsule", 0.0, 0.47, 0.032, 0.055),
    "leg_r": ("capsule", 0.0, 0.47, 0.032, -0.055),
    "torso": ("capsule", 0.45, 0.82, 0.085, 0.0),
    "arm_l": ("capsule", 0.44, 0.81, 0.024, 0.118),
    "arm_r": ("capsule", 0.44, 0.81, 0.024, -0.118),
    "head": ("sphere", 0.93, 0.93, 0.062, 0.0),
}


@dataclass(frozen=True)
class Person:
    """A standing person; ``speaking`` makes their mouth the active sound source.

    ``facing_deg`` turns them away from looking at the robot (0 = facing it);
    ``build`` widens torso and legs (1 = average). ``waypoints`` (azimuth_deg,
    distance_m) pairs are walked in order at ``speed_mps`` from the episode's
    start (:func:`walk`), in every world.
    """

    azimuth_deg: float
    distance_m: float
    height_m: float = 1.70
    speaking: bool = False
    build: float = 1.0
    facing_deg: float = 0.0
    waypoints: tuple[tuple[float, float], ...] = ()
    speed_mps: float = 0.0

    @property
    def face_height_m(self) -> float:
        return spec.FACE_HEIGHT_FRACTION * self.height_m

    @property
    def body_height_m(self) -> float:
        return spec.BODY_HEIGHT_FRACTION * self.height_m

    @property
    def sonar_range_m(self) -> float:
        """What the front sonar measures to this person when facing them: from the sonar on the
        base's front to the front of their legs (the nearest surface at the sonar's height)."""
        return self.distance_m - spec.SONAR_FORWARD_M - leg_radius_m(self.height_m, self.build)


def leg_radius_m(height_m: float, build: float = 1.0) -> float:
    return FIGURE["leg_l"][3] * height_m * build


def axis_distance_m(sonar_range_m: float, height_m: float, build: float = 1.0) -> float:
    """How far from the robot's axis a person stands whose legs the sonar reads at ``sonar_range_m``
    (the inverse of :attr:`Person.sonar_range_m`)."""
    return sonar_range_m + spec.SONAR_FORWARD_M + leg_radius_m(height_m, build)


def bearing_point(azimuth_deg: float, distance_m: float) -> np.ndarray:
    """A floor point in the robot's start frame from a bearing (left +) and a distance."""
    az = spec.rad(azimuth_deg)
    return np.array([distance_m * math.cos(az), distance_m * math.sin(az)])


def walk(person: Person, position: np.ndarray, progress: int, dt: float) -> tuple[np.ndarray, int, float | None]:
    """``dt`` seconds of ``person`` walking their waypoints from ``position`` (a floor point of the
    start frame), ``progress`` being the next waypoint's index. Returns the new position, progress
    and heading (radians; None while there is nothing to turn to): the way they go, and past the
    last waypoint towards the robot's start position, turned by ``facing_deg``. Every world that
    moves people (MuJoCo's mocap bodies, the panorama's dots) walks them with this."""
    position = np.array(position, dtype=float)
    budget, heading = person.speed_mps * dt, None
    while budget > 1e-9 and progress < len(person.waypoints):
        gap = bearing_point(*person.waypoints[progress]) - position
        length = float(np.hypot(*gap))
        step = min(budget, length)
        if length > 1e-9:
            position += gap / length * step
            heading = math.atan2(gap[1], gap[0])
        budget -= step
        if step >= length:
            progress += 1
    if person.waypoints and progress >= len(person.waypoints):
        heading = math.atan2(-position[1], -position[0]) + spec.rad(person.facing_deg)
    return position, progress, heading


def standing_at(person: Person, position: np.ndarray, heading: float | None) -> Person:
    """``person`` as they stand at ``position`` with yaw ``heading`` (None: as they face now)."""
    azimuth = spec.deg(math.atan2(position[1], position[0]))
    facing = person.facing_deg if heading is None else spec.wrap_deg(spec.deg(heading) - azimuth - 180.0)
    return replace(person, azimuth_deg=azimuth, distance_m=float(np.hypot(*position)), facing_deg=facing)


@dataclass(frozen=True)
class Sound:
    """A sound with nobody at its source (a door, a radio)."""

    azimuth_deg: float
    distance_m: float = 2.0
    height_m: float = 1.0


@dataclass(frozen=True)
class Obstacle:
    """A box in the robot's start frame (x forward, y left, z up), MuJoCo half-sizes."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]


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
    keep_waiting: bool = False
    """Waiting does not end the episode (people walk in, sounds drop out): the robot keeps
    waiting until time runs out."""

    def task(self, base: TaskConfig) -> TaskConfig:
        """The task a world judges this scene by."""
        return replace(base, wait_ends_episode=False) if self.keep_waiting else base

    def waiting_kept(self, share: float, rng: np.random.Generator) -> Scene:
        """This scene, made to keep waiting in ``share`` of the calls (a world's
        ``keep_waiting_probability``: waiting judged as on the robot); no draw when ``share`` is 0,
        so a world without it draws what it drew before."""
        return replace(self, keep_waiting=True) if share and rng.random() < share else self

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
    close = sonar_state(person.sonar_range_m) <= DEFAULT_TASK.interaction_distance
    return Outcome.INTERACTED if close else Outcome.WATCHING


@dataclass(frozen=True)
class SamplerConfig:
    """Ranges the scenario sampler draws from (uniformly)."""

    near_range_m: tuple[float, float] = (0.55, 1.35)
    """Sonar range (see Person.sonar_range_m) within interaction range (d < 0.5 is r < 1.5 m),
    kept clear of the 1.5 m edge."""
    far_range_m: tuple[float, float] = (1.65, 2.8)
    """Sonar range beyond interaction range (past 2.5 m the sonar reads nothing)."""
    near_probability: float = 0.5
    height_m: tuple[float, float] = (1.5, 1.95)
    """Adult statures; issue scenes add children."""
    front_bearing_deg: float = 20.0
    """A person 'in front' (scenarios 2, 4) stands within this bearing."""
    off_view_deg: float = 30.0
    """Scenario 1's speaker and scenario 2's sound are at least this far from the front / person."""
    body_view_margin_deg: float = 21.0
    """|B_y - 65| stays within this (the paper's rule is mu_y +- 22; the view half-height is 21.85)."""
    crowd_probability: float = 0.0
    """Beyond the paper: an episode whose scene is not asked for is, with this probability, a random
    crowd (:func:`pepper_mj.crowds.sample_crowd`) instead of one of the paper's five scenarios."""
    walker_probability: float = 0.0
    """Beyond the paper: likewise, the share of such episodes with someone walking up to the robot
    (:func:`pepper_mj.crowds.sample_walker`), drawn before crowds."""
    close_probability: float = 0.0
    """Beyond the paper: likewise, the share with someone silent close in front, as at the tablet
    (:func:`pepper_mj.crowds.sample_at_the_tablet`), drawn after walkers and before crowds."""

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            for v in np.atleast_1d(value):
                if not math.isfinite(float(v)):
                    raise ValueError(f"SamplerConfig.{name} must be finite, got {value!r}")
        for name in ("near_range_m", "far_range_m", "height_m"):
            low, high = getattr(self, name)
            if not 0 < low <= high:
                raise ValueError(f"SamplerConfig.{name} must be 0 < low <= high, got {(low, high)}")
        for name in ("near_probability", "crowd_probability", "walker_probability", "close_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"SamplerConfig.{name} must be in [0, 1], got {getattr(self, name)}")


DEFAULT_SAMPLER = SamplerConfig()


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _bearing_outside(rng: np.random.Generator, centre: float, exclusion: float) -> float:
    """A bearing uniform on the circle except within ``exclusion`` deg of ``centre``."""
    return spec.wrap_deg(centre + float(rng.choice((-1.0, 1.0))) * float(rng.uniform(exclusion, 180.0)))


def sample_person(rng: np.random.Generator, azimuth: float, cfg: SamplerConfig, speaking: bool) -> Person:
    """A person at ``azimuth``, within or beyond interaction range, whose body the view holds at the start."""
    near = rng.random() < cfg.near_probability
    for _ in range(1000):
        height = _uniform(rng, cfg.height_m)
        sonar_range = _uniform(rng, cfg.near_range_m if near else cfg.far_range_m)
        person = Person(azimuth_deg=azimuth, distance_m=axis_distance_m(sonar_range, height), height_m=height,
                        speaking=speaking)
        if abs(panorama_body(person)[1] - spec.VIEW_REFERENCE_Y_DEG) <= cfg.body_view_margin_deg:
            return person
    raise ValueError(f"no person of height {cfg.height_m} m fits the view at the sampled distances")


PersonSampler = Callable[[np.random.Generator, float, SamplerConfig, bool], Person]


def sample_scene(
    scenario: int, rng: np.random.Generator, cfg: SamplerConfig = DEFAULT_SAMPLER,
    draw_person: PersonSampler = sample_person,
) -> Scene:
    """Draw one episode's scene for paper scenario 1..5; ``draw_person(rng, azimuth, cfg, speaking)``
    draws its people (the paper-literal sampler brings its own)."""
    if scenario == 1:
        person = draw_person(rng, _bearing_outside(rng, 0.0, cfg.off_view_deg), cfg, speaking=True)
        return Scene(people=(person,), expected=expected_outcome(person), scenario=1, target=0)
    if scenario == 2:
        person = draw_person(rng, _uniform(rng, (-cfg.front_bearing_deg, cfg.front_bearing_deg)), cfg, speaking=False)
        sound = Sound(_bearing_outside(rng, person.azimuth_deg, cfg.off_view_deg))
        return Scene(people=(person,), sounds=(sound,), expected=expected_outcome(person), scenario=2, target=0)
    if scenario == 3:
        sound = Sound(_uniform(rng, (-180.0, 180.0)))
        return Scene(sounds=(sound,), expected=Outcome.RETURNED, scenario=3)
    if scenario == 4:
        person = draw_person(rng, _uniform(rng, (-cfg.front_bearing_deg, cfg.front_bearing_deg)), cfg, speaking=False)
        return Scene(people=(person,), expected=expected_outcome(person), scenario=4, target=0)
    if scenario == 5:
        return Scene(expected=Outcome.IDLE, scenario=5)
    raise ValueError(f"unknown scenario {scenario!r}: the paper's scenarios are 1..5")


def check_scenario(value: object) -> int:
    """Validate a scenario number given by a user or an ``options`` dict."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) not in SCENARIOS:
        raise ValueError(f"unknown scenario {value!r}: the paper's scenarios are 1..5")
    return int(value)



# -- explicit scenes from plain data (reset options, scene files) ---------------------------
_PERSON_FIELDS = {
    "azimuth_deg": (None, -1e9, 1e9),
    "distance_m": (None, 0.3, 20.0),
    "height_m": (1.70, 0.5, 2.5),
    "build": (1.0, 0.5, 2.0),
    "facing_deg": (0.0, -1e9, 1e9),
    "speed_mps": (0.0, 0.0, 3.0),
}
_SOUND_FIELDS = {"azimuth_deg": (None, -1e9, 1e9), "distance_m": (2.0, 0.3, 20.0), "height_m": (1.0, 0.0, 3.0)}


def _number(value: object, where: str, low: float, high: float) -> float:
    """A finite number (numpy's scalars too) within [low, high]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{where} must be within [{low:g}, {high:g}], got {value!r}")
    return float(value)  # type: ignore[arg-type]


def _fields(entry: object, where: str, fields: dict, extra: tuple[str, ...] = ()) -> dict:
    if not isinstance(entry, dict):
        raise ValueError(f"{where} must be a table of keys, got {entry!r}")
    unknown = set(entry) - set(fields) - set(extra)
    if unknown:
        raise ValueError(f"{where}: unknown key {sorted(unknown)[0]!r} (known: {', '.join([*fields, *extra])})")
    values = {}
    for key, (default, low, high) in fields.items():
        if key not in entry:
            if default is None:
                raise ValueError(f"{where}.{key} is required")
            values[key] = default
        else:
            values[key] = _number(entry[key], f"{where}.{key}", low, high)
    return values


def _vector(value: object, where: str, positive: bool) -> tuple[float, float, float]:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ValueError(f"{where} must be three numbers, got {value!r}")
    low = 1e-3 if positive else -1e3
    return tuple(_number(v, f"{where}[{i}]", low, 1e3) for i, v in enumerate(value))  # type: ignore[return-value]


def scene_from_dict(spec_: dict, where: str = "scene") -> Scene:
    """Validate and build a :class:`Scene`; errors name the key at fault.

    ``{"people": [{"azimuth_deg", "distance_m", "height_m"?, "speaking"?, "build"?, "facing_deg"?}],
    "sounds": [{"azimuth_deg", "distance_m"?, "height_m"?}], "obstacles": [{"center": [x, y, z],
    "size": [hx, hy, hz]}], "expected"?: outcome}`` with azimuths relative to the robot's start
    heading (positive left) and obstacles in its start frame (x forward, y left, z up).
    """
    if not isinstance(spec_, dict):
        raise ValueError(f"{where} must be a table, got {type(spec_).__name__}")
    unknown = set(spec_) - {"people", "sounds", "obstacles", "expected", "target"}
    if unknown:
        known = "people, sounds, obstacles, expected, target"
        raise ValueError(f"{where}: unknown key {sorted(unknown)[0]!r} (known: {known})")
    lists = {}
    limits = {"people": spec.MAX_PEOPLE, "sounds": spec.MAX_SOUNDS, "obstacles": spec.MAX_OBSTACLES}
    for key, most in limits.items():
        value = spec_.get(key, [])
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{where}.{key} must be a list, got {value!r}")
        if len(value) > most:
            raise ValueError(f"{where}.{key}: a scene holds at most {most} {key} (the MuJoCo scene's slots), "
                             f"got {len(value)}")
        lists[key] = value
    people = []
    for i, entry in enumerate(lists["people"]):
        values = _fields(entry, f"{where}.people[{i}]", _PERSON_FIELDS, ("speaking", "waypoints"))
        speaking = entry.get("speaking", False)
        if not isinstance(speaking, bool):
            raise ValueError(f"{where}.people[{i}].speaking must be true or false, got {speaking!r}")
        waypoints = entry.get("waypoints", [])
        if not isinstance(waypoints, (list, tuple)):
            raise ValueError(f"{where}.people[{i}].waypoints must be a list of [azimuth_deg, distance_m]")
        points = []
        for j, point in enumerate(waypoints):
            at = f"{where}.people[{i}].waypoints[{j}]"
            if not isinstance(point, (list, tuple)) or len(point) != 2:
                raise ValueError(f"{at} must be [azimuth_deg, distance_m], got {point!r}")
            points.append((_number(point[0], at + "[0]", -1e9, 1e9), _number(point[1], at + "[1]", 0.3, 20.0)))
        if points and values["speed_mps"] <= 0:
            raise ValueError(f"{where}.people[{i}].speed_mps must be positive for a person with waypoints")
        people.append(Person(speaking=speaking, waypoints=tuple(points), **values))
    sounds = [Sound(**_fields(e, f"{where}.sounds[{i}]", _SOUND_FIELDS)) for i, e in enumerate(lists["sounds"])]
    obstacles = []
    for i, entry in enumerate(lists["obstacles"]):
        if not isinstance(entry, dict) or set(entry) != {"center", "size"}:
            raise ValueError(f"{where}.obstacles[{i}] needs exactly the keys 'center' and 'size', got {entry!r}")
        obstacles.append(Obstacle(_vector(entry["center"], f"{where}.obstacles[{i}].center", False),
                                  _vector(entry["size"], f"{where}.obstacles[{i}].size", True)))
    scene = Scene(people=tuple(people), sounds=tuple(sounds), obstacles=tuple(obstacles))
    target, expected = who_to_greet(scene)
    if "target" in spec_:
        target = _target(spec_["target"], len(people), where)
        if "expected" not in spec_:
            expected = expected_outcome(people[target]) if target is not None else expected
    if "expected" in spec_:
        names = {o.value: o for o in (Outcome.INTERACTED, Outcome.WATCHING, Outcome.RETURNED, Outcome.IDLE)}
        if not isinstance(spec_["expected"], str) or spec_["expected"] not in names:
            raise ValueError(f"{where}.expected must be one of {', '.join(names)}, got {spec_['expected']!r}")
        expected = names[spec_["expected"]]
        if expected in (Outcome.RETURNED, Outcome.IDLE) and "target" not in spec_:
            target = None  # a return or a wait concerns nobody
    return Scene(scene.people, scene.sounds, scene.obstacles, expected=expected, scenario=0, target=target)


def _target(value: object, people: int, where: str) -> int | None:
    """A scene's ``target``: the index of one of its people (or ``false`` for nobody)."""
    if value is False:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{where}.target must be a person index (0 for the first), got {value!r}")
    if people == 0:
        raise ValueError(f"{where}.target names person {value}, but the scene has no people")
    if not 0 <= int(value) < people:
        raise ValueError(f"{where}.target must be a person index 0..{people - 1}, got {value!r}")
    return int(value)


def in_view_at_start(person: Person) -> bool:
    """The robot can see this person from where it stands: within the camera's width of its start
    heading, and facing it closely enough for a face detector (a turned back shows no face)."""
    return (
        abs(spec.wrap_deg(person.azimuth_deg)) <= spec.VIEW_WIDTH_DEG / 2
        and abs(spec.wrap_deg(person.facing_deg)) <= spec.FACE_DETECTION_MAX_TURN_DEG
    )


def who_to_greet(scene: Scene) -> tuple[int | None, Outcome]:
    """The one written who-to-greet rule (docs/paper-interpretation.md): the person an episode
    concerns and the outcome it calls for.

    1. Someone speaking comes first: they are calling for the robot.
    2. Otherwise the nearest person the robot can see from where it stands (``in_view_at_start``).
    3. That person is greeted (INTERACT) within the interaction range and watched (WAIT while
       centred) beyond it.
    4. With nobody to attend, a sound with nobody at it means return (RESET), and nothing at all
       means wait.
    """
    for i, person in enumerate(scene.people):
        if person.speaking:
            return i, expected_outcome(person)
    seen = [i for i, person in enumerate(scene.people) if in_view_at_start(person)]
    if seen:
        nearest = min(seen, key=lambda i: scene.people[i].distance_m)
        return nearest, expected_outcome(scene.people[nearest])
    return None, Outcome.RETURNED if scene.sounds else Outcome.IDLE
