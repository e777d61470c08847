"""The MuJoCo world: the model folder, Gymnasium conformance, sensors against geometry, the oracle."""

from __future__ import annotations

import logging
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import pepper_mj  # noqa: F401  (registers the environments)
from pepper_mj import pepper
from pepper_mj.actions import Action
from pepper_mj.evaluation import evaluate
from pepper_mj.policy import load
from pepper_mj.scenes.people import FIGURE
from pepper_mj.scenes.scene import SCENARIOS
from pepper_mj.sensors import SoundModel
from pepper_mj.task import Outcome, TaskConfig
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.mjcf import asset_dir
from pepper_mj.worlds.mujoco import MujocoConfig, MujocoEnv
from pepper_mj.worlds.options import WorldOptions
from pepper_mj.worlds.sim_config import SimConfig

FOLDER = asset_dir()


@pytest.fixture(scope="module")
def env() -> MujocoEnv:
    return MujocoEnv()


# -- the model folder (Menagerie style) ----------------------------------------------------------
def test_model_folder_has_the_menagerie_files() -> None:
    for name in ("pepper.xml", "scene.xml", "README.md", "LICENSE", "CHANGELOG.md", "preview.png"):
        assert (FOLDER / name).is_file(), name
    assert "pepper.xml" in (FOLDER / "scene.xml").read_text()


def test_robot_and_scene_compile_with_pepper_numbers() -> None:
    yaw, pitch = pepper.HEAD_YAW_LIMIT_RAD, [pepper.HEAD_PITCH_MIN_RAD, pepper.HEAD_PITCH_MAX_RAD]
    robot, scene = (mujoco.MjModel.from_xml_path(str(FOLDER / name)) for name in ("pepper.xml", "scene.xml"))
    for model in (robot, scene):
        ranges = [*model.joint("HeadYaw").range, *model.joint("HeadPitch").range]
        np.testing.assert_allclose(ranges, [-yaw, yaw, *pitch])
        for i in range(model.nu):
            joint = model.joint(int(model.actuator_trnid[i, 0]))
            assert model.actuator(i).name == joint.name, "actuators are named after their joints"
            np.testing.assert_allclose(model.actuator_ctrlrange[i], joint.range)
        assert model.camera("CameraTop").fovy[0] == pytest.approx(pepper.CAMERA_VFOV_DEG)
        assert list(model.cam_resolution[model.camera("CameraTop").id]) == [640, 480]
        assert model.key("home") is not None
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    mujoco.mj_forward(scene, data)
    assert data.cam_xpos[scene.camera("CameraTop").id][2] == pytest.approx(pepper.CAMERA_HEIGHT_M, abs=0.01)
    assert data.xanchor[scene.joint("HeadYaw").id][2] == pytest.approx(pepper.HEAD_YAW_AXIS_HEIGHT_M, abs=0.005)
    sonar = scene.site("SonarFront").id
    assert data.site_xpos[sonar][2] == pytest.approx(pepper.SONAR_HEIGHT_M)
    axis = data.site_xmat[sonar].reshape(3, 3)[:, 0]
    assert math.degrees(math.atan2(axis[2], axis[0])) == pytest.approx(pepper.SONAR_TILT_UP_DEG, abs=0.01)


def test_one_second_of_random_servo_targets_raises_no_warning() -> None:
    model = mujoco.MjModel.from_xml_path(str(FOLDER / "scene.xml"))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T
    for step in range(int(1.0 / model.opt.timestep)):
        if step % 20 == 0:
            data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    assert not data.warning.number.any()
    assert np.all(np.isfinite(data.qpos))


# -- Gymnasium -----------------------------------------------------------------------------------
def test_gymnasium_and_sb3_env_checkers_pass() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("pepper_mj/Mujoco-v1")
    assert env.spec is not None and env.spec.id == "pepper_mj/Mujoco-v1"
    check_env(env.unwrapped)
    sb3_check_env(MujocoEnv(), warn=True)


def test_same_seed_same_episode_different_seed_differs(env: MujocoEnv) -> None:
    def rollout(seed: int) -> list:
        obs, _ = env.reset(seed=seed, options={"scenario": 1})
        rng = np.random.default_rng(seed)
        trace = [obs.tobytes()]
        for _ in range(25):
            obs, reward, terminated, truncated, info = env.step(int(rng.integers(7)))
            trace.append((obs.tobytes(), reward, info["robot_time_s"]))
            if terminated or truncated:
                break
        return trace

    assert rollout(3) == rollout(3)
    assert rollout(3) != rollout(4)


