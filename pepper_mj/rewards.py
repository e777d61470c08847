"""The rewards: the paper's (Eq. 3-8) and the who-to-greet set, each a small strategy, chosen by name.

:func:`judge` scores taking an action in the previous percept and arriving at
the new one: reward, termination and outcome. Which equation applies is decided
by what the robot perceived when it chose the action (the previous percept), in
the paper's order of priority: a face (Eq. 6-7), else a body (Eq. 5), else a
sound (Eq. 4), else nothing (Eq. 8). The boundary penalty (Eq. 3) is checked
first, on the new pose. Completion conditions are judged on the previous
percept, the state in which the robot decided to wait, interact or return.

``TaskConfig.rewards`` names the set: ``"paper"`` (:func:`paper`) or
``"who-to-greet"`` (:func:`who_to_greet`), which follows the who-to-greet rule
for training a policy that greets the right person.
"""

from __future__ import annotations

from collections.abc import Callable

from pepper_mj.actions import BODY_TURNS, Action
from pepper_mj.observation import theta_bearing_deg
from pepper_mj.task import (
    DEFAULT_TASK,
    Outcome,
    Percept,
    StepResult,
    TaskConfig,
    body_watched,
    face_centred,
    face_distance,
    out_of_bounds,
    standing,
    voice_attended,
)

CALLER_ERROR_DEG = 30.0
"""Who-to-greet rewards: the caller's own face this far from the held voice is still attended as
the caller's (a fifth of the readings mirrored front to back, or 30-40 deg of noise per reading,
leave the held bearing 20-30 deg off). Farther, the voice is turned to first, as for anyone else's
face, so no face far from a voice is ever paid for as the caller's."""

Rewards = Callable[[Percept, Action, Percept, TaskConfig, bool, bool], StepResult]


def judge(
    prev: Percept, action: Action, cur: Percept, cfg: TaskConfig = DEFAULT_TASK, at_target: bool = True,
    voice_faced: bool = False,
) -> StepResult:
    """Reward, termination and outcome of taking ``action`` in ``prev`` and arriving at ``cur``;
    ``at_target``: the face ``prev`` holds is the scene's target, and ``voice_faced``: the robot has
    attended the held voice earlier in the episode (a world keeps it with
    :func:`pepper_mj.task.faced_the_voice`). The paper's rewards read neither."""
    if out_of_bounds(cur.pose, cfg):
        return StepResult(cfg.boundary_penalty, True, Outcome.BOUNDARY, "boundary")
    return REWARDS[cfg.rewards](prev, action, cur, cfg, at_target, voice_faced)


def paper(prev: Percept, action: Action, cur: Percept, cfg: TaskConfig, at_target: bool, voice_faced: bool
          ) -> StepResult:
    """Eq. 4-8 as the paper writes them: the face, else the body, else the sound, else nothing."""
    if prev.obs.face_seen:
        return _face_search(prev, action, cur, cfg)
    if prev.obs.body_seen:
        return _body_search(prev, action, cur, cfg)
    if prev.obs.sound_heard:
        return _sound_search(prev, action, cur, cfg)
    return _idle(action, cfg)


