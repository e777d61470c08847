"""Pepper in MuJoCo, without a task: the model, the servos, the control tick and the sensing.

This is dm_control's Physics half. :class:`PepperSim` owns the compiled scene
(Pepper plus the people, sound and obstacle slots of
:mod:`pepper_mj.worlds.mjcf`), moves the servo commands towards their
targets at Pepper's speeds every 20 ms tick (ALMotion runs at 50 Hz), walks
the people, and senses: camera frustum plus occlusion rays for faces and
bodies, a ray fan for the front sonar (:mod:`pepper_mj.sensors`), a held sound
bearing from the model or the microphones (:mod:`pepper_mj.hearing`); what the
head camera sees is :mod:`pepper_mj.worlds.head_camera`'s. Two
drivers hold one:

* :class:`pepper_mj.worlds.mujoco.MujocoEnv` turns the nine discrete actions
  into joint steps and judges each step with :mod:`pepper_mj.task`;
* the virtual NAOqi robot (:mod:`pepper_mj.naoqi.virtual`) turns ALMotion calls
  into servo targets tick by tick and writes what is sensed into ALMemory.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from pepper_mj import pepper
from pepper_mj.hearing import AcousticLocalizer
from pepper_mj.observation import Angles, BodyMotion, sensed_state
from pepper_mj.scenes.people import Person
from pepper_mj.scenes.scene import Scene
from pepper_mj.sensors import (
    Capture,
    Ears,
    SoundLocalizer,
    cone_directions,
    sonar_range_m,
    sonar_reading_m,
)
from pepper_mj.task import Percept, Pose
from pepper_mj.worlds.head_camera import HeadCamera
from pepper_mj.worlds.mjcf import RAY_GROUPS, SceneSlots, build_model, mujoco, walk_people
from pepper_mj.worlds.sim_config import SimConfig

"""Points up and down the middle of the torso (fractions of stature from the body centre), nearest the
centre first: where a person detector finds the body."""
JOINTS = ("BaseYaw", "HeadYaw", "HeadPitch")
"""The joints the task moves, in NAOqi's names and signs (positive pitch looks down)."""
ARM_JOINTS = ("RShoulderPitch", "RShoulderRoll", "RElbowRoll")
MAX_SPEED_RAD_S = {"BaseYaw": pepper.BASE_ANGULAR_SPEED_MAX_RAD_S, "HeadYaw": pepper.HEAD_YAW_MAX_SPEED_RAD_S,
                   "HeadPitch": pepper.HEAD_PITCH_MAX_SPEED_RAD_S}
CONTROL_TICK_S = 0.02
# INTERACT's wave: (right-arm targets ShoulderPitch, ShoulderRoll, ElbowRoll in rad, seconds)
WAVE = ((-0.9, -0.6, 0.4, 0.5), (-0.9, -0.6, 1.3, 0.35), (-0.9, -0.6, 0.4, 0.35), (-0.9, -0.6, 1.3, 0.35),
        (-0.9, -0.6, 0.4, 0.35), (1.55, -0.12, 0.15, 0.6))
WAVE_S = sum(step[-1] for step in WAVE)


MICROPHONES = ("MicroFront", "MicroRear", "MicroLeft", "MicroRight")
MOVING_RAD_S = 0.05  # a joint turning faster than this runs its motors (their noise reaches the microphones)


class Sensed(NamedTuple):
    """What the robot's sensors report at one moment, before it becomes the state."""

    face: Angles | None
    """Camera angles (alpha left+, beta down+, deg) of the face nearest the image centre."""
    body: Angles | None
    """Camera angles of that person's body centre."""
    sonar_m: float | None
    """The front sonar's report (None: nothing within its range)."""
    sound_bearing_deg: float | None
    """The held sound bearing relative to the commanded body heading."""
    pose: Pose
    """The commanded pose, in the panorama's terms."""
    person: int | None = None
    """Index of the person whose face or body is reported."""
    voice: bool = False
    """Whether the held sound is a voice (a speaking person's), not a noise."""
    motion: float = 0.0
    """The motion cue of ``person`` (:class:`~pepper_mj.observation.BodyMotion`)."""

    def percept(self) -> Percept:
        obs = sensed_state(self.face, self.body, self.sound_bearing_deg, self.sonar_m, self.voice, self.motion)
        return Percept(obs, self.pose)


