"""The paper's 2-D virtual environment (Section III.B, Fig. 2) as a Gymnasium env.

Pepper's surroundings are flattened into a 360 x 135 deg panorama drawn in the
robot's body frame: x is the bearing from the body's front (positive left, so
x grows to the left in the picture), y the elevation on the paper's 0..135
scale with the straight-ahead view at y = 65. The view is a 55.7 x 43.7 deg
rectangle centred on (mu_x, mu_y) = (head yaw, 65 + look-up angle). Turning the
body shifts the whole world by the opposite bearing; turning the head moves the
rectangle between the head limits.

People and sounds come from a :class:`~pepper_mj.scenarios.Scene`; each person
is projected to a face and a body dot from their distance and stature, and
walkers move ``action_s`` seconds along their waypoints per action. The
sonar looks along the body's front (a 60 deg cone) and reads the nearest
person in it. Rewards, termination and success come from :mod:`pepper_mj.task`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import numpy as np

from pepper_mj import spec
from pepper_mj.actions import (
    BODY_STEP_DEG,
    HEAD_PITCH_STEP_DEG,
    HEAD_YAW_STEP_DEG,
    N_ACTIONS,
    Action,
    pose_delta,
    to_action,
)
from pepper_mj.observation import (
    NO_SOUND,
    NOT_SEEN,
    Observation,
    image_offsets,
    observation_space,
    offset_angles,
    sonar_state,
    sound_state,
)
from pepper_mj.scenarios import (
    DEFAULT_SAMPLER,
    SCENARIO_NAMES,
    Person,
    SamplerConfig,
    Scene,
    bearing_point,
    elevation_deg,
    panorama_body,
    panorama_face,
    standing_at,
    walk,
)
from pepper_mj.scene_files import scene_from_options
from pepper_mj.sensors import sonar_reading_m
from pepper_mj.task import (
    DEFAULT_TASK,
    Percept,
    Pose,
    TaskConfig,
    end_step,
    faced_the_voice,
    greeted,
    judge,
    with_voice_cue,
)
from pepper_mj.worlds.panorama_literal import sample_literal

_wrap = spec.wrap_deg


@dataclass(frozen=True)
class PanoramaConfig:
    """Everything the panorama world is parameterised by; defaults are the paper's."""

    view_width_deg: float = spec.VIEW_WIDTH_DEG
    """Width of the view rectangle (the paper's 55.7 deg)."""
    view_height_deg: float = spec.VIEW_HEIGHT_DEG
    """Height of the view rectangle (43.7 deg)."""
    body_step_deg: float = BODY_STEP_DEG
    head_yaw_step_deg: float = HEAD_YAW_STEP_DEG
    pitch_step_deg: float = HEAD_PITCH_STEP_DEG
    sonar_half_cone_deg: float = spec.SONAR_CONE_DEG / 2
    """The sonar sees people within this bearing of the body's front."""
    max_episode_steps: int = spec.MAX_EPISODE_STEPS
    action_s: float = 0.2
    """Seconds of the world one action takes, for people walking their waypoints (the MuJoCo
    world's WAIT; its head and body steps take about as long)."""
    sound_noise_deg: float = 0.0
    """Beyond the paper (closing the sim-to-sim gap): Gaussian error of the held sound bearing,
    drawn once per episode, like the MuJoCo localiser's last reading (0 = the paper's exact sound)."""
    sound_outlier_probability: float = 0.0
    """Beyond the paper: the share of episodes whose held bearing errs by up to ``sound_outlier_deg``
    (uniformly) instead of ``sound_noise_deg``: a reading mirrored front to back, or a few noisy
    ones, leave the MuJoCo localiser's and a real Pepper's held bearing 20-50 deg off the caller."""
    sound_outlier_deg: float = 50.0
    detection_jitter: float = 0.0
    """Beyond the paper: Gaussian noise (normalised image units) on every seen face and body offset."""
    start_pitch_steps: int = 0
    """Beyond the paper: half of the episodes start with the view pitched 1..N LOOK steps up or down
    (a robot may begin looking anywhere, e.g. after tracking someone); 0 = the paper's neutral start."""
    literal_probability: float = 0.0
    """Beyond the project's own sampler: with this probability a paper scenario (drawn or asked for by
    ``{"scenario": k}``) is drawn by the paper's rules of Section III.C taken literally and
    independently (:mod:`pepper_mj.worlds.panorama_literal`); 1 = always."""
    literal_d: tuple[float, float] = (0.0, 1.0)
    """The paper-literal sampler's range of d (the paper: uniform over [0, 1])."""
    keep_waiting_probability: float = 0.0
    """Beyond the paper: the share of episodes in which waiting does not end the episode
    (``Scene.keep_waiting``), whatever the scene. On a robot, watching someone is WAIT after WAIT
    until something changes (the virtual Pepper judges it after 3 s without a move); a policy that
    reads its last action must also learn what to do after a rightful WAIT, which the paper's
    static scenes, ended by that WAIT, never show it."""
    body_band: bool = False
    """Beyond the paper: as in the MuJoCo world, a body whose centre has left the view is still
    reported, at the view's edge, while the middle of the torso (``spec.BODY_DETECTION_BAND`` of
    stature either side of the centre) is in view; the paper's body is a point (row 40)."""
    task: TaskConfig = DEFAULT_TASK
    sampler: SamplerConfig = DEFAULT_SAMPLER

    def __post_init__(self) -> None:
        low, high = self.literal_d
        if not (0.0 <= self.literal_probability <= 1.0 and 0.0 <= low <= high <= 1.0):
            raise ValueError("PanoramaConfig.literal_probability must be in [0, 1] and literal_d within [0, 1]")
        for name in ("sound_outlier_probability", "keep_waiting_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"PanoramaConfig.{name} must be in [0, 1]")
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                continue
            noise = f.name in ("sound_noise_deg", "detection_jitter", "start_pitch_steps", "literal_probability",
                               "sound_outlier_probability", "keep_waiting_probability")
            if not math.isfinite(value) or value < 0 or (value == 0 and not noise):
                kind = "non-negative" if noise else "positive"
                raise ValueError(f"PanoramaConfig.{f.name} must be a {kind} finite number, got {value!r}")


@dataclass(frozen=True, slots=True)
class Target:
    """A person on the panorama: body bearing (B_x), face and body heights (F_y, B_y), the sonar
    range to them, whether they show their face, and how far the face is off the body in x."""

    azimuth: float
    face_y: float
    body_y: float
    sonar_range: float
    shows_face: bool
    """Facing the robot closely enough for a face detector (a turned back shows none)."""
    face_dx: float = 0.0
    """F_x - B_x (the project's figures stand upright: 0; the paper-literal sampler draws +-2 deg)."""
    torso_y: tuple[float, float] | None = None
    """Panorama y of the bottom and top of the torso's middle band (None: the body is a point)."""

    @classmethod
    def of(cls, person: Person) -> Target:
        """Where a person of the scene stands on the panorama."""
        band = spec.BODY_DETECTION_BAND * person.height_m
        torso_y = tuple(spec.VIEW_REFERENCE_Y_DEG + elevation_deg(person.body_height_m + dz, person.distance_m)
                        for dz in (-band, band))
        return cls(person.azimuth_deg, panorama_face(person)[1], panorama_body(person)[1], person.sonar_range_m,
                   abs(spec.wrap_deg(person.facing_deg)) <= spec.FACE_DETECTION_MAX_TURN_DEG, torso_y=torso_y)


class PanoramaEnv(gym.Env):
    """Pepper's active-perception task on the paper's panorama.

    ``reset(options={"scenario": k})`` forces paper scenario k (1..5), and
    ``reset(options={"scene": Scene(...)})`` runs an explicit scene; otherwise
    the scenario is drawn uniformly, as in the paper's training.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 8}

    def __init__(self, config: PanoramaConfig | None = None, render_mode: str | None = None,
                 voice_cue: bool = False) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = with_voice_cue(config or PanoramaConfig(), voice_cue)
        self._deltas = {
            a: pose_delta(a, self.config.body_step_deg, self.config.head_yaw_step_deg, self.config.pitch_step_deg)
            for a in Action
        }
        self.render_mode = render_mode
        self.observation_space = observation_space(self.config.task.voice_cue)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.scene = Scene()
        self._task = self.config.task
        self._targets: tuple[Target, ...] = ()
        self._walkers: dict[int, tuple[np.ndarray, int]] = {}
        """Person index -> (floor position, next waypoint) of everyone walking."""
        self._sound_azimuth: float | None = None
        self._pose = Pose()
        self._percept = Percept(Observation(), self._pose)
        self._seen: int | None = None
        """Index of the person whose face or body the latest state holds."""
        self._ended = True  # no episode yet: reset() first
        self._steps = 0
        self._last_action: Action | None = None
        self._figure: Any = None

    # -- Gymnasium API -------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        scene = scene_from_options(options, self.np_random, self.config.sampler)
        targets = None  # a paper scenario may be redrawn by the paper's rules, taken literally
        literal = self.config.literal_probability
        if scene.scenario and literal and self.np_random.random() < literal:
            scene, targets = sample_literal(scene.scenario, self.np_random, self.config)
        self._load(scene.waiting_kept(self.config.keep_waiting_probability, self.np_random), targets)
        if self.render_mode == "human":
            self.render()
        return self._state(), {"scenario": scene.scenario, "expected": scene.expected.value}

    def _state(self) -> np.ndarray:
        """The policy's input: the 6-D state, with the voice cue when the task asks for it."""
        return self._percept.obs.to_array(self.config.task.voice_cue)

    def step(self, action: Any):
        if self._ended:
            raise gym.error.ResetNeeded("the episode has ended (or not begun): call reset() before step()")
        action = to_action(action)
        if action is Action.RESET:
            new_pose = Pose()
        else:
            pose = self._pose
            body, head, up = self._deltas[action]
            new_pose = Pose(pose.body_yaw + body, pose.head_yaw + head, pose.view_y + up)
        prev, prev_seen = self._percept, self._seen
        self._pose = new_pose
        self._walk(self.config.action_s)
        obs, self._seen = self._observe(new_pose)
        self._percept = Percept(obs, new_pose)
        self._steps += 1
        self._last_action = action
        scene = self.scene
        faced = greeted(prev, prev_seen)
        result = judge(prev, action, self._percept, self._task, faced == scene.target, self._voice_faced)
        self._voice_faced = faced_the_voice(self._voice_faced, prev)
        truncated, info = end_step(result, self._steps, self.config.max_episode_steps, scene.scenario,
                                   scene.expected, faced, scene.target)
        self._ended = result.terminated or truncated
        if self.render_mode == "human":
            self.render()
        return self._state(), result.reward, result.terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("PanoramaEnv.render() called without a render_mode")
            return None
        from pepper_mj.worlds import panorama_drawing

        if self._figure is None:
            self._figure = panorama_drawing.PanoramaFigure(interactive=self.render_mode == "human")
        frame = self._figure.draw(self.snapshot())
        return frame if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        if self._figure is not None:
            self._figure.close()
            self._figure = None

    # -- world ---------------------------------------------------------------------
    @property
    def percept(self) -> Percept:
        """The latest state and pose (what the task module judged)."""
        return self._percept

    def snapshot(self) -> dict[str, Any]:
        """Everything a drawing needs, in the body frame of the panorama."""
        body_yaw = self._pose.body_yaw
        return {
            "pose": self._pose,
            "obs": self._percept.obs,
            "faces": [(_wrap(t.azimuth + t.face_dx - body_yaw), t.face_y) for t in self._targets],
            "bodies": [(_wrap(t.azimuth - body_yaw), t.body_y) for t in self._targets],
            "sound": None if self._sound_azimuth is None else _wrap(self._sound_azimuth - body_yaw),
            "scenario": self.scene.scenario,
            "scenario_name": SCENARIO_NAMES.get(self.scene.scenario, "custom scene"),
            "step": self._steps,
            "action": None if self._last_action is None else self._last_action.name,
            "view": (self.config.view_width_deg, self.config.view_height_deg),
            "head_limit": self.config.task.head_yaw_limit_deg,
        }

    def _sound_error_deg(self) -> float:
        """The held bearing's error for one episode (no draw where the config has none)."""
        cfg = self.config
        if cfg.sound_outlier_probability > 0 and self.np_random.random() < cfg.sound_outlier_probability:
            return float(self.np_random.uniform(-cfg.sound_outlier_deg, cfg.sound_outlier_deg))
        return float(self.np_random.normal(0.0, cfg.sound_noise_deg)) if cfg.sound_noise_deg > 0 else 0.0

    def _load(self, scene: Scene, targets: tuple[Target, ...] | None = None) -> None:
        """Stage ``scene``; ``targets`` (the paper-literal sampler's) place its people on the panorama
        instead of their figures."""
        self.scene = scene
        self._task = scene.task(self.config.task)
        self._targets = targets if targets is not None else tuple(Target.of(p) for p in scene.people)
        self._walkers = {} if targets is not None else {
            i: (bearing_point(p.azimuth_deg, p.distance_m), 0) for i, p in enumerate(scene.people) if p.waypoints
        }
        self._voice_faced = False
        self._sound_azimuth = scene.sound_azimuth_deg
        if self._sound_azimuth is not None:
            self._sound_azimuth += self._sound_error_deg()
        self._pose = Pose()
        k = self.config.start_pitch_steps
        if k and self.np_random.random() < 0.5:
            steps = int(self.np_random.integers(1, k + 1)) * int(self.np_random.choice((-1, 1)))
            self._pose = Pose(view_y=spec.VIEW_REFERENCE_Y_DEG + steps * self.config.pitch_step_deg)
        self._steps = 0
        self._ended = False
        self._last_action = None
        obs, self._seen = self._observe(self._pose)
        self._percept = Percept(obs, self._pose)

    def _walk(self, seconds: float) -> None:
        """Move the walkers' dots ``seconds`` along their waypoints (:func:`pepper_mj.scenarios.walk`)."""
        if not self._walkers:
            return
        targets = list(self._targets)
        for i, (position, progress) in self._walkers.items():
            person = self.scene.people[i]
            position, progress, heading = walk(person, position, progress, seconds)
            self._walkers[i] = (position, progress)
            targets[i] = Target.of(standing_at(person, position, heading))
        self._targets = tuple(targets)

    def _offsets(self, alpha: float, beta: float) -> tuple[float, float]:
        """Eq. 1-2 offsets of a seen target, with the configured detection jitter."""
        jitter = self.config.detection_jitter
        if jitter > 0:
            dx, dy = self.np_random.normal(0.0, jitter, 2)
            d_alpha, d_beta = offset_angles(dx, dy)
            alpha += d_alpha
            beta += d_beta
        return image_offsets(alpha, beta)

    def _observe(self, pose: Pose) -> tuple[Observation, int | None]:
        """Project the scene into the view, the sonar cone and the sound bearing. Of several people
        in view the state holds the nearest (as the who-to-greet rule asks); returns its index."""
        cfg = self.config
        half_w = 0.5 * cfg.view_width_deg
        half_h = 0.5 * cfg.view_height_deg
        face = body = (NOT_SEEN, NOT_SEEN)
        seen: int | None = None
        nearest = math.inf
        sonar_range = math.inf
        for i, t in enumerate(self._targets):
            bearing = _wrap(t.azimuth - pose.body_yaw)
            if abs(bearing) <= cfg.sonar_half_cone_deg and t.sonar_range < sonar_range:
                sonar_range = t.sonar_range
            alpha = _wrap(bearing - pose.head_yaw)
            face_alpha = _wrap(alpha + t.face_dx)
            if t.sonar_range >= nearest:
                continue
            face_beta = pose.view_y - t.face_y
            body_beta = pose.view_y - t.body_y
            face_seen = t.shows_face and abs(face_beta) <= half_h and abs(face_alpha) <= half_w
            body_seen = abs(body_beta) <= half_h and abs(alpha) <= half_w
            if not body_seen and cfg.body_band and t.torso_y is not None and abs(alpha) <= half_w:
                low, high = t.torso_y  # the torso's middle in view: the body is reported at the view's edge
                if high >= pose.view_y - half_h and low <= pose.view_y + half_h:
                    body_seen, body_beta = True, min(max(body_beta, -half_h), half_h)
            if face_seen or body_seen:
                nearest, seen = t.sonar_range, i
                face = self._offsets(face_alpha, face_beta) if face_seen else (NOT_SEEN, NOT_SEEN)
                body = self._offsets(alpha, body_beta) if body_seen else (NOT_SEEN, NOT_SEEN)
        sound = NO_SOUND if self._sound_azimuth is None else sound_state(self._sound_azimuth - pose.body_yaw)
        d = sonar_state(sonar_reading_m(sonar_range if sonar_range < math.inf else None))
        voice = float(sound != NO_SOUND and self.scene.sound_is_voice)
        return Observation(face[0], face[1], body[0], body[1], sound, d, voice), seen