SHELLS = {"base": "base_shell", "torso": "torso_shell", "head": "head_shell"}


def test_the_lathed_shells_carry_trimeshs_mass_and_inertia() -> None:
    """pepper.xml's shell inertials are trimesh's mass properties of the committed meshes (solid,
    300 kg/m^3): scripts/make_shell_meshes.py wrote them, and editing one without the other fails."""
    trimesh = pytest.importorskip("trimesh")
    model = mujoco.MjModel.from_xml_path(str(FOLDER / "pepper.xml"))
    for name, body in SHELLS.items():
        mesh = trimesh.load(FOLDER / "meshes" / f"{name}_shell.obj", force="mesh", process=False)
        assert mesh.is_watertight, name
        mesh.density = 300.0
        b = model.body(body)
        assert b.mass[0] == pytest.approx(mesh.mass, rel=1e-5), name
        np.testing.assert_allclose(b.ipos, mesh.center_mass, atol=1e-6)
        principal = np.sort(np.linalg.eigvalsh(mesh.moment_inertia))
        np.testing.assert_allclose(np.sort(b.inertia), principal, rtol=1e-4)
    assert 26.0 <= model.body_subtreemass[0] <= 34.0, "Pepper weighs about 28 kg"


def test_the_head_camera_and_the_sonar_sit_just_outside_the_shells() -> None:
    """The camera must not look out from inside the head, nor the sonar from inside the skirt."""
    trimesh = pytest.importorskip("trimesh")
    for shell, point in (("head", pepper.CAMERA_OFFSET_IN_HEAD_M), ("base", (pepper.SONAR_FORWARD_M, 0.0,
                                                                             pepper.SONAR_HEIGHT_M))):
        mesh = trimesh.load(FOLDER / "meshes" / f"{shell}_shell.obj", force="mesh", process=False)
        assert not mesh.contains([point])[0], shell
        locations, _, _ = mesh.ray.intersects_location([point], [(-1.0, 0.0, 0.0)])  # towards the axis
        distance = np.linalg.norm(locations - np.asarray(point), axis=1).min()
        assert distance < 0.01, (shell, distance)


# -- sensors against geometry ------------------------------------------------------------------
def _person_scene(azimuth: float, distance: float, height: float = 1.7, **extra) -> dict:
    return {"people": [{"azimuth_deg": azimuth, "distance_m": distance, "height_m": height, **extra}]}


@pytest.mark.parametrize("surface_m", [0.35, 0.8, 1.5, 2.4])
def test_sonar_reads_the_nearest_surface_straight_ahead(env: MujocoEnv, surface_m: float) -> None:
    height = 1.7
    leg_radius = FIGURE["leg_l"][3] * height
    axis_distance = pepper.SONAR_FORWARD_M + leg_radius + surface_m
    env.reset(seed=0, options={"scene": _person_scene(0.0, axis_distance, height)})
    sonar = env.data.site_xpos[env.model.site("SonarFront").id]
    # analytic: the legs are vertical capsules at y = +-0.055 H; the sonar point is at their height
    lateral = FIGURE["leg_l"][4] * height
    analytic = math.hypot(axis_distance - sonar[0], lateral) - leg_radius
    assert env.sim.sonar_m() == pytest.approx(max(analytic, pepper.SONAR_TOO_CLOSE_READING_M), abs=0.05)


def test_sonar_reads_nothing_out_of_range_or_off_to_the_side(env: MujocoEnv) -> None:
    env.reset(seed=0, options={"scene": _person_scene(0.0, 3.2)})
    assert env.sim.sonar_m() is None
    assert env.percept.obs.d == 1.0
    env.reset(seed=0, options={"scene": _person_scene(70.0, 1.0)})
    assert env.sim.sonar_m() is None, "70 deg off the base's front is outside the 60 deg cone"


def _analytic_angles(env: MujocoEnv, point: np.ndarray) -> tuple[float, float]:
    """Camera pose from the joint angles by hand: the pinhole angles (left+, down+) of a world point."""
    base, yaw, pitch = env.sim.joint_angles()
    rz = lambda a: np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])  # noqa: E731
    ry = lambda a: np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])  # noqa: E731
    head_axis = np.array([-0.038, 0.0, 0.334 + 0.268 + 0.079 + 0.3089])
    head_rot = rz(base) @ rz(yaw) @ ry(pitch)
    camera = rz(base) @ head_axis + head_rot @ np.array(pepper.CAMERA_OFFSET_IN_HEAD_M)
    local = head_rot.T @ (point - camera)  # head frame: x forward, y left, z up
    return math.degrees(math.atan2(local[1], local[0])), math.degrees(math.atan2(-local[2], local[0]))