class PepperSim:
    """One MuJoCo Pepper scene: stage a :class:`Scene`, aim the joints, tick, sense."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self.model = build_model()
        self.data = mujoco.MjData(self.model)
        self.slots = SceneSlots(self.model)
        m = self.model
        joints = [m.joint(n) for n in JOINTS]
        self._qpos = np.array([j.qposadr[0] for j in joints])
        self._qvel = np.array([j.dofadr[0] for j in joints])
        self._dofs = list(zip(self._qpos.tolist(), self._qvel.tolist(), strict=True))
        self._ctrl = np.array([m.actuator(n).id for n in JOINTS])
        self._arm_ctrl = np.array([m.actuator(n).id for n in ARM_JOINTS])
        self._low = m.actuator_ctrlrange[self._ctrl, 0].copy()
        self._high = m.actuator_ctrlrange[self._ctrl, 1].copy()
        self._speed = np.array([self.config.base_speed_rad_s,
                                self.config.head_speed_fraction * pepper.HEAD_YAW_MAX_SPEED_RAD_S,
                                self.config.head_speed_fraction * pepper.HEAD_PITCH_MAX_SPEED_RAD_S])
        self.camera = HeadCamera(m, self.config)
        self._sonar = m.site("SonarFront").id
        self._head_body = m.body("Head").id
        self._sonar_directions = cone_directions(pepper.SONAR_CONE_DEG / 2)
        self._home = m.key("home").id
        self._substeps = max(1, round(CONTROL_TICK_S / m.opt.timestep))
        self._mics = np.array([m.site(name).id for name in MICROPHONES])
        self._fan, self._neck, self._wheels = (m.site(name).id for name in ("HeadFan", "NeckMotors", "WheelMotors"))
        self.localizer: SoundLocalizer | AcousticLocalizer
        if self.config.hearing == "acoustic":
            self.localizer = AcousticLocalizer(self.config.acoustic, self.config.sound, self.config.room,
                                               m.site_pos[self._mics].copy(), np.random.default_rng(0))
        else:
            self.localizer = SoundLocalizer(self.config.sound, np.random.default_rng(0))
        self.scene = Scene()
        self.motion = BodyMotion()
        """The motion cue of the person sensed, from their body's place on the floor at each sensing."""
        self._target = np.zeros(3)
        self._waypoint_progress: list[int] = []
        self._fault: str | None = None
        self.on_tick: Callable[[float], None] | None = None
        """Called at every control tick with its length, before the physics (a hall's crowd moves)."""

    # -- staging --------------------------------------------------------------------------
    def stage(self, scene: Scene, rng: np.random.Generator) -> None:
        """Start ``scene``: the home pose, the people, sounds and obstacles in their slots, a fresh
        sound localiser drawing from ``rng`` (with the scene's sound model, if it has one)."""
        if scene.points is not None:
            raise ValueError("a scene of panorama points (the paper-literal sampler's) has no bodies to place: "
                             "show it in the panorama")
        room = scene.room or self.config.room
        if self.config.hearing == "acoustic" and (stray := scene.outside(room)):
            raise ValueError(stray)
        self.scene = scene
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home)
        self.slots.apply(scene, self.data)
        mujoco.mj_forward(self.model, self.data)
        self._target = self.data.qpos[self._qpos].copy()
        self._waypoint_progress = [0] * len(scene.people)
        self._fault = None
        self.motion.clear()
        self.localizer.reset(rng, scene.sound or self.config.sound, room)
        self._listen()

    def show(self, people: tuple[Person, ...], reshaped: Sequence[bool]) -> None:
        """The scene's people as they stand now (a crowd's, moved by someone else), the robot and its
        hearing going on as they are; ``reshaped`` as :meth:`SceneSlots.show` takes it."""
        self.scene = replace(self.scene, people=people)
        self.slots.show(people, self.data, reshaped)
        self.motion.forget(lambda slot: slot >= len(people) or reshaped[slot])  # someone else in that slot now
        self._waypoint_progress = [0] * len(people)

    def wrap_base(self) -> None:
        """Take whole turns out of BaseYaw (the same heading), so that a robot turning for hours stays
        within the hinge's range."""
        turns = round(float(self.data.qpos[self._qpos[0]]) / (2 * math.pi))
        if turns:
            shift = 2 * math.pi * turns
            self.data.qpos[self._qpos[0]] -= shift
            self.data.ctrl[self._ctrl[0]] -= shift
            self._target[0] -= shift
            mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        """Simulated robot seconds since the scene was staged."""
        return float(self.data.time)

    @property
    def fault(self) -> str | None:
        """Why the physics can no longer go on (None while it can)."""
        return self._fault

    # -- joints ---------------------------------------------------------------------------
    def set_joint_target(self, joint: str, radians: float, speed_rad_s: float | None = None) -> float:
        """Aim one of JOINTS at ``radians`` (clamped to its range, as Pepper clamps) at ``speed_rad_s``
        (clamped to the joint's maximum; None keeps the current speed); returns the clamped target."""
        i = JOINTS.index(joint)
        self._target[i] = float(np.clip(radians, self._low[i], self._high[i]))
        if speed_rad_s is not None:
            self._speed[i] = float(np.clip(speed_rad_s, 1e-3, MAX_SPEED_RAD_S[joint]))
        return float(self._target[i])

    def joint_targets(self) -> np.ndarray:
        """Commanded (BaseYaw, HeadYaw, HeadPitch) in radians."""
        return self._target.copy()

    def joint_angles(self) -> np.ndarray:
        """Measured (BaseYaw, HeadYaw, HeadPitch) in radians."""
        return self.data.qpos[self._qpos].copy()

    def joint_speeds(self) -> np.ndarray:
        """Measured joint velocities in rad/s."""
        return self.data.qvel[self._qvel].copy()

    def actuator(self, joint: str) -> int:
        """The actuator id of one of JOINTS (for tests that tamper with a servo)."""
        return int(self._ctrl[JOINTS.index(joint)])

    def set_arm_targets(self, targets: tuple[float, float, float]) -> None:
        """Right-arm servo targets (ShoulderPitch, ShoulderRoll, ElbowRoll), for the wave."""
        self.data.ctrl[self._arm_ctrl] = targets

    def settled(self) -> bool:
        """Every servo is at its target and nearly still (the end of a motion)."""
        qpos, qvel, target = self.data.qpos, self.data.qvel, self._target
        tolerance = pepper.rad(self.config.settle_tolerance_deg)
        return all(abs(qpos[i] - target[k]) < tolerance and abs(qvel[j]) < 0.05  # three joints: no numpy
                   for k, (i, j) in enumerate(self._dofs))

    def pose(self) -> Pose:
        """The measured pose (joint angles), in the panorama's terms."""
        return _as_pose(self.data.qpos[self._qpos])

    def commanded_pose(self) -> Pose:
        """The commanded pose: what the task judges (Eq. 3's turning angle is counted from the
        commands, as the paper's robot "records the number of rotations"), so that a servo
        settling 0.05 deg past 180 is not a boundary violation."""
        return _as_pose(self._target)

    # -- time -----------------------------------------------------------------------------
    def tick(self) -> bool:
        """One 20 ms control tick: move the servo commands towards the targets at their speeds,
        walk the people, step the physics, listen. False once the physics diverged (see ``fault``)."""
        if self._fault is not None:
            return False
        ctrl = self.data.ctrl[self._ctrl]
        limit = self._speed * CONTROL_TICK_S
        self.data.ctrl[self._ctrl] = ctrl + np.minimum(np.maximum(self._target - ctrl, -limit), limit)
        time = self.data.time
        if self.on_tick is not None:
            self.on_tick(CONTROL_TICK_S)
        walk_people(self.scene, self.slots, self.data, self._waypoint_progress, CONTROL_TICK_S)
        mujoco.mj_step(self.model, self.data, nstep=self._substeps)
        counts = self.data.warning.number
        if np.count_nonzero(counts) or not np.isfinite(self.data.qpos).all():
            # MuJoCo resets the state after a bad acceleration: the scene cannot go on
            names = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)] or ["non-finite state"]
            self._fault = f"physics diverged near t={time:.3f}s ({', '.join(names)})"
            return False
        self._listen()
        return True

    def run(self, seconds: float) -> None:
        """Tick for ``seconds`` of robot time (or until a fault)."""
        deadline = self.data.time + seconds - 1e-9
        while self.data.time < deadline and self.tick():
            pass

    def move(self, max_seconds: float) -> None:
        """Tick until the servos settle, at most ``max_seconds``."""
        deadline = self.data.time + max_seconds
        while self.data.time < deadline and self.tick():
            if self.settled():
                break

    def wave(self) -> None:
        """INTERACT's wave of the right arm, played to its end."""
        for *targets, seconds in WAVE:
            self.set_arm_targets(tuple(targets))
            self.run(seconds)

    # -- sensing --------------------------------------------------------------------------
    def _listen(self) -> None:
        """Let the sound localiser hear this tick: whether the motors run, and, when a buffer is due,
        the microphones, the active source and the robot's own noise makers where they are now."""
        d = self.data
        qvel, (base, yaw, pitch) = d.qvel, self._qvel
        head_moving = abs(qvel[yaw]) > MOVING_RAD_S or abs(qvel[pitch]) > MOVING_RAD_S
        base_moving = abs(qvel[base]) > MOVING_RAD_S
        if self.localizer.due(d.time, head_moving, base_moving):
            ears = self.ears(self._sound_source_position(), self.scene.sound_is_voice, head_moving, base_moving)
            self.localizer.update(d.time, ears)

    def ears(self, source: np.ndarray | None, voice: bool = True, head_moving: bool = False,
             base_moving: bool = False) -> Ears:
        """What the localiser hears from now: the microphones and noise makers where they are, with
        ``source`` (world frame; None: silence) sounding."""
        d, site = self.data, self.data.site_xpos
        return Ears(source, voice, d.xpos[self._head_body], site[self._mics],
                    math.degrees(d.qpos[self._qpos[0]] + d.qpos[self._qpos[1]]), site[self._fan], site[self._neck],
                    site[self._wheels], head_moving, base_moving)

    def _sound_source_position(self) -> np.ndarray | None:
        for i, person in enumerate(self.scene.people):
            if person.speaking:
                return self.data.site_xpos[self.slots.people[i].mouth_site]
        if self.scene.sounds:
            return self.data.site_xpos[self.slots.sounds[0][1]]
        return None

    @property
    def sound_readings(self) -> int:
        """How many sound readings the localiser has taken since the scene was staged."""
        return self.localizer.readings

    @property
    def sound_capture(self) -> Capture | None:
        """The newest reading as ALSoundLocalization reports it, with the head's world yaw then."""
        return self.localizer.capture

    def detections(self) -> tuple[Angles | None, Angles | None, int | None]:
        """Camera angles (alpha, beta) in degrees of the face and body the robot sees, if any, and
        the index of their person (:meth:`HeadCamera.detections`)."""
        return self.camera.detections(self.data, self.slots.people[: len(self.scene.people)], self.scene.people)

    def sonar_m(self) -> float | None:
        """The front sonar's report in metres (None: nothing within its range)."""
        true_range = sonar_range_m(self.model, self.data, self._sonar, self._sonar_directions, RAY_GROUPS)
        return sonar_reading_m(true_range)

    def sense(self) -> Sensed:
        """Everything the sensors report now."""
        pose = self.commanded_pose()
        face, body, person = self.detections()
        sonar = self.sonar_m()
        bearing = self.localizer.theta_bearing_deg(pose.body_yaw)
        motion = self.motion.update(self.time, person, None if person is None else self.body_point(person)[:2])
        return Sensed(face, body, sonar, bearing, pose, person, self.localizer.hold.voice, motion)

    def body_point(self, person: int) -> np.ndarray:
        """Where person ``person``'s body centre is in the world frame (what people perception tracks)."""
        return self.data.site_xpos[self.slots.people[person].body_site].copy()

    # -- for drawings ---------------------------------------------------------------------
    def camera_height_m(self) -> float:
        return float(self.data.cam_xpos[self.camera.id][2])

    def people_points(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """World (face centre, body centre) of every person in the scene."""
        d, slots = self.data, self.slots.people[: len(self.scene.people)]
        return [(d.site_xpos[s.face_site], d.site_xpos[s.body_site]) for s in slots]


def _as_pose(joints: np.ndarray) -> Pose:
    base, yaw, pitch = (math.degrees(q) for q in joints)
    return Pose(body_yaw=base, head_yaw=yaw, view_y=pepper.VIEW_REFERENCE_Y_DEG - pitch)
