"""MuJoCo's sensor rays against an independent oracle: the same scenes as trimesh meshes.

The oracle builds each person from the figure's documented proportions
(``scenarios.FIGURE``: parts, heights, radii, lateral offsets, scaled by
stature and build) and each obstacle from its box, placed from the scene
description alone, and casts rays with trimesh's ray-mesh intersection. The
sonar fan and the camera's occlusion rays of :class:`PepperSim` must agree with
it within 1 cm.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

from pepper_mj import pepper  # noqa: E402
from pepper_mj.scenes.people import FIGURE, Obstacle, Person  # noqa: E402
from pepper_mj.scenes.scene import Scene  # noqa: E402
from pepper_mj.sensors import cone_directions, line_of_sight, sonar_range_m  # noqa: E402
from pepper_mj.worlds.mjcf import RAY_GROUPS  # noqa: E402
from pepper_mj.worlds.pepper_sim import PepperSim  # noqa: E402

TOLERANCE_M = 0.01
LIMB_SCALED = ("torso", "leg_l", "leg_r")


def person_meshes(person: Person) -> list[trimesh.Trimesh]:
    """The capsule-and-sphere figure of ``person`` as fine meshes, standing where the scene puts it."""
    h, build = person.height_m, person.build
    parts = []
    for part, (kind, z0, z1, radius, lateral) in FIGURE.items():
        r = radius * h * (build if part in LIMB_SCALED else 1.0)
        if kind == "sphere":
            mesh = trimesh.creation.icosphere(subdivisions=4, radius=r)
            mesh.apply_translation((0.0, 0.0, z0 * h))
        else:
            between_centres = max((z1 - z0) * h - 2 * r, 2e-3)
            mesh = trimesh.creation.capsule(height=between_centres, radius=r, count=(48, 48))
            y = lateral * h * (build if part.startswith("arm") else 1.0)
            mesh.apply_translation((0.0, y, 0.5 * (z0 + z1) * h))
        parts.append(mesh)
    az = math.radians(person.azimuth_deg)
    yaw = az + math.pi + math.radians(person.facing_deg)  # facing the robot, turned by facing_deg
    pose = trimesh.transformations.rotation_matrix(yaw, (0, 0, 1))
    pose[:3, 3] = (person.distance_m * math.cos(az), person.distance_m * math.sin(az), 0.0)
    return [m.apply_transform(pose) for m in parts]


def obstacle_mesh(obstacle: Obstacle) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=2 * np.asarray(obstacle.size, dtype=float))
    return box.apply_translation(obstacle.center)


def first_hits(meshes: list[trimesh.Trimesh], origin: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Distance along each unit ray to the nearest mesh surface (inf where nothing is hit)."""
    origins = np.repeat(origin[None], len(directions), axis=0)
    best = np.full(len(directions), np.inf)
    for mesh in meshes:
        locations, rays, _ = mesh.ray.intersects_location(origins, directions, multiple_hits=True)
        if len(rays):
            distances = np.linalg.norm(locations - origins[rays], axis=1)
            np.minimum.at(best, rays, distances)
    return best


def random_scene(rng: np.random.Generator) -> Scene:
    people = tuple(
        Person(
            azimuth_deg=float(rng.uniform(-40, 40)),
            distance_m=float(rng.uniform(0.6, 2.6)),
            height_m=float(rng.uniform(1.0, 1.95)),
            build=float(rng.uniform(0.8, 1.6)),
            facing_deg=float(rng.uniform(-180, 180)),
        )
        for _ in range(int(rng.integers(1, 5)))
    )
    obstacles = tuple(
        Obstacle(
            center=(float(rng.uniform(0.5, 1.5)), float(rng.uniform(-0.6, 0.6)), float(rng.uniform(0.1, 1.4))),
            size=(float(rng.uniform(0.02, 0.2)), float(rng.uniform(0.05, 0.3)), float(rng.uniform(0.05, 0.3))),
        )
        for _ in range(int(rng.integers(0, 3)))
    )
    return Scene(people=people, obstacles=obstacles)


