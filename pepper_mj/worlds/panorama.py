"""The paper's 2-D virtual environment (Section III.B, Fig. 2) as a Gymnasium env.

Pepper's surroundings are flattened into a 360 x 135 deg panorama drawn in the
robot's body frame: x is the bearing from the body's front (positive left, so
x grows to the left in the picture), y the elevation on the paper's 0..135
scale with the straight-ahead view at y = 65. The view is a 55.7 x 43.7 deg
rectangle centred on (mu_x, mu_y) = (head yaw, 65 + look-up angle). Turning the
body shifts the whole world by the opposite bearing; turning the head moves the
rectangle between the head limits.

People and sounds come from a :class:`~pepper_mj.scenes.scene.Scene`; each person
is projected to a face and a body dot from their distance and stature, and
walkers move ``action_s`` seconds along their waypoints per action. The
sonar looks along the body's front (a 60 deg cone) and reads the nearest
person in it. Rewards, termination and success come from :mod:`pepper_mj.task`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np

from pepper_mj import pepper, settings
from pepper_mj.actions import (
    BODY_STEP_DEG,
    HEAD_PITCH_STEP_DEG,
    HEAD_YAW_STEP_DEG,
    N_ACTIONS,
    Action,
    pose_delta,
    to_action,
)
from pepper_mj.checks import SettingError
from pepper_mj.episode import Episode
from pepper_mj.hearing.calibration import check_room, draw_error_deg
from pepper_mj.observation import (
    NO_SOUND,
    NOT_SEEN,
    BodyMotion,
    Observation,
    image_offsets,
    observation_space,
    offset_angles,
    sonar_state,
    sound_state,
)
from pepper_mj.scenes.paper import DEFAULT_SAMPLER, SamplerConfig
from pepper_mj.scenes.people import Person
from pepper_mj.scenes.projection import camera_distance_m, elevation_deg, panorama_body, panorama_face
from pepper_mj.scenes.scene import SCENARIO_NAMES, PanoramaPoints, Scene
from pepper_mj.scenes.source import episode_scene
from pepper_mj.scenes.walking import bearing_point, standing_at, walk
from pepper_mj.sensors import body_in_range, face_resolved, sonar_reading_m
from pepper_mj.task import DEFAULT_TASK, Percept, Pose, TaskConfig, follow_camera
from pepper_mj.worlds.options import WorldOptions
from pepper_mj.worlds.panorama_drawing import PanoramaFigure

_wrap = pepper.wrap_deg


knob = settings.knob


@dataclass(frozen=True)
class PanoramaConfig:
    """Everything the panorama world is parameterised by; defaults are the paper's."""

    view_width_deg: float = knob(pepper.VIEW_WIDTH_DEG, above=0.0, high=360.0)
    """Width of the view rectangle (the paper's 55.7 deg)."""
    view_height_deg: float = knob(pepper.VIEW_HEIGHT_DEG, above=0.0, high=pepper.PANORAMA_HEIGHT_DEG)
    """Height of the view rectangle (43.7 deg)."""
    body_step_deg: float = knob(BODY_STEP_DEG, above=0.0)
    head_yaw_step_deg: float = knob(HEAD_YAW_STEP_DEG, above=0.0)
    pitch_step_deg: float = knob(HEAD_PITCH_STEP_DEG, above=0.0)
    sonar_half_cone_deg: float = knob(pepper.SONAR_CONE_DEG / 2, above=0.0, high=180.0)
    """The sonar sees people within this bearing of the body's front."""
    max_episode_steps: int = knob(pepper.MAX_EPISODE_STEPS, low=1, high=1_000_000)
    action_s: float = knob(0.2, above=0.0)
    """Seconds of the world one action takes, for people walking their waypoints (the MuJoCo
    world's WAIT; its head and body steps take about as long)."""
    sound_noise_deg: float = knob(0.0, low=0.0)
    """Beyond the paper (closing the sim-to-sim gap): Gaussian error of the held sound bearing,
    drawn once per episode, like the MuJoCo localiser's last reading (0 = the paper's exact sound)."""
    sound_outlier_probability: float = knob(0.0, low=0.0, high=1.0)
    """Beyond the paper: the share of episodes whose held bearing errs by up to ``sound_outlier_deg``
    (uniformly) instead of ``sound_noise_deg``: a reading mirrored front to back, or a few noisy
    ones, leave the MuJoCo localiser's and a real Pepper's held bearing 20-50 deg off the caller."""
    sound_outlier_deg: float = knob(50.0, low=0.0, high=180.0)
    sound_error_table: str = ""
    """Beyond the paper: draw each episode's held-bearing error from this room of the acoustic
    hearing's calibration (``pepper_mj.hearing.calibration``: ``rt60-0.6`` ...) instead of
    ``sound_noise_deg`` and the outliers."""
    detection_jitter: float = knob(0.0, low=0.0)
    """Beyond the paper: Gaussian noise (normalised image units) on every seen face and body offset."""
    start_pitch_steps: int = knob(0, low=0, high=100)
    """Beyond the paper: half of the episodes start with the view pitched 1..N LOOK steps up or down
    (a robot may begin looking anywhere, e.g. after tracking someone); 0 = the paper's neutral start."""
    body_band: bool = False
    """Beyond the paper: as in the MuJoCo world, a body whose centre has left the view is still
    reported, at the view's edge, while the middle of the torso (``pepper.BODY_DETECTION_BAND`` of
    stature either side of the centre) is in view; the paper's body is a point."""
    camera_range: bool = False
    """Beyond the paper, as in the MuJoCo world: faces only as far as the camera resolves them and
    bodies within ALPeoplePerception's range (:func:`pepper_mj.sensors.face_resolved`,
    :func:`pepper_mj.sensors.body_in_range`), and watching judged by the body beyond
    (``TaskConfig.body_watching``, which follows this)."""
    paper_camera_probability: float = knob(0.0, low=0.0, high=1.0)
    """Beyond the paper, with ``camera_range``: this share of the episodes sees with the paper's camera
    instead (faces at any distance, watching judged by the face), so a policy trained for Pepper's
    camera also meets the far faces of the paper's own world."""
    task: TaskConfig = DEFAULT_TASK
    sampler: SamplerConfig = DEFAULT_SAMPLER

    def __post_init__(self) -> None:
        settings.check(self)
        follow_camera(self, self.camera_range)
        if self.sound_error_table:
            check_room(self.sound_error_table)
            if self.sound_noise_deg or self.sound_outlier_probability:
                raise SettingError("PanoramaConfig.sound_error_table", "draws the held error from acoustic hearing's "
                                 "calibration: leave sound_noise_deg and sound_outlier_probability at 0")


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
    body_in_range: bool = True
    """Within the person detector's range (always, but for a camera with ``camera_range``)."""

    @classmethod
    def of(cls, person: Person, points: PanoramaPoints | None = None, camera_range: bool = False) -> Target:
        """Where a person of the scene stands on the panorama: by their figure, or at the points the
        paper-literal sampler drew for them; with ``camera_range``, what Pepper's camera resolves of them."""
        resolved = in_range = True
        if camera_range:
            resolved = face_resolved(camera_distance_m(person.face_height_m, person.distance_m))
            in_range = body_in_range(camera_distance_m(person.body_height_m, person.distance_m))
        if points is not None:
            return cls(person.azimuth_deg, points.face_y, points.body_y, person.sonar_range_m, resolved,
                       points.face_dx, body_in_range=in_range)
        band = pepper.BODY_DETECTION_BAND * person.height_m
        torso_y = tuple(pepper.VIEW_REFERENCE_Y_DEG + elevation_deg(person.body_height_m + dz, person.distance_m)
                        for dz in (-band, band))
        facing = abs(pepper.wrap_deg(person.facing_deg)) <= pepper.FACE_DETECTION_MAX_TURN_DEG
        return cls(person.azimuth_deg, panorama_face(person)[1], panorama_body(person)[1], person.sonar_range_m,
                   facing and resolved, torso_y=torso_y, body_in_range=in_range)


