"""What counts as doing well: the paper's rewards (Eq. 3-8), termination and success.

Everything here is a pure function of (previous percept, action, percept), so
the panorama, the MuJoCo scene and a real Pepper score an episode the same way;
nothing here knows which world produced the percepts.

Which reward equation applies is decided by what the robot perceived when it
chose the action (the previous percept), in the paper's order of priority:
a face (Eq. 6-7), else a body (Eq. 5), else a sound (Eq. 4), else nothing
(Eq. 8). The boundary penalty (Eq. 3) is checked first, on the new pose.
Completion conditions are judged on the previous percept, the state in which
the robot decided to wait, interact or return. Interpretations of the paper's
typos and gaps are listed in ``docs/paper-interpretation.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Any, NamedTuple

from pepper_mj import spec
from pepper_mj.actions import BODY_STEP_DEG, BODY_TURNS, Action
from pepper_mj.observation import Observation, offset_angles, theta_bearing_deg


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
CALLER_ERROR_DEG = 30.0
"""Identity rewards: the caller's own face this far from the held voice is still attended as the
caller's (a fifth of the readings mirrored front to back, or 30-40 deg of noise per reading, leave
the held bearing 20-30 deg off). Farther, the voice is turned to first, as for anyone else's face,
so no face far from a voice is ever paid for as the caller's."""
_NO_TERMS = {f"reward_{m}": 0.0 for m in MODES}


class Pose(NamedTuple):
    """The robot's pose in the paper's panorama terms, in degrees.

    ``body_yaw`` is the body's rotation since the episode began (theta_robot of
    Eq. 3, not wrapped), ``head_yaw`` the head's yaw relative to the body (mu_x)
    and ``view_y`` the elevation of the view centre on the 0..135 panorama
    scale (mu_y = 65 + how far the head looks up).
    """

    body_yaw: float = 0.0
    head_yaw: float = 0.0
    view_y: float = spec.VIEW_REFERENCE_Y_DEG


class Percept(NamedTuple):
    """What the task needs to know after each step: the state and the pose."""

    obs: Observation
    pose: Pose


