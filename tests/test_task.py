"""The task module against the paper's Eq. 3-8, with hand-computed cases."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from pepper_mj.actions import Action
from pepper_mj.observation import NO_SOUND, NOT_SEEN, Observation
from pepper_mj.rewards import REWARDS, judge
from pepper_mj.task import (
    DEFAULT_TASK,
    MODES,
    REWARD_SETS,
    Outcome,
    Percept,
    Pose,
    TaskConfig,
    face_centred,
    is_success,
)

NOTHING = Observation()


def percept(obs: Observation = NOTHING, body_yaw: float = 0.0, head_yaw: float = 0.0, view_y: float = 65.0) -> Percept:
    return Percept(obs, Pose(body_yaw, head_yaw, view_y))


def sound_at(bearing_deg: float, **kw: float) -> Observation:
    return Observation(theta=bearing_deg / 180.0, **kw)


# -- Eq. 3: boundaries ---------------------------------------------------------------
@pytest.mark.parametrize(
    "pose",
    [
        dict(head_yaw=91.0),
        dict(head_yaw=-91.0),
        dict(view_y=-1.0),
        dict(view_y=136.0),
        dict(body_yaw=185.0),
        dict(body_yaw=-185.0),
    ],
)
def test_eq3_out_of_bounds_is_minus_10_and_the_end(pose: dict[str, float]) -> None:
    result = judge(percept(sound_at(30)), Action.HEAD_LEFT, percept(sound_at(30), **pose))
    assert (result.reward, result.terminated, result.outcome) == (-10.0, True, Outcome.BOUNDARY)


@pytest.mark.parametrize(
    "pose", [dict(head_yaw=90.0), dict(head_yaw=-90.0), dict(view_y=0.0), dict(view_y=135.0), dict(body_yaw=180.0)]
)
def test_eq3_the_limits_themselves_are_inside(pose: dict[str, float]) -> None:
    result = judge(percept(sound_at(30)), Action.HEAD_LEFT, percept(sound_at(30), **pose))
    assert result.outcome is not Outcome.BOUNDARY and not result.terminated


# -- Eq. 4: sound searching -------------------------------------------------------------
def test_eq4_body_turn_towards_the_sound_pays_2() -> None:
    # sound 40 deg to the left; BODY_LEFT turns 5 deg towards it: theta' - theta = 5 deg
    result = judge(percept(sound_at(40)), Action.BODY_LEFT, percept(sound_at(35), body_yaw=5))
    assert (result.reward, result.terminated, result.mode) == (2.0, False, "sound")


def test_eq4_body_turn_away_or_head_turn_costs_1() -> None:
    away = judge(percept(sound_at(40)), Action.BODY_RIGHT, percept(sound_at(45), body_yaw=-5))
    head = judge(percept(sound_at(40)), Action.HEAD_LEFT, percept(sound_at(40), head_yaw=1))
    assert away.reward == head.reward == -1.0
    assert not away.terminated and not head.terminated


def test_eq4_turn_across_the_back_counts_by_absolute_bearing() -> None:
    # sound at -178 (behind, right); BODY_LEFT moves it to 177 (behind, left): further away
    result = judge(percept(sound_at(-178)), Action.BODY_LEFT, percept(sound_at(177), body_yaw=5))
    assert result.reward == -1.0
    result = judge(percept(sound_at(-178)), Action.BODY_RIGHT, percept(sound_at(-173), body_yaw=-5))
    assert result.reward == 2.0


def test_eq4_reset_within_15_deg_with_nobody_seen_is_100_and_the_end() -> None:
    for bearing in (15.0, -15.0, 12.0, 0.0):
        result = judge(percept(sound_at(bearing)), Action.RESET, percept(sound_at(bearing)))
        assert (result.reward, result.terminated, result.outcome) == (100.0, True, Outcome.RETURNED)


def test_eq4_reset_further_away_is_minus_1_and_still_ends() -> None:
    result = judge(percept(sound_at(20)), Action.RESET, percept(sound_at(20)))
    assert (result.reward, result.terminated, result.outcome) == (-1.0, True, Outcome.WRONG_RESET)


def test_eq4_reset_with_a_body_in_view_is_not_a_return() -> None:
    obs = sound_at(5, bx=0.0, by=0.1)
    result = judge(percept(obs), Action.RESET, percept(obs))
    assert (result.reward, result.outcome) == (-1.0, Outcome.WRONG_RESET)


# -- Eq. 5: only the body is seen ---------------------------------------------------------
def test_eq5_raising_the_view_pays_3_minus_2d() -> None:
    obs = Observation(bx=0.05, by=0.2, d=0.4)
    up = Observation(bx=0.05, by=0.268, d=0.4)
    result = judge(percept(obs), Action.LOOK_UP, percept(up, view_y=68.0))
    assert result.mode == "body"
    assert result.reward == pytest.approx(3 - 2 * 0.4)  # 2.2
    far = Observation(bx=0.05, by=0.2, d=1.0)
    assert judge(percept(far), Action.LOOK_UP, percept(far, view_y=68.0)).reward == pytest.approx(1.0)


def test_eq5_anything_else_costs_1() -> None:
    obs = Observation(bx=0.05, by=0.2, d=0.4)
    for action in (Action.LOOK_DOWN, Action.HEAD_LEFT, Action.WAIT, Action.BODY_LEFT):
        result = judge(percept(obs), action, percept(obs, view_y=62.0 if action is Action.LOOK_DOWN else 65.0))
        assert (result.reward, result.terminated) == (-1.0, False)


# -- Eq. 6-7: face searching -----------------------------------------------------------------
def test_eq6_face_distance_shrinking_pays_5() -> None:
    # a face 0.3 of the frame width left of centre; HEAD_LEFT (1 deg) brings it 1/56 closer
    before = Observation(fx=-0.3, fy=0.0, bx=-0.3, by=0.3, d=0.4)
    after = Observation(fx=-0.3 + 1 / 56, fy=0.0, bx=-0.3 + 1 / 56, by=0.3, d=0.4)
    result = judge(percept(before), Action.HEAD_LEFT, percept(after, head_yaw=1))
    assert (result.reward, result.mode, result.terminated) == (5.0, "face", False)
    back = judge(percept(after, head_yaw=1), Action.HEAD_RIGHT, percept(before))
    assert back.reward == -1.0


def test_eq7_interact_with_a_centred_close_face_completes() -> None:
    obs = Observation(fx=0.1, fy=0.1, d=0.4)  # l_f = 0.141 < 0.25, d <= 0.5
    result = judge(percept(obs), Action.INTERACT, percept(obs))
    assert (result.reward, result.terminated, result.outcome) == (100.0, True, Outcome.INTERACTED)
    edge = Observation(fx=0.1, fy=0.1, d=0.5)  # Eq. 7: d <= 0.5 is still close
    assert judge(percept(edge), Action.INTERACT, percept(edge)).outcome is Outcome.INTERACTED


def test_eq7_wait_at_a_centred_far_face_completes() -> None:
    obs = Observation(fx=-0.1, fy=0.15, d=0.6)
    result = judge(percept(obs), Action.WAIT, percept(obs))
    assert (result.reward, result.terminated, result.outcome) == (100.0, True, Outcome.WATCHING)


def test_eq7_the_wrong_terminal_choice_fails() -> None:
    far = Observation(fx=0.1, fy=0.1, d=0.6)
    close = Observation(fx=0.1, fy=0.1, d=0.4)
    interact_far = judge(percept(far), Action.INTERACT, percept(far))
    assert (interact_far.reward, interact_far.terminated, interact_far.outcome) == (-1.0, True, Outcome.WRONG_INTERACT)
    wait_close = judge(percept(close), Action.WAIT, percept(close))
    assert (wait_close.reward, wait_close.terminated) == (-1.0, False)


def test_eq7_a_face_off_centre_is_not_ready() -> None:
    obs = Observation(fx=0.2, fy=0.2, d=0.4)  # l_f = 0.283 >= 0.25
    result = judge(percept(obs), Action.INTERACT, percept(obs))
    assert result.outcome is Outcome.WRONG_INTERACT


def test_a_centred_face_must_be_in_front_of_the_body_where_the_sonar_looks() -> None:
    obs = Observation(fx=0.0, fy=0.0, d=0.4)
    assert face_centred(percept(obs, head_yaw=25.0))
    assert not face_centred(percept(obs, head_yaw=26.0))
    # the face's bearing is head yaw - 56 fx: head 30 deg left, face 0.1 (5.6 deg) right of centre
    assert face_centred(percept(Observation(fx=0.1, fy=0.0, d=0.4), head_yaw=30.0))
    result = judge(percept(obs, head_yaw=40), Action.INTERACT, percept(obs, head_yaw=40))
    assert result.outcome is Outcome.WRONG_INTERACT


def test_eq7_face_has_priority_over_the_sound() -> None:
    obs = Observation(fx=0.3, fy=0.0, theta=90 / 180, d=1.0)
    turned = Observation(fx=0.3 + 5 / 56, fy=0.0, theta=85 / 180, d=1.0)
    result = judge(percept(obs), Action.BODY_LEFT, percept(turned, body_yaw=5))
    assert (result.mode, result.reward) == ("face", -1.0)  # the face moved away: no sound reward


# -- Eq. 8: nothing at all ----------------------------------------------------------------
def test_eq8_wait_with_nothing_is_100_anything_else_minus_1() -> None:
    result = judge(percept(), Action.WAIT, percept())
    assert (result.reward, result.terminated, result.outcome, result.mode) == (100.0, True, Outcome.IDLE, "idle")
    turn = judge(percept(), Action.BODY_LEFT, percept(body_yaw=5))
    assert (turn.reward, turn.terminated) == (-1.0, False)
    reset = judge(percept(), Action.RESET, percept())
    assert (reset.reward, reset.terminated, reset.outcome) == (-1.0, True, Outcome.WRONG_RESET)


# -- bookkeeping ----------------------------------------------------------------------------
def test_reward_terms_name_the_equation_that_paid() -> None:
    result = judge(percept(sound_at(40)), Action.BODY_LEFT, percept(sound_at(35), body_yaw=5))
    terms = result.reward_terms()
    assert set(terms) == {f"reward_{m}" for m in MODES}
    assert terms["reward_sound"] == 2.0 and sum(terms.values()) == 2.0


def test_success_needs_the_expected_completion() -> None:
    assert is_success(Outcome.INTERACTED, Outcome.INTERACTED)
    assert not is_success(Outcome.WATCHING, Outcome.INTERACTED)
    assert not is_success(Outcome.TIMEOUT, Outcome.TIMEOUT)
    assert not is_success(Outcome.BOUNDARY, Outcome.BOUNDARY)


def test_config_rejects_nan() -> None:
    with pytest.raises(ValueError, match="centred_threshold"):
        TaskConfig(centred_threshold=math.nan)


def test_dynamic_scenes_can_keep_waiting() -> None:
    cfg = TaskConfig(wait_ends_episode=False)
    obs = Observation(fx=0.0, fy=0.0, d=0.8)
    result = judge(percept(obs), Action.WAIT, percept(obs), cfg)
    # each rightful WAIT pays the waiting reward, not a completion: paid every step, 100 would be
    # worth 1 / (1 - 0.9) = 10 completions and outweigh greeting the person who walks up; 5 outpays
    # every loop of Eq. 7's +5 for a face moved closer (a loop needs a step that moves it away)
    assert (result.reward, result.terminated, result.outcome) == (5.0, False, Outcome.WATCHING)
    idle = judge(percept(), Action.WAIT, percept(), cfg)
    assert (idle.reward, idle.terminated, idle.outcome) == (5.0, False, Outcome.IDLE)
    interact = judge(percept(Observation(fx=0.0, fy=0.0, d=0.3)), Action.INTERACT, percept(), cfg)
    assert (interact.reward, interact.terminated, interact.outcome) == (100.0, True, Outcome.INTERACTED)


def test_defaults_are_the_papers_numbers() -> None:
    t = DEFAULT_TASK
    assert (t.completion_reward, t.step_penalty, t.boundary_penalty) == (100, -1, -10)
    assert (t.sound_turn_reward, t.look_up_reward, t.look_up_distance_weight, t.face_closer_reward) == (2, 3, 2, 5)
    assert (t.centred_threshold, t.reset_sound_threshold_deg, t.interaction_distance) == (0.25, 15, 0.5)
    assert (t.head_yaw_limit_deg, t.view_y_min_deg, t.view_y_max_deg, t.body_turn_limit_deg) == (90, 0, 135, 180)
    assert NOT_SEEN == -1.0 and NO_SOUND == -2.0


# -- beyond the paper: the voice cue and the who-to-greet rewards ----------------------------------
VOICE_TASK = TaskConfig(voice_cue=True, rewards="who-to-greet")


def test_rewards_are_chosen_by_name_and_an_unknown_name_is_refused() -> None:
    assert tuple(REWARDS) == REWARD_SETS == ("paper", "who-to-greet")
    assert DEFAULT_TASK.rewards == "paper"
    with pytest.raises(ValueError, match="TaskConfig.rewards: must be one of paper, who-to-greet"):
        TaskConfig(rewards="identity")


def test_a_voice_from_where_no_face_is_is_turned_to_as_eq4_and_nothing_completes_there() -> None:
    # a silent person's centred close face in front; a voice 90 deg to the left
    obs = Observation(fx=0.0, fy=0.0, bx=0.0, by=0.2, theta=90 / 180, d=0.4, v=1.0)
    turned = Observation(theta=85 / 180, d=1.0, v=1.0)
    result = judge(percept(obs), Action.BODY_LEFT, percept(turned, body_yaw=5), VOICE_TASK, at_target=False)
    assert (result.mode, result.reward, result.terminated) == ("voice", 2.0, False), "Eq. 4's +2"
    greeted = judge(percept(obs), Action.INTERACT, percept(obs), VOICE_TASK, at_target=False)
    assert greeted.outcome is Outcome.WRONG_INTERACT and greeted.reward == -1.0, "the caller comes first"
    # the paper's rewards (the evaluation's, with or without the cue), or the same sound as a noise:
    # the face in view completes (Eq. 7); whether it was the right person is the evaluation's question
    assert judge(percept(obs), Action.INTERACT, percept(obs)).outcome is Outcome.INTERACTED
    assert judge(percept(obs), Action.INTERACT, percept(obs), TaskConfig(voice_cue=True)).outcome is Outcome.INTERACTED
    noise = obs._replace(v=0.0)
    assert judge(percept(noise), Action.INTERACT, percept(noise), VOICE_TASK).outcome is Outcome.INTERACTED


def test_a_face_within_15_deg_of_the_voice_or_a_voice_in_front_is_the_callers() -> None:
    # face 10 deg left of centre (fx = -10/56), voice 20 deg left: 10 deg apart
    obs = Observation(fx=-10 / 56, fy=0.0, theta=20 / 180, d=0.4, v=1.0)
    assert judge(percept(obs), Action.BODY_LEFT, percept(obs), VOICE_TASK).mode == "face"
    far_apart = obs._replace(theta=40 / 180)  # 30 deg apart: someone else's face
    assert judge(percept(far_apart), Action.BODY_LEFT, percept(far_apart), VOICE_TASK, at_target=False).mode == "voice"
    in_front = Observation(theta=2 / 180, d=1.0, v=1.0)  # facing the voice, nobody seen: Eq. 4's return
    result = judge(percept(in_front), Action.RESET, percept(in_front), VOICE_TASK)
    assert result.outcome is Outcome.RETURNED and result.reward == 100.0


def test_identity_rewards_complete_only_at_the_target() -> None:
    close = Observation(fx=0.0, fy=0.0, d=0.4)
    far = Observation(fx=0.0, fy=0.0, d=0.7)
    assert judge(percept(close), Action.INTERACT, percept(close), VOICE_TASK, at_target=True).reward == 100.0
    wrong = judge(percept(close), Action.INTERACT, percept(close), VOICE_TASK, at_target=False)
    assert wrong.outcome is Outcome.WRONG_INTERACT and wrong.terminated and wrong.reward == -1.0
    watching = judge(percept(far), Action.WAIT, percept(far), VOICE_TASK, at_target=False)
    assert watching.outcome is Outcome.NONE and not watching.terminated and watching.reward == -1.0
    paper = judge(percept(close), Action.INTERACT, percept(close), DEFAULT_TASK, at_target=False)
    assert paper.outcome is Outcome.INTERACTED, "the paper's rewards do not look at identity"


def test_with_someone_to_attend_waiting_with_nobody_in_view_completes_nothing() -> None:
    """A child close below the view: the sonar reads them, nothing is seen; WAIT is no Eq. 8 completion
    while the scene has a target (identity rewards), and still one where nobody is to be attended."""
    unseen = Observation(d=0.1)
    result = judge(percept(unseen), Action.WAIT, percept(unseen), VOICE_TASK, at_target=False)
    assert (result.reward, result.terminated, result.outcome) == (-1.0, False, Outcome.NONE)
    nobody = judge(percept(), Action.WAIT, percept(), VOICE_TASK, at_target=True)
    assert (nobody.reward, nobody.terminated, nobody.outcome) == (100.0, True, Outcome.IDLE)
    # someone walking up: waiting while nobody is in view pays nothing (had it paid the waiting reward,
    # a robot that turned away from the walker and lost them would be paid as well as one that waited)
    keep_waiting = replace(VOICE_TASK, wait_ends_episode=False)
    coming = judge(percept(), Action.WAIT, percept(), keep_waiting, at_target=False)
    assert (coming.reward, coming.outcome) == (-1.0, Outcome.NONE)
    watched = judge(percept(Observation(fx=0.0, fy=0.0, d=0.8)), Action.WAIT, percept(), keep_waiting, at_target=True)
    assert (watched.reward, watched.terminated, watched.outcome) == (5.0, False, Outcome.WATCHING)


def test_the_callers_own_face_is_attended_up_to_30_deg_off_the_voice() -> None:
    """A front/back confusion left the held voice 25 deg right of the caller, whose centred close face
    is in view: greeting them completes (identity rewards know whose face it is); had the same face
    been someone else's, the voice would still come first. 35 deg off, the voice comes first even
    for the caller's face, so no face that far from a voice is paid for as the caller's."""
    caller = Observation(fx=0.0, fy=0.0, bx=0.0, by=0.2, theta=-25 / 180, d=0.4, v=1.0)
    greeted = judge(percept(caller), Action.INTERACT, percept(caller), VOICE_TASK, at_target=True)
    assert (greeted.outcome, greeted.reward, greeted.mode) == (Outcome.INTERACTED, 100.0, "face")
    assert judge(percept(caller), Action.INTERACT, percept(caller), VOICE_TASK, at_target=False).outcome is (
        Outcome.WRONG_INTERACT)
    # the head turned 10 deg left: the same centred face is now 10 + 25 = 35 deg from the voice
    beyond = judge(percept(caller, head_yaw=10.0), Action.INTERACT, percept(caller), VOICE_TASK, at_target=True)
    assert (beyond.outcome, beyond.mode) == (Outcome.WRONG_INTERACT, "voice")


def test_returning_from_a_sound_while_the_target_is_out_of_view_is_wrong() -> None:
    """Facing the held voice with nobody in view: where the caller stands out of view (the bearing was
    off), RESET ends the episode as wrong; where nobody is to be attended, it is Eq. 4's return."""
    facing = Observation(theta=2 / 180, d=1.0, v=1.0)
    missed = judge(percept(facing), Action.RESET, percept(facing), VOICE_TASK, at_target=False)
    assert (missed.outcome, missed.reward, missed.terminated) == (Outcome.WRONG_RESET, -1.0, True)
    nobody = judge(percept(facing), Action.RESET, percept(facing), VOICE_TASK, at_target=True)
    assert (nobody.outcome, nobody.reward) == (Outcome.RETURNED, 100.0)
    paper = judge(percept(facing), Action.RESET, percept(facing), DEFAULT_TASK, at_target=False)
    assert paper.outcome is Outcome.RETURNED, "the paper's rewards do not look at identity"


def test_once_the_voice_was_faced_any_face_is_attended() -> None:
    """The caller-first latch: after the robot has attended the held voice, a centred close face 40 deg
    from it is judged by Eq. 7 and identity alone (the caller's completes, someone else's is wrong);
    before the voice was faced, the voice still comes first."""
    face = Observation(fx=0.0, fy=0.0, bx=0.0, by=0.2, theta=40 / 180, d=0.4, v=1.0)
    greeted = judge(percept(face), Action.INTERACT, percept(face), VOICE_TASK, at_target=True, voice_faced=True)
    assert (greeted.outcome, greeted.mode) == (Outcome.INTERACTED, "face")
    other = judge(percept(face), Action.INTERACT, percept(face), VOICE_TASK, at_target=False, voice_faced=True)
    assert other.outcome is Outcome.WRONG_INTERACT and other.mode == "face"
    before = judge(percept(face), Action.INTERACT, percept(face), VOICE_TASK, at_target=True, voice_faced=False)
    assert (before.outcome, before.mode) == (Outcome.WRONG_INTERACT, "voice")