def _analytic_face_angles(env: MujocoEnv, azimuth: float, distance: float, height: float) -> tuple[float, float]:
    """The face point from the figure (the person faces the robot: their forward axis points back
    along the bearing), seen from the camera."""
    az = math.radians(azimuth)
    radius = FIGURE["head"][3] * height
    face = np.array([distance * math.cos(az), distance * math.sin(az), pepper.FACE_HEIGHT_FRACTION * height])
    face -= 0.95 * radius * np.array([math.cos(az), math.sin(az), 0.0])
    return _analytic_angles(env, face)


def test_a_torso_cut_by_the_image_edge_is_reported_at_that_edge(env: MujocoEnv) -> None:
    """At the tablet, looking up: the body centre leaves the bottom of the view while the middle of
    the torso is still in it. A person detector's box then reaches the bottom edge, so the body is
    reported there until that middle has left (analytic angles of the centre and the band's top)."""
    distance, height = 0.65, 1.8
    env.reset(seed=0, options={"scene": _person_scene(0.0, distance, height)})
    edge = pepper.CAMERA_VFOV_DEG / 2
    at_edge = 0
    for _ in range(14):
        env.step(Action.LOOK_UP)
        centre = _analytic_angles(env, np.array([distance, 0.0, pepper.BODY_HEIGHT_FRACTION * height]))
        band_top = pepper.BODY_HEIGHT_FRACTION + pepper.BODY_DETECTION_BAND
        top = _analytic_angles(env, np.array([distance, 0.0, band_top * height]))
        _, body, _ = env.sim.detections()
        if centre[1] < edge - 0.3:
            assert body == pytest.approx(centre, abs=0.5)
        elif top[1] < edge - 0.3:
            assert body is not None and body[1] == pytest.approx(edge, abs=1e-3), (centre, top, body)
            assert env.percept.obs.by == pytest.approx(edge / pepper.OFFSET_NORMALISER_Y_DEG, abs=1e-3)
            at_edge += 1
        elif top[1] > edge + 0.3:
            assert body is None
    assert at_edge >= 2, "the pitch steps passed through the cut torso"


@pytest.mark.parametrize("azimuth, distance, height, moves", [
    (10.0, 1.5, 1.7, []),
    (-15.0, 2.2, 1.85, [Action.HEAD_RIGHT] * 4),
    (20.0, 1.2, 1.6, [Action.LOOK_UP] * 3 + [Action.BODY_LEFT] * 2),
])
def test_face_angles_match_the_analytic_projection_and_the_rendered_pixel(
    env: MujocoEnv, azimuth: float, distance: float, height: float, moves: list[Action]
) -> None:
    env.reset(seed=0, options={"scene": _person_scene(azimuth, distance, height)})
    for action in moves:
        env.step(action)
    face, _, _ = env.sim.detections()
    assert face is not None, "the face is in the frustum"
    expected = _analytic_face_angles(env, azimuth, distance, height)
    assert face == pytest.approx(expected, abs=0.5)
    # the same angles through the pinhole land on the person's head in a segmentation image
    width, image_height = 640, 480
    renderer = mujoco.Renderer(env.model, image_height, width)
    try:
        renderer.enable_segmentation_rendering()
        renderer.update_scene(env.data, camera="CameraTop")
        segmentation = renderer.render()
    finally:
        renderer.close()
    focal = (image_height / 2) / math.tan(math.radians(pepper.CAMERA_VFOV_DEG) / 2)
    u = int(round(width / 2 - focal * math.tan(math.radians(face[0]))))
    v = int(round(image_height / 2 + focal * math.tan(math.radians(face[1]))))
    head_geom = env.sim.slots.people[0].geoms["head"]
    window = segmentation[v - 2 : v + 3, u - 2 : u + 3]
    assert np.any((window[..., 0] == head_geom) & (window[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)))


def test_a_box_between_camera_and_face_hides_it(env: MujocoEnv) -> None:
    scene = _person_scene(0.0, 2.0, 1.7)
    env.reset(seed=0, options={"scene": scene})
    face, body, _ = env.sim.detections()
    assert face is not None and body is not None
    blocked = {**scene, "obstacles": [{"center": [1.0, 0.0, 1.35], "size": [0.05, 0.2, 0.08]}]}
    env.reset(seed=0, options={"scene": blocked})
    face, body, _ = env.sim.detections()
    assert face is None and body is not None, "the box hides the face, not the body"
    assert env.percept.obs.fx == -1.0 and env.percept.obs.bx != -1.0