@dataclass(frozen=True)
class TaskConfig:
    """Reward values and thresholds; defaults are the paper's numbers."""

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
    centred_threshold: float = 0.25
    """Eq. 7: l_f < 0.25, with l_f the norm of the normalised offsets (fx, fy)."""
    reset_sound_threshold_deg: float = 15.0
    """Eq. 4: RESET pays when the sound is within 15 deg of the front."""
    sound_turn_min_decrease_deg: float = BODY_STEP_DEG / 2
    """Eq. 4's 'theta' - theta = 5': how much |theta| must shrink for a body turn to pay."""
    interaction_distance: float = spec.INTERACTION_DISTANCE
    """Eq. 7: d <= 0.5 is within interaction range."""
    facing_limit_deg: float = 25.0
    """The centred face must be within this bearing of the body axis, where the
    sonar (a +-30 deg cone on the body) measures it; see the interpretation table."""
    head_yaw_limit_deg: float = spec.PAPER_HEAD_YAW_LIMIT_DEG
    """Eq. 3: |mu_x| > 90 ends the episode."""
    view_y_min_deg: float = 0.0
    """Eq. 3: mu_y < 0 ends the episode."""
    view_y_max_deg: float = spec.PANORAMA_HEIGHT_DEG
    """Eq. 3: mu_y > 135 ends the episode."""
    body_turn_limit_deg: float = spec.BODY_TURN_LIMIT_DEG
    """Eq. 3: |theta_robot| > 180 ends the episode."""
    voice_cue: bool = False
    """Beyond the paper: the state carries a seventh value, 1 when the held sound is a voice
    (``observation.VOICE_FIELDS``); the paper's 6-D state cannot tell a caller from a noise."""
    identity_reward: bool = False
    """Beyond the paper, for training: the rewards follow the who-to-greet rule. INTERACT and WAIT
    complete (Eq. 7-8) only at the scene's target; greeting anyone else ends the episode as wrong,
    and with someone to attend, waiting with nobody in view completes nothing and pays nothing (a
    child close below the view is there, the sonar says so; a walker lost from view is not waited
    for, they are looked for). A caller comes first: while a voice (the cue) comes from
    where no face in view is, turning the body to it pays as Eq. 4's turn to a sound, and INTERACT
    or RESET there are wrong. Evaluation keeps the paper's rewards and judges the person in
    ``is_success``."""
    localiser_errors: bool = False
    """With ``identity_reward``: allow for a localiser 20-50 deg off. The caller's own face in view,
    up to ``CALLER_ERROR_DEG`` from where the localiser put the voice, is attended as any face, and
    with the target out of view, returning from a sound is wrong (the caller is elsewhere). Off,
    the identity rewards are those the sixth default was trained with."""
    voice_latch: bool = False
    """With ``identity_reward``: once the robot has attended the held voice in an episode, the voice
    no longer comes first (the oracle's ``caller_reached``). Without it the rule is memoryless: a
    caller found 30 deg or more off a wrong bearing could never be greeted, for turning to centre
    their face turns the robot off the voice again."""
    wait_ends_episode: bool = True
    """The WAIT completions (Eq. 7's watching a far face, Eq. 8's nothing there) end the episode,
    as in the paper's static scenes; scenes where something may still come (people walking
    in, sounds that drop out) set this False, and the robot keeps waiting until time runs out."""
    waiting_reward: float = 5.0
    """Beyond the paper: where waiting does not end the episode, each rightful WAIT pays this
    instead of the completion reward. A completion paid every step would be worth 1 / (1 - gamma)
    = 10 completions, more than greeting the person who walks up; less than Eq. 7's 5 for a face
    moved closer to the centre, and looping the face off and back to the centre would pay more
    than watching. At 5 every loop of the shaping rewards pays less than waiting, and waiting
    forever (50) less than a greeting (docs/paper-interpretation.md)."""

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not isinstance(value, bool) and not math.isfinite(value):
                raise ValueError(f"TaskConfig.{name} must be finite, got {value!r}")


DEFAULT_TASK = TaskConfig()


def with_voice_cue(world_config: Any, voice_cue: bool) -> Any:
    """A world's config whose task gives the voice cue when ``voice_cue`` (else unchanged): what a
    world's ``voice_cue=True`` argument does."""
    if not voice_cue or world_config.task.voice_cue:
        return world_config
    return replace(world_config, task=replace(world_config.task, voice_cue=True))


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


def out_of_bounds(pose: Pose, cfg: TaskConfig = DEFAULT_TASK) -> bool:
    """Eq. 3."""
    return (
        abs(pose.head_yaw) > cfg.head_yaw_limit_deg
        or not cfg.view_y_min_deg <= pose.view_y <= cfg.view_y_max_deg
        or abs(pose.body_yaw) > cfg.body_turn_limit_deg
    )