class PanoramaEnv(gym.Env):
    """Pepper's active-perception task on the paper's panorama.

    ``reset(options={"scenario": k})`` forces paper scenario k (1..5), and
    ``reset(options={"scene": Scene(...)})`` runs an explicit scene; otherwise
    the scenario is drawn uniformly, as in the paper's training.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 8}

    def __init__(self, config: PanoramaConfig | None = None, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = WorldOptions(**options).apply(config or PanoramaConfig())
        self._deltas = {
            a: pose_delta(a, self.config.body_step_deg, self.config.head_yaw_step_deg, self.config.pitch_step_deg)
            for a in Action
        }
        self.render_mode = render_mode
        self.observation_space = observation_space(self.config.task.state)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.scene = Scene()
        self._targets: tuple[Target, ...] = ()
        self._walkers: dict[int, tuple[np.ndarray, int]] = {}
        """Person index -> (floor position, next waypoint) of everyone walking."""
        self._floor: list[np.ndarray] = []
        """Every person's floor position now (the motion cue's input)."""
        self._motion = BodyMotion()
        self._camera_range = self.config.camera_range
        """The episode's camera (``paper_camera_probability`` may draw the paper's)."""
        self._time_s = 0.0
        self._sound_azimuth: float | None = None
        self._pose = Pose()
        self._percept = Percept(Observation(), self._pose)
        self._seen: int | None = None
        """Index of the person whose face or body the latest state holds."""
        self.episode: Episode | None = None
        """The episode under way (None: reset() first)."""
        self._last_action: Action | None = None
        self._figure: Any = None

    # -- Gymnasium API -------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        scene = episode_scene(options, self.np_random, self.config.sampler)
        self._load(scene)
        if self.render_mode == "human":
            self.render()
        return self._state(), {"scenario": scene.scenario, "expected": scene.expected.value}

    def _state(self) -> np.ndarray:
        """The policy's input: the 6-D state, with the cues the task asks for."""
        return self._percept.obs.to_array(self.config.task.state)

    def step(self, action: Any):
        episode = self.episode
        if episode is None or episode.ended:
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
        self._time_s += self.config.action_s
        self._walk(self.config.action_s)
        obs, self._seen = self._observe(new_pose)
        self._percept = Percept(obs, new_pose)
        self._last_action = action
        result, truncated, info = episode.step(prev, prev_seen, action, self._percept)
        if self.render_mode == "human":
            self.render()
        return self._state(), result.reward, result.terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("PanoramaEnv.render() called without a render_mode")
            return None
        if self._figure is None:
            self._figure = PanoramaFigure(interactive=self.render_mode == "human")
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
            "step": 0 if self.episode is None else self.episode.steps,
            "action": None if self._last_action is None else self._last_action.name,
            "view": (self.config.view_width_deg, self.config.view_height_deg),
            "head_limit": self.config.task.head_yaw_limit_deg,
        }

    def _sound_error_deg(self, azimuth_deg: float) -> float:
        """The held bearing's error for one episode of a source at ``azimuth_deg`` (no draw where the
        config has none)."""
        cfg = self.config
        if cfg.sound_error_table:
            return draw_error_deg(cfg.sound_error_table, azimuth_deg, self.np_random)
        if cfg.sound_outlier_probability > 0 and self.np_random.random() < cfg.sound_outlier_probability:
            return float(self.np_random.uniform(-cfg.sound_outlier_deg, cfg.sound_outlier_deg))
        return float(self.np_random.normal(0.0, cfg.sound_noise_deg)) if cfg.sound_noise_deg > 0 else 0.0

    def _load(self, scene: Scene) -> None:
        """Stage ``scene``: its people where their figures (or the paper-literal sampler's points) put
        them on the panorama."""
        cfg = self.config
        self.scene = scene
        self._camera_range = cfg.camera_range and not (
            cfg.paper_camera_probability > 0 and self.np_random.random() < cfg.paper_camera_probability)
        camera = self._camera_range
        task = cfg.task if camera == cfg.camera_range else replace(cfg.task, body_watching=camera)
        self.episode = Episode(scene, task, cfg.max_episode_steps)
        points = scene.points or (None,) * len(scene.people)
        self._targets = tuple(Target.of(p, q, camera) for p, q in zip(scene.people, points, strict=True))
        self._floor = [bearing_point(p.azimuth_deg, p.distance_m) for p in scene.people]
        self._walkers = {} if scene.points is not None else {
            i: (self._floor[i], 0) for i, p in enumerate(scene.people) if p.waypoints
        }
        self._motion.clear()
        self._time_s = 0.0
        self._sound_azimuth = scene.sound_azimuth_deg
        if self._sound_azimuth is not None:
            self._sound_azimuth += self._sound_error_deg(self._sound_azimuth)
        self._pose = Pose()
        k = self.config.start_pitch_steps
        if k and self.np_random.random() < 0.5:
            steps = int(self.np_random.integers(1, k + 1)) * int(self.np_random.choice((-1, 1)))
            self._pose = Pose(view_y=pepper.VIEW_REFERENCE_Y_DEG + steps * self.config.pitch_step_deg)
        self._last_action = None
        obs, self._seen = self._observe(self._pose)
        self._percept = Percept(obs, self._pose)

    def _walk(self, seconds: float) -> None:
        """Move the walkers' dots ``seconds`` along their waypoints (:func:`pepper_mj.scenes.walking.walk`)."""
        if not self._walkers:
            return
        targets = list(self._targets)
        for i, (position, progress) in self._walkers.items():
            person = self.scene.people[i]
            position, progress, heading = walk(person, position, progress, seconds)
            self._walkers[i] = (position, progress)
            self._floor[i] = position
            targets[i] = Target.of(standing_at(person, position, heading), camera_range=self._camera_range)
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
            body_seen = t.body_in_range and abs(body_beta) <= half_h and abs(alpha) <= half_w
            if not body_seen and cfg.body_band and t.torso_y is not None and t.body_in_range and abs(alpha) <= half_w:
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
        motion = self._motion.update(self._time_s, seen, None if seen is None else self._floor[seen])
        return Observation(face[0], face[1], body[0], body[1], sound, d, voice, motion), seen
