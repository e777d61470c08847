"""What stands around the robot: people, sounds with nobody at them, obstacles, and a person's figure.

Bearings are from the robot's start heading (positive left), distances to a
person's vertical axis. A person's figure (legs, torso, arms, head) scales with
stature and build; the MuJoCo world builds it from :data:`FIGURE`, the sonar
reads the front of the legs (:attr:`Person.sonar_range_m`), and the panorama
projects the face and the body centre (:mod:`pepper_mj.scenes.projection`).
"""

from __future__ import annotations

from dataclasses import dataclass

from pepper_mj import pepper, settings

knob = settings.knob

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
    start (:func:`pepper_mj.scenes.walking.walk`), in every world.
    """

    azimuth_deg: float = knob(low=-1e9, high=1e9)
    distance_m: float = knob(low=0.3, high=20.0)
    height_m: float = knob(1.70, low=0.5, high=2.5)
    speaking: bool = False
    build: float = knob(1.0, low=0.5, high=2.0)
    facing_deg: float = knob(0.0, low=-1e9, high=1e9)
    waypoints: tuple[tuple[float, float], ...] = ()
    """Each (azimuth_deg, distance_m) as bounded as the person's own."""
    speed_mps: float = knob(0.0, low=0.0, high=3.0)

    @property
    def face_height_m(self) -> float:
        return pepper.FACE_HEIGHT_FRACTION * self.height_m

    @property
    def body_height_m(self) -> float:
        return pepper.BODY_HEIGHT_FRACTION * self.height_m

    @property
    def sonar_range_m(self) -> float:
        """What the front sonar measures to this person when facing them: from the sonar on the
        base's front to the front of their legs (the nearest surface at the sonar's height)."""
        return self.distance_m - pepper.SONAR_FORWARD_M - leg_radius_m(self.height_m, self.build)


def leg_radius_m(height_m: float, build: float = 1.0) -> float:
    return FIGURE["leg_l"][3] * height_m * build


def axis_distance_m(sonar_range_m: float, height_m: float, build: float = 1.0) -> float:
    """How far from the robot's axis a person stands whose legs the sonar reads at ``sonar_range_m``
    (the inverse of :attr:`Person.sonar_range_m`)."""
    return sonar_range_m + pepper.SONAR_FORWARD_M + leg_radius_m(height_m, build)


@dataclass(frozen=True)
class Sound:
    """A sound with nobody at its source (a door, a radio)."""

    azimuth_deg: float = knob(low=-1e9, high=1e9)
    distance_m: float = knob(2.0, low=0.3, high=20.0)
    height_m: float = knob(1.0, low=0.0, high=3.0)


@dataclass(frozen=True)
class Obstacle:
    """A box in the robot's start frame (x forward, y left, z up), MuJoCo half-sizes."""

    center: tuple[float, float, float] = knob(low=-1e3, high=1e3)
    size: tuple[float, float, float] = knob(low=1e-3, high=1e3)
