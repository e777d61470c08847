"""What counts as doing well: outcomes, the task's settings, termination and success.

Everything here is a pure function of percepts (the state and the pose), so
the panorama, the MuJoCo scene and a real Pepper end and score an episode the
same way; nothing here knows which world produced the percepts. The rewards
themselves, the paper's (Eq. 3-8) and the who-to-greet set, are
:mod:`pepper_mj.rewards`. Interpretations of the paper's typos and gaps are
listed in ``docs/paper-interpretation.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Any, NamedTuple

from pepper_mj import pepper, settings
from pepper_mj.actions import BODY_STEP_DEG
from pepper_mj.checks import SettingError
from pepper_mj.observation import STILL_M, Observation, offset_angles, state_fields, theta_bearing_deg


class Outcome(StrEnum):
    """How an episode ended (or NONE while it goes on)."""

    NONE = "none"
    INTERACTED = "interacted"  # INTERACT, face centred in front, person within range
    WATCHING = "watching"  # WAIT, face centred in front, person out of range
    RETURNED = "returned"  # RESET facing the sound, nobody seen
    IDLE = "idle"  # WAIT with no sound and nobody seen
    BOUNDARY = "boundary"  # Eq. 3: head, view or body out of bounds
    WRONG_INTERACT = "wrong_interact"  # INTERACT anywhere else
    WRONG_RESET = "wrong_reset"  # RESET anywhere else
    TIMEOUT = "timeout"  # step limit reached
    FAULT = "fault"  # the world failed (physics diverged, robot fault)


COMPLETIONS = frozenset({Outcome.INTERACTED, Outcome.WATCHING, Outcome.RETURNED, Outcome.IDLE})
WAITING = frozenset({Outcome.WATCHING, Outcome.IDLE})
MODES = ("boundary", "voice", "face", "body", "sound", "idle")
VOICE_MATCH_DEG = 15.0
"""A face within this bearing of a voice is taken for the caller's (the localiser errs by up to ~20 deg,
less once a call's readings are averaged)."""
_NO_TERMS = {f"reward_{m}": 0.0 for m in MODES}
REWARD_SETS = ("paper", "who-to-greet")
"""The reward sets of :mod:`pepper_mj.rewards`, by name."""


class Pose(NamedTuple):
    """The robot's pose in the paper's panorama terms, in degrees.

    ``body_yaw`` is the body's rotation since the episode began (theta_robot of
    Eq. 3, not wrapped), ``head_yaw`` the head's yaw relative to the body (mu_x)
    and ``view_y`` the elevation of the view centre on the 0..135 panorama
    scale (mu_y = 65 + how far the head looks up).
    """

    body_yaw: float = 0.0
    head_yaw: float = 0.0
    view_y: float = pepper.VIEW_REFERENCE_Y_DEG


class Percept(NamedTuple):
    """What the task needs to know after each step: the state and the pose."""

    obs: Observation
    pose: Pose


knob = settings.knob


