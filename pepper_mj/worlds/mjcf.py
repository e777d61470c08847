"""The MJCF model: Pepper (scene.xml) plus slots for people, sound sources and obstacles.

The model is compiled once per environment (``build_model``) with a fixed
number of slots, each a mocap body; ``SceneSlots.apply`` places a
:class:`~pepper_mj.scenes.scene.Scene` into them at reset by moving the bodies
and resizing their primitive geoms, so the same model, data and renderer
serve every episode. Unused slots are parked far below the floor.

People are capsule-and-sphere figures (legs, torso, arms, head) scaled by
stature and build, with sites for the face centre, body centre and mouth.
Everything a sensor ray may hit (people, obstacles) is in geom group 0; the
floor and the sound-source markers are in group 1 and the robot in groups 2-3,
so sonar and occlusion rays, which look at group 0 only, never see them.
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from pepper_mj import pepper
from pepper_mj.scenes.people import FIGURE, Obstacle, Person
from pepper_mj.scenes.scene import Scene
from pepper_mj.scenes.walking import walk

PARKED = np.array([0.0, 0.0, -50.0])
RAY_GROUPS = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # sensor rays see group 0 only
MAX_PEOPLE, MAX_SOUNDS, MAX_OBSTACLES = pepper.MAX_PEOPLE, pepper.MAX_SOUNDS, pepper.MAX_OBSTACLES
SHIRTS = ((0.75, 0.25, 0.2, 1), (0.2, 0.45, 0.75, 1), (0.3, 0.6, 0.35, 1), (0.6, 0.45, 0.7, 1))
SKIN = (0.87, 0.72, 0.6, 1)
TROUSERS = (0.22, 0.22, 0.28, 1)

def asset_dir() -> Path:
    """The MJCF folder: inside the package in an installed wheel, ``assets/pepper_mjcf`` at the top
    of a checkout (and of an editable install)."""
    package = Path(str(resources.files("pepper_mj")))
    for folder in (package / "assets" / "pepper_mjcf", package.parent / "assets" / "pepper_mjcf"):
        if (folder / "scene.xml").is_file():
            return folder
    raise FileNotFoundError(f"the Pepper MJCF folder is missing: looked in {package / 'assets'} and "
                            f"{package.parent / 'assets'} (reinstall pepper_mj)")


def build_model() -> mujoco.MjModel:
    """scene.xml with the people, sound and obstacle slots: a copy of the model compiled once per
    process (a copy takes about 1 ms, a compile about 25 ms; a lockstep evaluation builds 200)."""
    return copy.copy(_compiled_model())


@functools.cache
def _compiled_model() -> mujoco.MjModel:
    scene = mujoco.MjSpec.from_file(str(asset_dir() / "scene.xml"))
    world = scene.worldbody
    for i in range(MAX_PEOPLE):
        body = world.add_body(name=f"person{i}", mocap=True, pos=PARKED)
        for part, (kind, *_rest) in FIGURE.items():
            colour = SKIN if part == "head" else TROUSERS if part.startswith("leg") else SHIRTS[i % len(SHIRTS)]
            body.add_geom(
                name=f"person{i}_{part}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE if kind == "sphere" else mujoco.mjtGeom.mjGEOM_CAPSULE,
                size=[0.1, 0.1, 0.0],
                rgba=colour,
                contype=0,
                conaffinity=0,
                group=0,
            )
        for site in ("face", "body", "mouth"):
            body.add_site(name=f"person{i}_{site}", size=[0.02, 0, 0], rgba=[1, 0, 0, 0.5], group=5)
    for i in range(MAX_SOUNDS):
        body = world.add_body(name=f"sound{i}", mocap=True, pos=PARKED)
        body.add_geom(name=f"sound{i}_marker", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.05],
                      rgba=[0.95, 0.8, 0.1, 1], contype=0, conaffinity=0, group=1)
        body.add_site(name=f"sound{i}_mouth", size=[0.02, 0, 0], group=5)
    for i in range(MAX_OBSTACLES):
        body = world.add_body(name=f"obstacle{i}", mocap=True, pos=PARKED)
        body.add_geom(name=f"obstacle{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1],
                      rgba=[0.55, 0.4, 0.3, 1], contype=0, conaffinity=0, group=0)
    return scene.compile()


def yaw_quat(yaw_rad: float) -> np.ndarray:
    return np.array([math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)])


@dataclass
class PersonSlot:
    body: int
    mocap: int
    geoms: dict[str, int]
    face_site: int
    body_site: int
    mouth_site: int


class SceneSlots:
    """Indices of the slots in a compiled model, and the code that fills them."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.people = []
        for i in range(MAX_PEOPLE):
            body = model.body(f"person{i}").id
            self.people.append(
                PersonSlot(
                    body=body,
                    mocap=int(model.body_mocapid[body]),
                    geoms={part: model.geom(f"person{i}_{part}").id for part in FIGURE},
                    face_site=model.site(f"person{i}_face").id,
                    body_site=model.site(f"person{i}_body").id,
                    mouth_site=model.site(f"person{i}_mouth").id,
                )
            )
        self.sounds = [
            (int(model.body_mocapid[model.body(f"sound{i}").id]), model.site(f"sound{i}_mouth").id)
            for i in range(MAX_SOUNDS)
        ]
        self.obstacles = [
            (int(model.body_mocapid[model.body(f"obstacle{i}").id]), model.geom(f"obstacle{i}").id)
            for i in range(MAX_OBSTACLES)
        ]
        # the compiler marked frames it saw at their body's origin as "same frame" and would skip
        # their offsets; the slots move their geoms and sites at reset, so clear the marks
        for slot in self.people:
            model.geom_sameframe[list(slot.geoms.values())] = 0
            model.site_sameframe[[slot.face_site, slot.body_site, slot.mouth_site]] = 0

    def apply(self, scene: Scene, data: mujoco.MjData) -> None:
        """Place ``scene`` (people, sounds, obstacles) into the slots; the rest are parked."""
        if len(scene.people) > MAX_PEOPLE or len(scene.sounds) > MAX_SOUNDS or len(scene.obstacles) > MAX_OBSTACLES:
            raise ValueError(
                f"a MuJoCo scene holds at most {MAX_PEOPLE} people, {MAX_SOUNDS} sounds and "
                f"{MAX_OBSTACLES} obstacles"
            )
        for i, slot in enumerate(self.people):
            if i < len(scene.people):
                self._shape_person(slot, scene.people[i])
                place_person(data, slot, scene.people[i].azimuth_deg, scene.people[i].distance_m,
                             scene.people[i].facing_deg)
            else:
                data.mocap_pos[slot.mocap] = PARKED
        for i, (mocap, _) in enumerate(self.sounds):
            if i < len(scene.sounds):
                s = scene.sounds[i]
                az = pepper.rad(s.azimuth_deg)
                data.mocap_pos[mocap] = (s.distance_m * math.cos(az), s.distance_m * math.sin(az), s.height_m)
            else:
                data.mocap_pos[mocap] = PARKED
        for i, (mocap, geom) in enumerate(self.obstacles):
            if i < len(scene.obstacles):
                self._shape_obstacle(geom, scene.obstacles[i])
                data.mocap_pos[mocap] = scene.obstacles[i].center
            else:
                data.mocap_pos[mocap] = PARKED

    def show(self, people: tuple[Person, ...], data: mujoco.MjData, reshaped: Sequence[bool]) -> None:
        """Place ``people`` in the first slots as they stand now, park the rest: a crowd moved tick by
        tick (``reshaped[i]``: slot i holds someone new, whose figure it takes)."""
        for i, slot in enumerate(self.people):
            if i < len(people):
                if reshaped[i]:
                    self._shape_person(slot, people[i])
                place_person(data, slot, people[i].azimuth_deg, people[i].distance_m, people[i].facing_deg)
            else:
                data.mocap_pos[slot.mocap] = PARKED

    def _shape_person(self, slot: PersonSlot, person: Person) -> None:
        m, height, build = self.model, person.height_m, person.build
        for part, (kind, z0, z1, radius, y) in FIGURE.items():
            g = slot.geoms[part]
            r = radius * height * (build if part in ("torso", "leg_l", "leg_r") else 1.0)
            if kind == "sphere":
                m.geom_pos[g] = (0.0, 0.0, z0 * height)
                m.geom_size[g] = (r, 0.0, 0.0)
                half = np.array([r, r, r])
            else:
                half_length = max(0.5 * (z1 - z0) * height - r, 1e-3)
                lateral = y * height * build if part.startswith("arm") else y * height
                m.geom_pos[g] = (0.0, lateral, 0.5 * (z0 + z1) * height)
                m.geom_size[g] = (r, half_length, 0.0)
                half = np.array([r, r, r + half_length])
            m.geom_rbound[g] = float(np.linalg.norm(half)) if kind != "sphere" else r
            m.geom_aabb[g] = (0.0, 0.0, 0.0, *half)
        head_r = FIGURE["head"][3] * height
        face_z = pepper.FACE_HEIGHT_FRACTION * height
        m.site_pos[slot.face_site] = (0.95 * head_r, 0.0, face_z)
        m.site_pos[slot.mouth_site] = (0.9 * head_r, 0.0, face_z - 0.4 * head_r)
        m.site_pos[slot.body_site] = (0.0, 0.0, pepper.BODY_HEIGHT_FRACTION * height)

    def _shape_obstacle(self, geom: int, obstacle: Obstacle) -> None:
        half = np.asarray(obstacle.size, dtype=float)
        self.model.geom_size[geom] = half
        self.model.geom_rbound[geom] = float(np.linalg.norm(half))
        self.model.geom_aabb[geom] = (0.0, 0.0, 0.0, *half)


