"""The 3-D world: an MJCF Pepper among capsule people, as a Gymnasium env.

Built like Gymnasium's MuJoCo envs (one model, one data, one renderer), with
the physics apart from the task: each action moves the servo targets (5 deg
base, 1 deg head yaw, 3 deg pitch, clamped to the joint limits), and the
physics runs until the servos settle, the commands rate-limited to Pepper's
speeds; the simulated robot time is in ``info``. Percepts come from the
physics through :mod:`pepper_mj.sensors` (camera frustum plus occlusion
rays, a sonar ray fan, a noisy held sound bearing) and become the 6-D state
through the same :mod:`pepper_mj.observation` functions the robot uses.
Rewards, termination and success come from :mod:`pepper_mj.task`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, fields
from typing import Any

import gymnasium as gym
import numpy as np

from pepper_mj import spec
from pepper_mj.actions import BODY_STEP_DEG, HEAD_PITCH_STEP_DEG, HEAD_YAW_STEP_DEG, N_ACTIONS, Action, to_action
from pepper_mj.observation import Observation, observation_space, sensed_state
from pepper_mj.scenarios import (
    DEFAULT_SAMPLER,
    SCENARIO_NAMES,
    SamplerConfig,
    Scene,
    scene_from_options,
)
from pepper_mj.sensors import (
    SoundLocalizer,
    SoundModel,
    camera_angles,
    cone_directions,
    horizontal_fov_deg,
    in_frustum,
    line_of_sight,
    sonar_range_m,
    sonar_reading_m,
)
from pepper_mj.task import DEFAULT_TASK, Outcome, Percept, Pose, StepResult, TaskConfig, is_success, judge
from pepper_mj.worlds.mujoco_scene import RAY_GROUPS, SceneSlots, build_model, mujoco, walk_people

log = logging.getLogger("pepper_mj")

# INTERACT's wave: (right-arm targets ShoulderPitch, ShoulderRoll, ElbowRoll in rad, seconds)
WAVE = ((-0.9, -0.6, 0.4, 0.5), (-0.9, -0.6, 1.3, 0.35), (-0.9, -0.6, 0.4, 0.35), (-0.9, -0.6, 1.3, 0.35),
        (-0.9, -0.6, 0.4, 0.35), (1.55, -0.12, 0.15, 0.6))
RENDER_CAMERAS = ("composite", "head", "overview")
MAX_SPEED_RAD_S = {
    "BaseYaw": spec.BASE_ANGULAR_SPEED_MAX_RAD_S,
    "HeadYaw": spec.HEAD_YAW_MAX_SPEED_RAD_S,
    "HeadPitch": spec.HEAD_PITCH_MAX_SPEED_RAD_S,
}
CONTROL_TICK_S = 0.02


@dataclass(frozen=True)
class MujocoConfig:
    """The 3-D world's parameters; the task and the scenario sampler are the panorama's."""

    sound: SoundModel = field(default_factory=SoundModel)
    task: TaskConfig = DEFAULT_TASK
    sampler: SamplerConfig = DEFAULT_SAMPLER
    max_episode_steps: int = spec.MAX_EPISODE_STEPS
    base_speed_rad_s: float = spec.BASE_ANGULAR_SPEED_DEFAULT_RAD_S
    """Base rotation speed (ALMotion's default 1 rad/s)."""
    head_speed_fraction: float = 0.15
    """Head speed as a fraction of the joints' maximum (as ALMotion.setAngles' fractionMaxSpeed)."""
    wait_s: float = 0.2
    """How long WAIT lets the world run."""
    settle_tolerance_deg: float = 0.3
    """A motion ends when every servo is this close to its target and nearly still."""
    max_motion_s: float = 3.0
    """A motion ends after this long even if the servos have not settled."""
    face_max_turn_deg: float = 70.0
    """A face turned further than this from the camera is not detected (frontal face detector)."""
    render_width: int = 320
    render_height: int = 240
    render_camera: str = "composite"
    """composite (head camera | overview side by side), head, or overview."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, (int, float)) and not isinstance(value, bool) and not (
                math.isfinite(value) and value > 0
            ):
                raise ValueError(f"MujocoConfig.{f.name} must be a positive finite number, got {value!r}")
        if self.render_camera not in RENDER_CAMERAS:
            raise ValueError(f"MujocoConfig.render_camera must be one of {RENDER_CAMERAS}, got {self.render_camera!r}")


class MujocoEnv(gym.Env):
    """Pepper's active-perception task in MuJoCo; the same spaces, actions and task as the panorama.

    ``reset(options={"scenario": k})`` builds paper scenario k physically;
    ``reset(options={"scene": {...}})`` (or a Scene) builds an explicit scene.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, config: MujocoConfig | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = config or MujocoConfig()
        self.render_mode = render_mode
        self.observation_space = observation_space()
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.model = build_model()
        self.data = mujoco.MjData(self.model)
        self.slots = SceneSlots(self.model)
        m = self.model
        self._joints = [m.joint(n) for n in ("BaseYaw", "HeadYaw", "HeadPitch")]
        self._qpos = np.array([j.qposadr[0] for j in self._joints])
        self._qvel = np.array([j.dofadr[0] for j in self._joints])
        self._ctrl = np.array([m.actuator(n).id for n in ("BaseYaw", "HeadYaw", "HeadPitch")])
        self._arm_ctrl = np.array([m.actuator(n).id for n in ("RShoulderPitch", "RShoulderRoll", "RElbowRoll")])
        self._low = m.actuator_ctrlrange[self._ctrl, 0].copy()
        self._high = m.actuator_ctrlrange[self._ctrl, 1].copy()
        self._speed = np.array(
            [
                self.config.base_speed_rad_s,
                self.config.head_speed_fraction * spec.HEAD_YAW_MAX_SPEED_RAD_S,
                self.config.head_speed_fraction * spec.HEAD_PITCH_MAX_SPEED_RAD_S,
            ]
        )
        self._camera = m.camera("CameraTop").id
        self._vfov = float(m.cam_fovy[self._camera])
        width, height = m.cam_resolution[self._camera]
        self._hfov = horizontal_fov_deg(self._vfov, width / height)
        self._sonar = m.site("SonarFront").id
        self._head_body = m.body("Head").id
        self._sonar_directions = cone_directions(spec.SONAR_CONE_DEG / 2)
        self._home = m.key("home").id
        self._substeps = max(1, round(CONTROL_TICK_S / m.opt.timestep))
        self._steps_of = {
            Action.BODY_LEFT: (0, spec.rad(BODY_STEP_DEG)),
            Action.BODY_RIGHT: (0, -spec.rad(BODY_STEP_DEG)),
            Action.HEAD_LEFT: (1, spec.rad(HEAD_YAW_STEP_DEG)),
            Action.HEAD_RIGHT: (1, -spec.rad(HEAD_YAW_STEP_DEG)),
            Action.LOOK_UP: (2, -spec.rad(HEAD_PITCH_STEP_DEG)),  # NAOqi pitch: positive looks down
            Action.LOOK_DOWN: (2, spec.rad(HEAD_PITCH_STEP_DEG)),
        }
        self.localizer = SoundLocalizer(self.config.sound, np.random.default_rng(0))
        self.scene = Scene()
        self._target = np.zeros(3)
        self._waypoint_progress: list[int] = []
        self._steps = 0
        self._fault: str | None = None
        self._percept = Percept(Observation(), Pose())
        self.sensed: tuple[Any, Any, float | None] = (None, None, None)
        """What the last percept was built from: face and body camera angles (deg) and the sonar (m)."""
        self._renderer: Any = None

    # -- Gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        scene = scene_from_options(options, self.np_random, self.config.sampler)
        self.scene = scene
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home)
        self.slots.apply(scene, self.data)
        mujoco.mj_forward(self.model, self.data)
        self._target = self.data.qpos[self._qpos].copy()
        self._waypoint_progress = [0] * len(scene.people)
        self._last_action: Action | None = None
        self._steps = 0
        self._fault = None
        self.localizer.reset(self.np_random)
        self._listen()
        self._percept = self._perceive()
        return self._percept.obs.to_array(), {"scenario": scene.scenario, "expected": scene.expected.value}

    def step(self, action: Any):
        action = to_action(action)
        self._last_action = action
        start_time = self.data.time
        if action is Action.RESET:
            self._target[:] = 0.0
            self._move()
        elif action is Action.INTERACT:
            self._wave()
        elif action is Action.WAIT:
            self._run(self.config.wait_s)
        else:
            joint, delta = self._steps_of[action]
            self._target[joint] = np.clip(self._target[joint] + delta, self._low[joint], self._high[joint])
            self._move()
        prev = self._percept
        self._steps += 1
        if self._fault is None:
            self._percept = self._perceive()
            result = judge(prev, action, self._percept, self.config.task)
        else:
            log.warning("MuJoCo world fault, episode ended: %s", self._fault)
            result = StepResult(0.0, True, Outcome.FAULT, "boundary")
        truncated = not result.terminated and self._steps >= self.config.max_episode_steps
        # time ran out while the robot was still rightly waiting (scenes with keep_waiting): that is its outcome
        waiting = result.outcome in (Outcome.WATCHING, Outcome.IDLE)
        outcome = Outcome.TIMEOUT if truncated and not waiting else result.outcome
        info: dict[str, Any] = result.reward_terms()
        info.update(
            scenario=self.scene.scenario,
            outcome=outcome,
            mode=result.mode,
            step_time_s=self.data.time - start_time,
            robot_time_s=self.data.time,
        )
        if self._fault is not None:
            info["fault"] = self._fault
        if result.terminated or truncated:
            info["is_success"] = is_success(outcome, self.scene.expected)
        return self._percept.obs.to_array(), result.reward, result.terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("MujocoEnv.render() called without a render_mode")
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.config.render_height, self.config.render_width)
            self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        cameras = {"composite": ("CameraTop", "overview"), "head": ("CameraTop",), "overview": ("overview",)}
        frames = []
        for camera in cameras[self.config.render_camera]:
            self._renderer.update_scene(self.data, camera=camera)
            frames.append(self._renderer.render().copy())
        return np.concatenate(frames, axis=1)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- physics ------------------------------------------------------------------------
    @property
    def percept(self) -> Percept:
        return self._percept

    # Direct control, tick by tick, for the virtual NAOqi robot (pepper_mj.naoqi.virtual), which
    # turns NAOqi calls into servo targets instead of discrete actions.
    JOINTS = ("BaseYaw", "HeadYaw", "HeadPitch")

    def set_joint_target(self, joint: str, radians: float, speed_rad_s: float | None = None) -> float:
        """Aim one of JOINTS at ``radians`` (clamped to its range, as Pepper clamps) at ``speed_rad_s``
        (clamped to the joint's maximum); returns the clamped target."""
        i = self.JOINTS.index(joint)
        self._target[i] = float(np.clip(radians, self._low[i], self._high[i]))
        if speed_rad_s is not None:
            self._speed[i] = float(np.clip(speed_rad_s, 1e-3, MAX_SPEED_RAD_S[joint]))
        return float(self._target[i])

    def joint_targets(self) -> np.ndarray:
        return self._target.copy()

    def joint_angles(self) -> np.ndarray:
        return self.data.qpos[self._qpos].copy()

    def set_arm_targets(self, targets: tuple[float, float, float]) -> None:
        """Right-arm servo targets (ShoulderPitch, ShoulderRoll, ElbowRoll), for the wave."""
        self.data.ctrl[self._arm_ctrl] = targets

    def settled(self) -> bool:
        """Every servo is at its target and nearly still (the end of a motion)."""
        error = np.abs(self.data.qpos[self._qpos] - self._target).max()
        speed = np.abs(self.data.qvel[self._qvel]).max()
        return bool(error < spec.rad(self.config.settle_tolerance_deg) and speed < 0.05)

    def tick(self) -> bool:
        """Advance one 20 ms control tick; False once the physics diverged (see ``fault``)."""
        return self._fault is None and self._advance()

    @property
    def fault(self) -> str | None:
        return self._fault

    def perceive(self) -> Percept:
        """Sense now (the state the task judges), without taking a step."""
        self._percept = self._perceive()
        return self._percept

    def _advance(self) -> bool:
        """One 20 ms control tick (ALMotion runs at 50 Hz): move the servo commands towards the
        targets at Pepper's speeds, step the physics, listen. False once the physics diverged."""
        ctrl = self.data.ctrl[self._ctrl]
        limit = self._speed * CONTROL_TICK_S
        self.data.ctrl[self._ctrl] = ctrl + np.clip(self._target - ctrl, -limit, limit)
        time = self.data.time
        walk_people(self.scene, self.slots, self.data, self._waypoint_progress, CONTROL_TICK_S)
        mujoco.mj_step(self.model, self.data, nstep=self._substeps)
        counts = self.data.warning.number
        if counts.any() or not np.isfinite(self.data.qpos).all():
            # MuJoCo resets the state after a bad acceleration: the episode cannot go on
            names = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)] or ["non-finite state"]
            self._fault = f"physics diverged near t={time:.3f}s ({', '.join(names)})"
            return False
        self._listen()
        return True

    def _move(self) -> None:
        deadline = self.data.time + self.config.max_motion_s
        while self.data.time < deadline and self._advance():
            if self.settled():
                break

    def _run(self, seconds: float) -> None:
        deadline = self.data.time + seconds - 1e-9
        while self.data.time < deadline and self._advance():
            pass

    def _wave(self) -> None:
        for *targets, seconds in WAVE:
            self.set_arm_targets(targets)
            self._run(seconds)

    # -- sensing ------------------------------------------------------------------------
    def _listen(self) -> None:
        """Feed the sound localiser the true bearing of the active source, seen from the head."""
        head = self.data.xpos[self._head_body]
        source = self._sound_source_position()
        bearing = None if source is None else math.degrees(math.atan2(source[1] - head[1], source[0] - head[0]))
        head_yaw = math.degrees(self.data.qpos[self._qpos[0]] + self.data.qpos[self._qpos[1]])
        self.localizer.update(self.data.time, bearing, head_yaw)

    def _sound_source_position(self) -> np.ndarray | None:
        for i, person in enumerate(self.scene.people):
            if person.speaking:
                return self.data.site_xpos[self.slots.people[i].mouth_site]
        if self.scene.sounds:
            return self.data.site_xpos[self.slots.sounds[0][1]]
        return None

    def snapshot(self) -> dict[str, Any]:
        """The scene in the panorama's terms (body-frame bearings, 0..135 elevations), for drawings."""
        pose = self.pose()
        camera_height = float(self.data.cam_xpos[self._camera][2])

        def panorama_point(point: np.ndarray) -> tuple[float, float]:
            bearing = spec.wrap_deg(math.degrees(math.atan2(point[1], point[0])) - pose.body_yaw)
            elevation = math.degrees(math.atan2(point[2] - camera_height, math.hypot(point[0], point[1])))
            return bearing, spec.VIEW_REFERENCE_Y_DEG + elevation

        slots = self.slots.people[: len(self.scene.people)]
        return {
            "pose": pose,
            "obs": self._percept.obs,
            "faces": [panorama_point(self.data.site_xpos[s.face_site]) for s in slots],
            "bodies": [panorama_point(self.data.site_xpos[s.body_site]) for s in slots],
            "sound": self.localizer.theta_bearing_deg(pose.body_yaw),
            "scenario": self.scene.scenario,
            "scenario_name": SCENARIO_NAMES.get(self.scene.scenario, "custom scene"),
            "step": self._steps,
            "action": None if self._last_action is None else self._last_action.name,
            "view": (spec.VIEW_WIDTH_DEG, spec.VIEW_HEIGHT_DEG),
            "head_limit": self.config.task.head_yaw_limit_deg,
        }

    def pose(self) -> Pose:
        """The measured pose (joint angles), in the panorama's terms."""
        return self._as_pose(self.data.qpos[self._qpos])

    def commanded_pose(self) -> Pose:
        """The commanded pose: what the task judges (Eq. 3's turning angle is counted from the
        commands, as the paper's robot "records the number of rotations"), so that a servo
        settling 0.05 deg past 180 is not a boundary violation."""
        return self._as_pose(self._target)

    @staticmethod
    def _as_pose(joints: np.ndarray) -> Pose:
        base, yaw, pitch = (math.degrees(q) for q in joints)
        return Pose(body_yaw=base, head_yaw=yaw, view_y=spec.VIEW_REFERENCE_Y_DEG - pitch)

    def detections(self) -> tuple[tuple[float, float] | None, tuple[float, float] | None]:
        """Camera angles (alpha, beta) in degrees of the face and body the robot sees, if any.

        Of several people, the one nearest the image centre is reported, as the
        paper's state holds one face and one body.
        """
        m, d = self.model, self.data
        cam_pos, cam_mat = d.cam_xpos[self._camera], d.cam_xmat[self._camera]
        best: tuple[float, tuple | None, tuple | None] | None = None
        for slot in self.slots.people[: len(self.scene.people)]:
            face_point, body_point = d.site_xpos[slot.face_site], d.site_xpos[slot.body_site]
            face = camera_angles(face_point, cam_pos, cam_mat)
            body = camera_angles(body_point, cam_pos, cam_mat)
            face_ok = (
                in_frustum(face, self._hfov, self._vfov)
                and self._faces_camera(slot.mocap, face_point, cam_pos)
                and line_of_sight(m, d, cam_pos, face_point, slot.body, RAY_GROUPS)
            )
            body_ok = in_frustum(body, self._hfov, self._vfov) and line_of_sight(
                m, d, cam_pos, body_point, slot.body, RAY_GROUPS
            )
            if not (face_ok or body_ok):
                continue
            centre = abs((face if face_ok else body)[0])
            if best is None or centre < best[0]:
                best = (centre, face if face_ok else None, body if body_ok else None)
        return (None, None) if best is None else (best[1], best[2])

    def _faces_camera(self, mocap: int, face_point: np.ndarray, cam_pos: np.ndarray) -> bool:
        w, _, _, z = self.data.mocap_quat[mocap]
        yaw = 2.0 * math.atan2(z, w)
        to_camera = math.atan2(cam_pos[1] - face_point[1], cam_pos[0] - face_point[0])
        return abs(spec.wrap_deg(math.degrees(to_camera - yaw))) <= self.config.face_max_turn_deg

    def sonar_m(self) -> float | None:
        """The front sonar's report in metres (None: nothing within its range)."""
        true_range = sonar_range_m(self.model, self.data, self._sonar, self._sonar_directions, RAY_GROUPS)
        return sonar_reading_m(true_range)

    def _perceive(self) -> Percept:
        pose = self.commanded_pose()
        face, body = self.detections()
        sonar = self.sonar_m()
        self.sensed = (face, body, sonar)
        obs = sensed_state(face, body, self.localizer.theta_bearing_deg(pose.body_yaw), sonar)
        return Percept(obs, pose)