def test_a_face_turned_away_is_not_detected(env: MujocoEnv) -> None:
    env.reset(seed=0, options={"scene": _person_scene(0.0, 1.6, 1.7, facing_deg=180.0)})
    face, body, _ = env.sim.detections()
    assert face is None and body is not None


def test_commands_past_the_head_limits_are_clamped() -> None:
    env = MujocoEnv(MujocoConfig(task=TaskConfig(head_yaw_limit_deg=400.0, view_y_min_deg=-1e3, view_y_max_deg=1e3)))
    env.reset(seed=0, options={"scene": {}})
    for _ in range(130):
        env.step(Action.HEAD_LEFT)
    for _ in range(20):
        env.step(Action.LOOK_UP)
    yaw, pitch = env.sim.joint_angles()[1:]
    assert env.sim.joint_targets()[1] == pytest.approx(pepper.HEAD_YAW_LIMIT_RAD)
    assert env.sim.joint_targets()[2] == pytest.approx(pepper.HEAD_PITCH_MIN_RAD)
    assert yaw <= pepper.HEAD_YAW_LIMIT_RAD + 1e-3 and pitch >= pepper.HEAD_PITCH_MIN_RAD - 1e-3


def test_the_head_reaches_both_pitch_limits_and_settles_there(env: MujocoEnv) -> None:
    """NAOqi's range is the limit: no collision shape stops the head short of it (or steps time out)."""
    env.reset(seed=0, options={"scene": {}})
    for limit in (pepper.HEAD_PITCH_MAX_RAD, pepper.HEAD_PITCH_MIN_RAD):
        env.sim.set_joint_target("HeadPitch", limit)
        start = env.sim.data.time
        env.sim.move(3.0)
        assert env.sim.settled() and env.sim.data.time - start < 1.5, "reached and settled well within 3 s"


def test_sound_is_held_and_follows_the_body(env: MujocoEnv) -> None:
    config = MujocoConfig(sim=SimConfig(sound=SoundModel(noise_deg=0.0)))
    quiet = MujocoEnv(config)
    obs, _ = quiet.reset(seed=0, options={"scene": {"sounds": [{"azimuth_deg": 60.0, "distance_m": 2.0}]}})
    assert obs[4] * 180 == pytest.approx(60.0, abs=1.5)
    for _ in range(4):
        obs, *_ = quiet.step(Action.BODY_LEFT)
    assert obs[4] * 180 == pytest.approx(40.0, abs=1.5), "held after the speech ends; theta follows the body"


def test_servo_speeds_respect_peppers_limits(env: MujocoEnv) -> None:
    env.reset(seed=0, options={"scene": {}})
    top = np.zeros(3)
    for action in [Action.BODY_LEFT] * 3 + [Action.HEAD_LEFT] * 3:
        env.step(action)
        top = np.maximum(top, np.abs(env.sim.joint_speeds()))
    assert top[0] <= pepper.BASE_ANGULAR_SPEED_DEFAULT_RAD_S * 1.1
    assert top[1] <= pepper.HEAD_YAW_MAX_SPEED_RAD_S


def test_scene_specs_are_validated_naming_the_key(env: MujocoEnv) -> None:
    bad = [
        ({"people": [{"azimuth_deg": 0, "distance_m": -1}]}, "people[0].distance_m"),
        ({"people": [{"azimuth_deg": 0}]}, "people[0].distance_m: is required"),
        ({"people": [{"azimuth_deg": 0, "distance_m": 1, "hair": "red"}]}, "people[0].hair: unknown key"),
        ({"sounds": [{"azimuth_deg": float("nan")}]}, "sounds[0].azimuth_deg"),
        ({"obstacles": [{"center": [1, 0], "size": [1, 1, 1]}]}, "obstacles[0].center"),
        ({"obstacles": [{"center": [1, 0, 0], "size": [1, 0, 1]}]}, "obstacles[0].size[1]"),
        ({"crowd": []}, "scene.crowd: unknown key"),
        ({"people": [{"azimuth_deg": 0, "distance_m": 1, "speaking": "yes"}]}, "speaking"),
        ({"people": [{"azimuth_deg": a, "distance_m": 2} for a in range(5)]}, "at most 4 people"),
    ]
    for scene, message in bad:
        with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
            env.reset(seed=0, options={"scene": scene})