def walk_people(scene: Scene, slots: SceneSlots, data: mujoco.MjData, progress: list[int], dt: float) -> None:
    """Move each walking person's mocap body ``dt`` seconds along their waypoints
    (:func:`pepper_mj.scenes.walking.walk`; ``progress[i]`` is the next waypoint of person i)."""
    for i, (person, slot) in enumerate(zip(scene.people, slots.people, strict=False)):
        if not person.waypoints:
            continue
        position, progress[i], heading = walk(person, data.mocap_pos[slot.mocap][:2], progress[i], dt)
        data.mocap_pos[slot.mocap][:2] = position
        if heading is not None:
            data.mocap_quat[slot.mocap] = yaw_quat(heading)


def place_person(
    data: mujoco.MjData, slot: PersonSlot, azimuth_deg: float, distance_m: float, facing_deg: float
) -> None:
    """Stand a person at (azimuth, distance) from the robot's start position, turned ``facing_deg``
    away from looking straight at the robot (0 = facing it)."""
    az = pepper.rad(azimuth_deg)
    data.mocap_pos[slot.mocap] = (distance_m * math.cos(az), distance_m * math.sin(az), 0.0)
    data.mocap_quat[slot.mocap] = yaw_quat(az + math.pi + pepper.rad(facing_deg))
