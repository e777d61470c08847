"""The 3-D world: an MJCF Pepper among capsule people, as a Gymnasium env.

Built like Gymnasium's MuJoCo envs, with the physics apart from the task: the
env holds a :class:`~pepper_mj.worlds.pepper_sim.PepperSim` (model, servos,
ticking, sensing) and adds the nine discrete actions and the task. Each action
steps one servo target (the table in :func:`pepper_mj.actions.joint_step`,
clamped to the joint limits), and the physics runs until the servos settle,
the commands rate-limited to Pepper's speeds; the simulated robot time is in
``info``. The percept becomes the 6-D state through the same
:mod:`pepper_mj.observation` functions the robot uses; rewards, termination
and success come from :mod:`pepper_mj.task`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from pepper_mj import pepper, settings
from pepper_mj.actions import N_ACTIONS, Action, joint_step, to_action
from pepper_mj.checks import SettingError
from pepper_mj.episode import Episode
from pepper_mj.observation import Observation, observation_space
from pepper_mj.scenes.paper import DEFAULT_SAMPLER, SamplerConfig
from pepper_mj.scenes.scene import SCENARIO_NAMES
from pepper_mj.scenes.source import episode_scene
from pepper_mj.task import DEFAULT_TASK, Percept, Pose, TaskConfig, follow_camera
from pepper_mj.worlds.mjcf import mujoco
from pepper_mj.worlds.options import WorldOptions
from pepper_mj.worlds.pepper_sim import JOINTS, PepperSim
from pepper_mj.worlds.sim_config import SimConfig

log = logging.getLogger("pepper_mj")

RENDER_CAMERAS = ("composite", "head", "overview")


knob = settings.knob


@dataclass(frozen=True)
class MujocoConfig:
    """The 3-D world's parameters; the task and the scene sampler are the panorama's."""

    sim: SimConfig = field(default_factory=SimConfig)
    """The simulated robot: sound model, servo speeds, face detector."""
    task: TaskConfig = DEFAULT_TASK
    sampler: SamplerConfig = DEFAULT_SAMPLER
    max_episode_steps: int = knob(pepper.MAX_EPISODE_STEPS, low=1, high=1_000_000)
    wait_s: float = knob(0.2, above=0.0)
    """How long WAIT lets the world run."""
    max_motion_s: float = knob(3.0, above=0.0)
    """A motion ends after this long even if the servos have not settled."""
    render_width: int = knob(320, low=1, high=8192)
    render_height: int = knob(240, low=1, high=8192)
    render_camera: str = "composite"
    """composite (head camera | overview side by side), head, or overview."""

    def __post_init__(self) -> None:
        settings.check(self)
        follow_camera(self, self.sim.camera_range)
        if self.render_camera not in RENDER_CAMERAS:
            raise SettingError("MujocoConfig.render_camera",
                               f"must be one of {RENDER_CAMERAS}, got {self.render_camera!r}")
        if self.sampler.literal_probability:
            raise ValueError("the paper-literal sampler draws panorama points, which the MuJoCo world cannot "
                             "place as bodies: use it in the panorama")


def perform(sim: PepperSim, action: Action, config: MujocoConfig) -> None:
    """Carry out one of the nine actions on the simulated robot: a joint step (the table in
    :func:`pepper_mj.actions.joint_step`) run until the servos settle, the home pose for RESET,
    the wave for INTERACT, ``config.wait_s`` of the world for WAIT."""
    if action is Action.RESET:
        for joint in JOINTS:
            sim.set_joint_target(joint, 0.0)
        sim.move(config.max_motion_s)
    elif action is Action.INTERACT:
        sim.wave()
    elif action is Action.WAIT:
        sim.run(config.wait_s)
    else:
        joint, delta = joint_step(action)
        sim.set_joint_target(joint, sim.joint_targets()[JOINTS.index(joint)] + delta)
        sim.move(config.max_motion_s)


class MujocoEnv(gym.Env):
    """Pepper's active-perception task in MuJoCo; the same spaces, actions and task as the panorama.

    ``reset(options={"scenario": k})`` builds paper scenario k physically;
    ``reset(options={"scene": {...}})`` (or a Scene) builds an explicit scene.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, config: MujocoConfig | None = None, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = WorldOptions(**options).apply(config or MujocoConfig())
        self.render_mode = render_mode
        self.observation_space = observation_space(self.config.task.state)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.sim = PepperSim(self.config.sim)
        self.episode: Episode | None = None
        """The episode under way (None: reset() first)."""
        self._last_action: Action | None = None
        self._percept = Percept(Observation(), Pose())
        self._seen: int | None = None
        """Index of the person whose face or body the latest state holds."""
        self._renderer: Any = None

    @property
    def model(self) -> mujoco.MjModel:
        return self.sim.model

    @property
    def data(self) -> mujoco.MjData:
        return self.sim.data

    @property
    def percept(self) -> Percept:
        """The latest state and pose (what the task module judged)."""
        return self._percept

    # -- Gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        scene = episode_scene(options, self.np_random, self.config.sampler)
        self.sim.stage(scene, self.np_random)
        self.episode = Episode(scene, self.config.task, self.config.max_episode_steps)
        self._last_action = None
        self._sense()
        return self._state(), {"scenario": scene.scenario, "expected": scene.expected.value}

    def _sense(self) -> None:
        sensed = self.sim.sense()
        self._percept, self._seen = sensed.percept(), sensed.person

    def _state(self) -> np.ndarray:
        """The policy's input: the 6-D state, with the cues the task asks for."""
        return self._percept.obs.to_array(self.config.task.state)

    def step(self, action: Any):
        episode = self.episode
        if episode is None or episode.ended:
            raise gym.error.ResetNeeded("the episode has ended (or not begun): call reset() before step()")
        action = to_action(action)
        self._last_action = action
        sim = self.sim
        start_time = sim.time
        perform(sim, action, self.config)
        prev, prev_seen = self._percept, self._seen
        if sim.fault is None:
            self._sense()
        else:
            log.warning("MuJoCo world fault, episode ended: %s", sim.fault)
        result, truncated, info = episode.step(prev, prev_seen, action, None if sim.fault else self._percept)
        info.update(step_time_s=sim.time - start_time, robot_time_s=sim.time)
        if sim.fault is not None:
            info["fault"] = sim.fault
        return self._state(), result.reward, result.terminated, truncated, info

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

    def snapshot(self) -> dict[str, Any]:
        """The scene in the panorama's terms (body-frame bearings, 0..135 elevations), for drawings."""
        sim = self.sim
        pose = sim.pose()
        camera_height = sim.camera_height_m()

        def panorama_point(point: np.ndarray) -> tuple[float, float]:
            bearing = pepper.wrap_deg(math.degrees(math.atan2(point[1], point[0])) - pose.body_yaw)
            elevation = math.degrees(math.atan2(point[2] - camera_height, math.hypot(point[0], point[1])))
            return bearing, pepper.VIEW_REFERENCE_Y_DEG + elevation

        points = sim.people_points()
        return {
            "pose": pose,
            "obs": self._percept.obs,
            "faces": [panorama_point(face) for face, _ in points],
            "bodies": [panorama_point(body) for _, body in points],
            "sound": sim.localizer.theta_bearing_deg(pose.body_yaw),
            "scenario": sim.scene.scenario,
            "scenario_name": SCENARIO_NAMES.get(sim.scene.scenario, "custom scene"),
            "step": 0 if self.episode is None else self.episode.steps,
            "action": None if self._last_action is None else self._last_action.name,
            "view": (pepper.VIEW_WIDTH_DEG, pepper.VIEW_HEIGHT_DEG),
            "head_limit": self.config.task.head_yaw_limit_deg,
        }