def who_to_greet(prev: Percept, action: Action, cur: Percept, cfg: TaskConfig, at_target: bool,
                 voice_faced: bool) -> StepResult:
    """The paper's equations judged by whom they concern (the who-to-greet rule):

    - a caller comes first: while a voice comes from where no face in view is (and the robot has not
      attended it yet this episode), turning the body to it pays as Eq. 4's turn to a sound, and
      INTERACT or RESET there are wrong; the caller's own face up to ``CALLER_ERROR_DEG`` from the
      held voice counts as attending it (the localiser errs by 20-50 deg);
    - INTERACT and WAIT complete only at the scene's target: greeting anyone else ends the episode
      as wrong, watching them completes nothing; with the motion cue, waiting while someone else
      walks by pays as waiting does (letting a passer-by pass is right, turning away from them is not);
    - with the target out of view, returning from a sound is wrong (the caller is elsewhere), and a
      wait completes and pays nothing (a child close below the view is there, the sonar says so; a
      walker lost from view is looked for).
    """
    obs = prev.obs
    caller_in_view = at_target and voice_attended(prev, CALLER_ERROR_DEG)
    if obs.voice_heard and not (voice_faced or caller_in_view or voice_attended(prev)):
        return _turn_to_sound(prev, action, cur, cfg, "voice")  # someone calls from elsewhere: them first
    if not at_target and action is Action.WAIT and (obs.face_seen or obs.body_seen) and not standing(obs, cfg):
        return StepResult(cfg.waiting_reward, False, Outcome.NONE, "face" if obs.face_seen else "body")  # let them pass
    if obs.face_seen:
        if not at_target and action in (Action.INTERACT, Action.WAIT):
            return _wrong_terminal(action, "face", cfg) or StepResult(cfg.step_penalty, False, Outcome.NONE, "face")
        return _face_search(prev, action, cur, cfg)
    if obs.body_seen:
        return _body_search(prev, action, cur, cfg, at_target)
    if obs.sound_heard:
        return _sound_search(prev, action, cur, cfg, someone_unseen=not at_target)
    return _idle(action, cfg, someone_unseen=not at_target)


REWARDS: dict[str, Rewards] = {"paper": paper, "who-to-greet": who_to_greet}


def _wrong_terminal(action: Action, mode: str, cfg: TaskConfig) -> StepResult | None:
    if action is Action.INTERACT:
        return StepResult(cfg.step_penalty, True, Outcome.WRONG_INTERACT, mode)
    if action is Action.RESET:
        return StepResult(cfg.step_penalty, True, Outcome.WRONG_RESET, mode)
    return None


def _face_search(prev: Percept, action: Action, cur: Percept, cfg: TaskConfig) -> StepResult:
    """Eq. 6-7: centre the face, then interact if close or keep watching if far; with the motion cue,
    interact only with someone who stands (a face walking past is no visitor: greeting it is wrong)."""
    if action is Action.INTERACT or action is Action.WAIT:
        if face_centred(prev, cfg):
            close = prev.obs.d <= cfg.interaction_distance
            if action is Action.INTERACT and close and standing(prev.obs, cfg):
                return StepResult(cfg.completion_reward, True, Outcome.INTERACTED, "face")
            if action is Action.WAIT and not close:
                return StepResult(_wait_reward(cfg), cfg.wait_ends_episode, Outcome.WATCHING, "face")
    wrong = _wrong_terminal(action, "face", cfg)
    if wrong is not None:
        return wrong
    if cur.obs.face_seen and face_distance(cur.obs) < face_distance(prev.obs):
        return StepResult(cfg.face_closer_reward, False, Outcome.NONE, "face")
    return StepResult(cfg.step_penalty, False, Outcome.NONE, "face")


def _body_search(prev: Percept, action: Action, cur: Percept, cfg: TaskConfig, at_target: bool = True
                 ) -> StepResult:
    """Eq. 5: only the body is seen, so raise the view to find the face; where the camera resolves
    faces only so far (``cfg.body_watching``), a WAIT with a body centred beyond the interaction range
    watches that person (at the scene's target: watching anyone else completes nothing)."""
    if (action is Action.WAIT and cfg.body_watching and at_target and body_watched(prev, cfg)
            and prev.obs.d > cfg.interaction_distance):
        return StepResult(_wait_reward(cfg), cfg.wait_ends_episode, Outcome.WATCHING, "body")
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
    """Eq. 4: turn the body to the sound; return if nobody is there. ``someone_unseen`` (the scene's
    target is out of view, say a caller the localiser put 40 deg off): returning is wrong, the robot
    must look further."""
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
    """Eq. 8: nothing to attend to, so wait; ``someone_unseen`` (the scene has a target nobody in
    view is): waiting completes and pays nothing."""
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