def judge(
    prev: Percept, action: Action, cur: Percept, cfg: TaskConfig = DEFAULT_TASK, at_target: bool = True,
    voice_faced: bool = False,
) -> StepResult:
    """Reward, termination and outcome of taking ``action`` in ``prev`` and arriving at ``cur``;
    ``at_target``: the face ``prev`` holds is the scene's target, and ``voice_faced``: the robot has
    attended the held voice earlier in the episode (``identity_reward`` and ``voice_latch`` ask;
    a world keeps it with :func:`faced_the_voice`)."""
    if out_of_bounds(cur.pose, cfg):
        return StepResult(cfg.boundary_penalty, True, Outcome.BOUNDARY, "boundary")
    obs = prev.obs
    caller_in_view = cfg.localiser_errors and at_target and voice_attended(prev, CALLER_ERROR_DEG)
    latched = cfg.voice_latch and voice_faced
    if cfg.identity_reward and obs.voice_heard and not (latched or caller_in_view or voice_attended(prev)):
        return _turn_to_sound(prev, action, cur, cfg, "voice")  # someone calls from elsewhere: them first
    if obs.face_seen:
        if cfg.identity_reward and not at_target and action in (Action.INTERACT, Action.WAIT):
            # greeting someone else ends the episode; watching them completes nothing
            return _wrong_terminal(action, "face", cfg) or StepResult(cfg.step_penalty, False, Outcome.NONE, "face")
        return _face_search(prev, action, cur, cfg)
    if obs.body_seen:
        return _body_search(prev, action, cur, cfg)
    someone_unseen = cfg.identity_reward and not at_target
    if obs.sound_heard:
        return _sound_search(prev, action, cur, cfg, someone_unseen and cfg.localiser_errors)
    return _idle(action, cfg, someone_unseen)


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
    return abs(spec.wrap_deg(face - voice)) <= match_deg


def faced_the_voice(before: bool, percept: Percept) -> bool:
    """The latch ``judge`` reads as ``voice_faced``: ``before`` or the voice attended in ``percept``."""
    return before or (percept.obs.voice_heard and voice_attended(percept))


def _wrong_terminal(action: Action, mode: str, cfg: TaskConfig) -> StepResult | None:
    if action is Action.INTERACT:
        return StepResult(cfg.step_penalty, True, Outcome.WRONG_INTERACT, mode)
    if action is Action.RESET:
        return StepResult(cfg.step_penalty, True, Outcome.WRONG_RESET, mode)
    return None


def _face_search(prev: Percept, action: Action, cur: Percept, cfg: TaskConfig) -> StepResult:
    """Eq. 6-7: centre the face, then interact if close or keep watching if far."""
    if action is Action.INTERACT or action is Action.WAIT:
        if face_centred(prev, cfg):
            close = prev.obs.d <= cfg.interaction_distance
            if action is Action.INTERACT and close:
                return StepResult(cfg.completion_reward, True, Outcome.INTERACTED, "face")
            if action is Action.WAIT and not close:
                return StepResult(_wait_reward(cfg), cfg.wait_ends_episode, Outcome.WATCHING, "face")
    wrong = _wrong_terminal(action, "face", cfg)
    if wrong is not None:
        return wrong
    if cur.obs.face_seen and face_distance(cur.obs) < face_distance(prev.obs):
        return StepResult(cfg.face_closer_reward, False, Outcome.NONE, "face")
    return StepResult(cfg.step_penalty, False, Outcome.NONE, "face")


def _body_search(prev: Percept, action: Action, cur: Percept, cfg: TaskConfig) -> StepResult:
    """Eq. 5: only the body is seen, so raise the view to find the face."""
    wrong = _wrong_terminal(action, "body", cfg)
    if wrong is not None:
        return wrong
    if cur.pose.view_y > prev.pose.view_y:
        reward = cfg.look_up_reward - cfg.look_up_distance_weight * prev.obs.d
        return StepResult(reward, False, Outcome.NONE, "body")
    return StepResult(cfg.step_penalty, False, Outcome.NONE, "body")


def _sound_search(
    prev: Percept, action: Action, cur: Percept, cfg: TaskConfig, someone_unseen: bool = False
) -> StepResult:
    """Eq. 4: turn the body to the sound; return if nobody is there. ``someone_unseen`` (identity
    rewards: the scene's target is out of view, say a caller the localiser put 40 deg off), so
    returning is wrong: the robot must look further."""
    returning = action is Action.RESET and not someone_unseen
    if returning and abs(theta_bearing_deg(prev.obs.theta)) <= cfg.reset_sound_threshold_deg:
        return StepResult(cfg.completion_reward, True, Outcome.RETURNED, "sound")
    return _turn_to_sound(prev, action, cur, cfg, "sound")