@pytest.fixture(scope="module")
def sim() -> PepperSim:
    return PepperSim()


SCENES = [random_scene(np.random.default_rng(seed)) for seed in range(24)]


@pytest.mark.parametrize("scene", SCENES, ids=[f"scene{i}" for i in range(len(SCENES))])
def test_sonar_fan_and_occlusion_rays_agree_with_the_mesh_oracle(sim: PepperSim, scene: Scene) -> None:
    sim.stage(scene, np.random.default_rng(0))
    people = [person_meshes(p) for p in scene.people]
    obstacles = [obstacle_mesh(o) for o in scene.obstacles]
    everything = [m for parts in people for m in parts] + obstacles

    # the sonar fan, from where the spec puts the sensor: on the base's front, tilted up
    origin = np.array([pepper.SONAR_FORWARD_M, 0.0, pepper.SONAR_HEIGHT_M])
    tilt = math.radians(pepper.SONAR_TILT_UP_DEG)
    rotation = np.array([[math.cos(tilt), 0, -math.sin(tilt)], [0, 1, 0], [math.sin(tilt), 0, math.cos(tilt)]])
    fan = cone_directions(pepper.SONAR_CONE_DEG / 2) @ rotation.T
    oracle = first_hits(everything, origin, fan).min()
    site = sim.model.site("SonarFront").id
    np.testing.assert_allclose(sim.data.site_xpos[site], origin, atol=1e-9)
    measured = sonar_range_m(sim.model, sim.data, site, cone_directions(pepper.SONAR_CONE_DEG / 2), RAY_GROUPS)
    if math.isinf(oracle):
        assert measured is None or measured > 9.0
    else:
        assert measured is not None and abs(measured - oracle) <= TOLERANCE_M, (measured, oracle)

    # occlusion: the ray from the camera to each face and body centre
    camera = sim.data.cam_xpos[sim.model.camera("CameraTop").id].copy()
    for i, slot in enumerate(sim.slots.people[: len(scene.people)]):
        for point in (sim.data.site_xpos[slot.face_site].copy(), sim.data.site_xpos[slot.body_site].copy()):
            vec = point - camera
            length = float(np.linalg.norm(vec))
            others = [m for j, parts in enumerate(people) if j != i for m in parts] + obstacles
            blocked_at = first_hits(others, camera, (vec / length)[None])[0] if others else math.inf
            own_at = first_hits(people[i], camera, (vec / length)[None])[0]
            seen = line_of_sight(sim.model, sim.data, camera, point, slot.body, RAY_GROUPS)
            if abs(blocked_at - min(own_at, length)) <= TOLERANCE_M:
                continue  # a graze within the tolerance: either answer is right
            assert seen == (blocked_at > min(own_at, length)), (i, blocked_at, own_at, length)


def test_the_oracle_sees_what_a_hand_placed_box_hides(sim: PepperSim) -> None:
    """The oracle itself: a box on the line from the camera to the face blocks it, and the
    sonar reads the box, not the person behind it."""
    scene = Scene(people=(Person(0.0, 2.0),), obstacles=(Obstacle((1.0, 0.0, 0.25), (0.05, 0.3, 0.2)),))
    sim.stage(scene, np.random.default_rng(0))
    origin = np.array([pepper.SONAR_FORWARD_M, 0.0, pepper.SONAR_HEIGHT_M])
    ahead = first_hits([obstacle_mesh(scene.obstacles[0])], origin, np.array([[1.0, 0.0, 0.0]]))[0]
    assert ahead == pytest.approx(1.0 - 0.05 - pepper.SONAR_FORWARD_M, abs=1e-9)
    site = sim.model.site("SonarFront").id
    measured = sonar_range_m(sim.model, sim.data, site, cone_directions(pepper.SONAR_CONE_DEG / 2), RAY_GROUPS)
    assert measured == pytest.approx(ahead, abs=TOLERANCE_M)