def test_divergence_ends_the_episode_as_a_fault_with_a_log_line(caplog, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT where it runs: not into the checkout
    env = MujocoEnv()
    env.reset(seed=0, options={"scenario": 3})
    env.model.actuator_gainprm[env.sim.actuator("BaseYaw"), 0] = 1e12  # an absurd base servo gain
    env.model.actuator_biasprm[env.sim.actuator("BaseYaw"), 1] = -1e12
    with caplog.at_level(logging.WARNING, logger="pepper_mj"):
        for _ in range(5):
            _, reward, terminated, _, info = env.step(Action.BODY_LEFT)
            if terminated:
                break
    assert terminated and info["outcome"] == Outcome.FAULT and info["is_success"] is False
    assert "diverged" in info["fault"] and any("fault" in r.message for r in caplog.records)


def test_rgb_array_render_composes_head_and_overview_cameras() -> None:
    env = MujocoEnv(render_mode="rgb_array")
    env.reset(seed=0, options={"scenario": 4})
    frame = env.render()
    assert frame.shape == (240, 640, 3) and frame.dtype == np.uint8 and frame.std() > 5
    env.close()


def test_keep_waiting_episodes_go_on_after_a_rightful_wait() -> None:
    """With ``keep_waiting`` a WAIT with nobody there pays the waiting reward and the episode goes on,
    as on the robot; by default it is Eq. 8's completion and the end."""
    for keep, expected in ((False, (100.0, True)), (True, (5.0, False))):
        world = WorldSpec("mujoco", options=WorldOptions(keep_waiting=keep)).make()
        world.reset(seed=3, options={"scenario": 5})
        _, reward, terminated, _, info = world.step(Action.WAIT)
        assert (reward, terminated) == expected and info["outcome"] == Outcome.IDLE


def test_scripted_oracle_in_mujoco_with_default_noise() -> None:
    result = evaluate(load("builtin:scripted"), WorldSpec("mujoco"), 100, seed=0, progress=False)
    for k in SCENARIOS:
        assert result.scenarios[k].success_rate >= 0.97, (k, dict(result.scenarios[k].outcomes))


def test_people_walk_along_waypoints_and_then_face_the_robot() -> None:
    env = MujocoEnv()
    scene = {"keep_waiting": True,  # waiting while they walk does not end the episode
             "people": [{"azimuth_deg": 0.0, "distance_m": 3.0, "waypoints": [[0.0, 1.5], [20.0, 1.5]],
                         "speed_mps": 1.0}]}
    env.reset(seed=0, options={"scene": scene})
    assert env.sim.sonar_m() is None, "3 m away: beyond the sonar's range"
    env.step(Action.WAIT)  # 0.2 s at 1 m/s
    slot = env.sim.slots.people[0]
    assert env.data.mocap_pos[slot.mocap][0] == pytest.approx(2.8, abs=0.021)
    for _ in range(15):
        env.step(Action.WAIT)
    # 3.2 s: 1.5 m to the first waypoint, then 0.52 m along the arc chord to the second; there now
    end = np.array([1.5 * math.cos(math.radians(20)), 1.5 * math.sin(math.radians(20))])
    np.testing.assert_allclose(env.data.mocap_pos[slot.mocap][:2], end, atol=1e-6)
    w, _, _, z = env.data.mocap_quat[slot.mocap]
    assert math.degrees(2 * math.atan2(z, w)) % 360 == pytest.approx((20 + 180) % 360, abs=1e-3), "facing the robot"
    assert env.sim.sonar_m() is not None, "1.5 m away at 20 deg: inside the cone and the range"


def test_waypoints_are_validated() -> None:
    env = MujocoEnv()
    with pytest.raises(ValueError, match="speed_mps: must be positive"):
        env.reset(options={"scene": {"people": [{"azimuth_deg": 0, "distance_m": 2, "waypoints": [[0, 1]]}]}})
    with pytest.raises(ValueError, match=r"waypoints\[0\]"):
        env.reset(options={"scene": {"people": [{"azimuth_deg": 0, "distance_m": 2, "waypoints": [[0]],
                                                  "speed_mps": 1}]}})


def test_the_voice_cue_comes_from_a_speaking_persons_readings() -> None:
    env = MujocoEnv(voice_cue=True)
    for scene, voice in (({"people": [{"azimuth_deg": 120.0, "distance_m": 1.2, "speaking": True}]}, 1.0),
                         ({"sounds": [{"azimuth_deg": 120.0}]}, 0.0)):
        obs, _ = env.reset(seed=0, options={"scene": scene})
        for _ in range(6):  # a reading every 170 ms; a WAIT is 0.2 s
            if obs[4] != -2.0:
                break
            obs, *_ = env.step(Action.WAIT)
        assert obs.shape == (7,) and obs[4] != -2.0 and obs[6] == voice
    env.close()