@dataclass(frozen=True)
class TaskConfig:
    """Reward values and thresholds; defaults are the paper's numbers."""

    rewards: str = "paper"
    """Which reward set trains (:mod:`pepper_mj.rewards`): ``"paper"``, Eq. 3-8 as written, or
    ``"who-to-greet"``, the rewards follow the who-to-greet rule (a caller first; INTERACT and WAIT
    complete only at the scene's target; allowing for a localiser 20-50 deg off). Evaluation keeps
    the paper's rewards and judges the person in ``is_success``."""
    completion_reward: float = 100.0
    """Eq. 4, 7, 8: the task is done."""
    step_penalty: float = -1.0
    """Eq. 4-8 'otherwise'."""
    boundary_penalty: float = -10.0
    """Eq. 3."""
    sound_turn_reward: float = 2.0
    """Eq. 4: a body turn that brings the sound closer to the front."""
    look_up_reward: float = 3.0
    """Eq. 5: 3 - 2 d for raising the view when only the body is seen."""
    look_up_distance_weight: float = 2.0
    """Eq. 5: the '2' in 3 - 2 d."""
    face_closer_reward: float = 5.0
    """Eq. 7: the face moved closer to the view centre."""
    centred_threshold: float = knob(0.25, above=0.0, high=1.0)
    """Eq. 7: l_f < 0.25, with l_f the norm of the normalised offsets (fx, fy)."""
    reset_sound_threshold_deg: float = knob(15.0, above=0.0, high=180.0)
    """Eq. 4: RESET pays when the sound is within 15 deg of the front. A training world may keep
    a margin inside it, so a RESET still counts when the robot's next percept of the sound differs
    by a few degrees; evaluation and the robot judge by 15."""
    sound_turn_min_decrease_deg: float = knob(BODY_STEP_DEG / 2, low=0.0)
    """Eq. 4's 'theta' - theta = 5': how much |theta| must shrink for a body turn to pay."""
    interaction_distance: float = knob(pepper.INTERACTION_DISTANCE, above=0.0, high=1.0)
    """Eq. 7: d <= 0.5 is within interaction range."""
    facing_limit_deg: float = knob(25.0, above=0.0, high=180.0)
    """The centred face must be within this bearing of the body axis, where the
    sonar (a +-30 deg cone on the body) measures it; see the interpretation table."""
    head_yaw_limit_deg: float = knob(pepper.PAPER_HEAD_YAW_LIMIT_DEG, above=0.0)
    """Eq. 3: |mu_x| > 90 ends the episode."""
    view_y_min_deg: float = 0.0
    """Eq. 3: mu_y < 0 ends the episode."""
    view_y_max_deg: float = pepper.PANORAMA_HEIGHT_DEG
    """Eq. 3: mu_y > 135 ends the episode."""
    body_turn_limit_deg: float = knob(pepper.BODY_TURN_LIMIT_DEG, above=0.0)
    """Eq. 3: |theta_robot| > 180 ends the episode."""
    voice_cue: bool = False
    """Beyond the paper: the state carries a seventh value, 1 when the held sound is a voice
    (``observation.VOICE_FIELDS``); the paper's 6-D state cannot tell a caller from a noise."""
    motion_cue: bool = False
    """Beyond the paper: the state carries an eighth value, the held person's motion
    (``observation.MOTION_FIELDS``, with the voice cue), and INTERACT greets only someone who stands
    (:func:`standing`): the 7-D state cannot tell a passer-by close in front from a visitor."""
    wait_ends_episode: bool = True
    """The WAIT completions (Eq. 7's watching a far face, Eq. 8's nothing there) end the episode,
    as in the paper's static scenes; where something may still come (people walking in, sounds
    that drop out; or judging waiting as on the robot, where watching is WAIT after WAIT) the robot
    keeps waiting until time runs out."""
    body_watching: bool = False
    """Beyond the paper, set by a world whose camera resolves faces only so far (``camera_range``):
    WAIT with no face in view and a body centred in front (:func:`body_watched`), out of
    interaction range, is watching too (Eq. 7's watching of a person too far for the face
    detector; docs/camera.md)."""
    waiting_reward: float = 5.0
    """Beyond the paper: where waiting does not end the episode, each rightful WAIT pays this
    instead of the completion reward. A completion paid every step would be worth 1 / (1 - gamma)
    = 10 completions, more than greeting the person who walks up; less than Eq. 7's 5 for a face
    moved closer to the centre, and looping the face off and back to the centre would pay more
    than watching. At 5 every loop of the shaping rewards pays less than waiting, and waiting
    forever (50) less than a greeting (docs/paper-interpretation.md)."""

    def __post_init__(self) -> None:
        settings.check(self)
        if self.rewards not in REWARD_SETS:
            raise SettingError("TaskConfig.rewards", f"must be one of {', '.join(REWARD_SETS)}, got {self.rewards!r}")
        if self.motion_cue and not self.voice_cue:
            raise SettingError("TaskConfig.motion_cue", "the motion cue is the eighth value, after the voice cue: "
                               "set voice_cue too")

    @property
    def state(self) -> tuple[str, ...]:
        """The values this task's state holds (``observation.STATES``)."""
        return state_fields(self.voice_cue, self.motion_cue)


DEFAULT_TASK = TaskConfig()