def _turn_to_sound(prev: Percept, action: Action, cur: Percept, cfg: TaskConfig, mode: str) -> StepResult:
    """Eq. 4's shaping: a body turn that brings the held sound closer to the front pays; INTERACT
    and RESET end the episode as wrong (the "voice" mode: a caller elsewhere, turned to first)."""
    wrong = _wrong_terminal(action, mode, cfg)
    if wrong is not None:
        return wrong
    if action in BODY_TURNS and cur.obs.sound_heard:
        before, after = (abs(theta_bearing_deg(p.obs.theta)) for p in (prev, cur))
        if before - after >= cfg.sound_turn_min_decrease_deg:
            return StepResult(cfg.sound_turn_reward, False, Outcome.NONE, mode)
    return StepResult(cfg.step_penalty, False, Outcome.NONE, mode)


def _idle(action: Action, cfg: TaskConfig, someone_unseen: bool = False) -> StepResult:
    """Eq. 8: nothing to attend to, so wait; ``someone_unseen`` (identity rewards: the scene has a
    target nobody in view is), so waiting completes and pays nothing."""
    if action is Action.WAIT and someone_unseen:
        return StepResult(cfg.step_penalty, False, Outcome.NONE, "idle")
    if action is Action.WAIT:
        return StepResult(_wait_reward(cfg), cfg.wait_ends_episode, Outcome.IDLE, "idle")
    wrong = _wrong_terminal(action, "idle", cfg)
    if wrong is not None:
        return wrong
    return StepResult(cfg.step_penalty, False, Outcome.NONE, "idle")


def _wait_reward(cfg: TaskConfig) -> float:
    """Eq. 7-8's completion, or the per-step waiting reward where waiting does not end the episode."""
    return cfg.completion_reward if cfg.wait_ends_episode else cfg.waiting_reward


def is_success(outcome: Outcome, expected: Outcome) -> bool:
    """Section IV.B.3: the episode ended the way its scenario calls for."""
    return outcome in COMPLETIONS and outcome is expected


def end_step(
    result: StepResult,
    steps: int,
    max_steps: int,
    scenario: int | None,
    expected: Outcome,
    greeted: int | None = None,
    target: int | None = None,
) -> tuple[bool, dict[str, Any]]:
    """Truncation and the ``info`` of one judged step, for every world: the one place an episode ends.

    ``info`` carries the reward terms, the scenario, the outcome and the reward mode. At the end of
    an episode it adds whom the robot faced when it decided (``greeted``: the index of the person
    whose face the deciding state held, None if no face), whom the scene concerns (``target``) and
    ``is_success``: the right outcome for the right person. Time running out (``steps`` reaching
    ``max_steps``) truncates the episode; its outcome is TIMEOUT unless the robot was rightly
    waiting then (scenes where waiting does not end the episode).
    """
    truncated = not result.terminated and steps >= max_steps
    outcome = Outcome.TIMEOUT if truncated and result.outcome not in WAITING else result.outcome
    info: dict[str, Any] = result.reward_terms()
    info.update(scenario=scenario, outcome=outcome, mode=result.mode)  # the outcome compares as its str value
    if result.terminated or truncated:
        info.update(greeted=greeted, target=target, is_success=is_success(outcome, expected) and greeted == target)
    return truncated, info


ATTENDING = frozenset({Outcome.INTERACTED, Outcome.WATCHING})


def greeted(deciding: Percept, seen: int | None) -> int | None:
    """Whom the robot faced when it decided: the person whose face the deciding state held
    (``seen``, the world's index of the person in that state), None if it held no face."""
    return seen if deciding.obs.face_seen else None


def wrong_person(info: dict[str, Any]) -> bool:
    """The episode ended greeting or watching someone other than the scene's target."""
    return info["outcome"] in ATTENDING and info["greeted"] is not None and info["greeted"] != info["target"]