def follow_camera(world_config: Any, camera_range: bool) -> None:
    """Make a (frozen) world config's task judge watching as its camera allows: by the body too
    where faces are resolved only so far (``TaskConfig.body_watching``)."""
    if world_config.task.body_watching != camera_range:
        object.__setattr__(world_config, "task", replace(world_config.task, body_watching=camera_range))


class StepResult(NamedTuple):
    """The task's verdict on one step."""

    reward: float
    terminated: bool
    outcome: Outcome
    mode: str

    def reward_terms(self) -> dict[str, float]:
        """Per-equation reward terms for ``info`` (exactly one is non-zero)."""
        terms = _NO_TERMS.copy()
        terms[f"reward_{self.mode}"] = self.reward
        return terms


def face_distance(obs: Observation) -> float:
    """l_f of Eq. 6, in normalised image units."""
    return math.hypot(obs.fx, obs.fy)


def face_centred(percept: Percept, cfg: TaskConfig = DEFAULT_TASK) -> bool:
    """The face is centred (Eq. 7) and in front of the body, where the sonar looks."""
    obs = percept.obs
    if not obs.face_seen or face_distance(obs) >= cfg.centred_threshold:
        return False
    bearing = percept.pose.head_yaw + offset_angles(obs.fx, obs.fy)[0]
    return abs(bearing) <= cfg.facing_limit_deg


def body_watched(percept: Percept, cfg: TaskConfig = DEFAULT_TASK) -> bool:
    """No face in view and the body centred across it (|bx| below Eq. 7's threshold) in front of the
    body, where the sonar looks: a person watched whose face is too small to be found."""
    obs = percept.obs
    if obs.face_seen or not obs.body_seen or abs(obs.bx) >= cfg.centred_threshold:
        return False
    bearing = percept.pose.head_yaw + offset_angles(obs.bx, obs.by)[0]
    return abs(bearing) <= cfg.facing_limit_deg


def standing(obs: Observation, cfg: TaskConfig = DEFAULT_TASK) -> bool:
    """The person the state holds stands (their motion cue at most ``observation.STILL_M``), or the
    task reads no motion: whom INTERACT may greet."""
    return not cfg.motion_cue or obs.m <= STILL_M


def out_of_bounds(pose: Pose, cfg: TaskConfig = DEFAULT_TASK) -> bool:
    """Eq. 3."""
    return (
        abs(pose.head_yaw) > cfg.head_yaw_limit_deg
        or not cfg.view_y_min_deg <= pose.view_y <= cfg.view_y_max_deg
        or abs(pose.body_yaw) > cfg.body_turn_limit_deg
    )


def voice_attended(percept: Percept, match_deg: float = VOICE_MATCH_DEG) -> bool:
    """The robot faces the held voice (within half a body step), or the face in view is where it
    comes from (within ``match_deg``): the caller is the one attended."""
    obs = percept.obs
    voice = theta_bearing_deg(obs.theta)
    if abs(voice) <= BODY_STEP_DEG / 2:
        return True
    if not obs.face_seen:
        return False
    face = percept.pose.head_yaw + offset_angles(obs.fx, obs.fy)[0]
    return abs(pepper.wrap_deg(face - voice)) <= match_deg


def faced_the_voice(before: bool, percept: Percept) -> bool:
    """The latch ``judge`` reads as ``voice_faced``: ``before`` or the voice attended in ``percept``."""
    return before or (percept.obs.voice_heard and voice_attended(percept))


def is_success(outcome: Outcome, expected: Outcome) -> bool:
    """Section IV.B.3: the episode ended the way its scenario calls for."""
    return outcome in COMPLETIONS and outcome is expected


ATTENDING = frozenset({Outcome.INTERACTED, Outcome.WATCHING})


def greeted(deciding: Percept, seen: int | None) -> int | None:
    """Whom the robot faced when it decided: the person whose face or body the deciding state held
    (``seen``, the world's index of the person in that state), None if it held neither."""
    return seen if deciding.obs.face_seen or deciding.obs.body_seen else None


def wrong_person(info: dict[str, Any]) -> bool:
    """The episode ended greeting or watching someone other than the scene's target."""
    return info["outcome"] in ATTENDING and info["greeted"] is not None and info["greeted"] != info["target"]
