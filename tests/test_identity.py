"""The identity judge: success is the right outcome for the right person, in every world.

Hand-built scenes: a silent person close in front while another person calls
from the side. Greeting the silent one (what a policy that attends faces first
does) is a failure counted as a wrong person; turning to the caller and
greeting them is a success; a far person is watched, and greeting them fails.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pepper_mj import pepper
from pepper_mj.actions import Action
from pepper_mj.naoqi import keys
from pepper_mj.observation import FIELDS
from pepper_mj.policy import ScriptedPolicy
from pepper_mj.scenes.cases import family_cases
from pepper_mj.scenes.dicts import scene_from_dict
from pepper_mj.scenes.scene import who_to_greet
from pepper_mj.task import Outcome, wrong_person
from pepper_mj.worlds.mujoco import MujocoEnv
from pepper_mj.worlds.panorama import PanoramaEnv

SILENT_IN_FRONT_CALLER_LEFT = {"people": [
    {"azimuth_deg": 0.0, "distance_m": 1.2, "height_m": 1.7},
    {"azimuth_deg": 90.0, "distance_m": 1.2, "height_m": 1.7, "speaking": True},
]}
FAR_IN_FRONT = {"people": [{"azimuth_deg": 0.0, "distance_m": 2.3, "height_m": 1.7}]}


def test_the_rule_puts_the_caller_first_then_the_nearest_person_in_view() -> None:
    assert who_to_greet(scene_from_dict(SILENT_IN_FRONT_CALLER_LEFT)) == (1, Outcome.INTERACTED)
    near_and_far = {"people": [{"azimuth_deg": 10, "distance_m": 2.4}, {"azimuth_deg": -10, "distance_m": 1.1}]}
    assert who_to_greet(scene_from_dict(near_and_far)) == (1, Outcome.INTERACTED)
    assert who_to_greet(scene_from_dict(FAR_IN_FRONT)) == (0, Outcome.WATCHING)
    behind = {"people": [{"azimuth_deg": 150, "distance_m": 1.1}]}  # silent and out of view: nobody to attend
    assert who_to_greet(scene_from_dict(behind)) == (None, Outcome.IDLE)
    turned = {"people": [{"azimuth_deg": 0, "distance_m": 1.1, "facing_deg": 180}], "sounds": [{"azimuth_deg": 90}]}
    assert who_to_greet(scene_from_dict(turned)) == (None, Outcome.RETURNED), "a back shows no face"
    assert scene_from_dict({**SILENT_IN_FRONT_CALLER_LEFT, "target": 0}).target == 0, "a scene may name it"


def play(env, scene: dict, opening: list[Action], seed: int = 0, steps: int = 300) -> dict:
    """``opening`` by hand, then the scripted oracle (faces first) until the episode ends."""
    obs, start = env.reset(seed=seed, options={"scene": scene})
    policy = ScriptedPolicy()
    for step in range(steps):
        action = opening[step] if step < len(opening) else policy.act(obs)
        obs, _, terminated, truncated, info = env.step(int(action))
        if terminated or truncated:
            info["expected"] = start["expected"]
            return info
    raise AssertionError("the episode did not end")


TURN_TO_CALLER = [Action.BODY_LEFT] * 18  # 90 deg at 5 deg a step


@pytest.fixture(scope="module", params=["panorama", "mujoco"])
def world(request):
    env = PanoramaEnv() if request.param == "panorama" else MujocoEnv()
    yield env
    env.close()


def test_greeting_the_silent_person_while_another_calls_is_a_wrong_person_failure(world) -> None:
    info = play(world, SILENT_IN_FRONT_CALLER_LEFT, [])
    assert info["outcome"] == Outcome.INTERACTED and info["greeted"] == 0 and info["target"] == 1
    assert info["is_success"] is False and wrong_person(info)


def test_turning_to_the_caller_and_greeting_them_is_a_success(world) -> None:
    info = play(world, SILENT_IN_FRONT_CALLER_LEFT, TURN_TO_CALLER)
    assert info["outcome"] == Outcome.INTERACTED and info["greeted"] == info["target"] == 1
    assert info["is_success"] is True and not wrong_person(info)


def test_a_far_person_is_watched_not_greeted(world) -> None:
    info = play(world, FAR_IN_FRONT, [])
    assert info["outcome"] == Outcome.WATCHING and info["greeted"] == info["target"] == 0 and info["is_success"]
    # interacting with the same centred face is wrong: the person is out of range
    world.reset(seed=0, options={"scene": FAR_IN_FRONT})
    policy = ScriptedPolicy()
    obs = world.percept.obs.to_array()
    while (action := policy.act(obs)) != Action.WAIT:
        obs, *_ = world.step(action)
    _, _, terminated, _, info = world.step(Action.INTERACT)
    assert terminated and info["outcome"] == Outcome.WRONG_INTERACT and not info["is_success"]


def test_the_state_holds_the_nearest_person_in_view(world) -> None:
    scene = {"people": [{"azimuth_deg": 3, "distance_m": 2.4}, {"azimuth_deg": -12, "distance_m": 1.1}]}
    obs, _ = world.reset(seed=0, options={"scene": scene})
    assert obs[2] == pytest.approx(12 / 56, abs=0.05), "the near person (12 deg right), not the central one"


# -- the virtual robot's judge, through its NAOqi services (in process, no transport) ----------------
def test_the_virtual_robots_judge_checks_whom_it_greeted() -> None:
    from pepper_mj.naoqi.virtual import VirtualConfig, VirtualPepper, services
    from pepper_mj.scenes.scene_files import SceneFamily

    family = SceneFamily("caller-left", spec=SILENT_IN_FRONT_CALLER_LEFT)
    robot = VirtualPepper(family_cases([family]), VirtualConfig(time_factor=20.0, intermission_s=0.5))
    naoqi = services(robot)
    motion, posture, speech = naoqi["ALMotion"], naoqi["ALRobotPosture"], naoqi["ALAnimatedSpeech"]
    robot.start()
    try:
        motion.wakeUp()
        posture.goToPosture("StandInit", 0.5)  # judging starts on a freshly staged scene
        up = -math.atan2(pepper.FACE_HEIGHT_FRACTION * 1.7 - pepper.CAMERA_HEIGHT_M, 1.2)  # NAOqi: negative looks up
        motion.angleInterpolationWithSpeed("HeadPitch", up, 0.5)
        speech.say("hello, you in front")  # the silent person
        motion.moveTo(0.0, 0.0, math.pi / 2)  # the next staging of the same family: turn to the caller
        motion.angleInterpolationWithSpeed("HeadPitch", up, 0.5)
        speech.say("hello, caller")
        records = robot.memory[keys.EPISODES]
    finally:
        robot.stop()
    first, second = records[0], records[1]
    assert first["outcome"] == "interacted" and first["greeted"] == 0 and first["target"] == 1
    assert not first["success"]
    assert second["outcome"] == "interacted" and second["greeted"] == second["target"] == 1 and second["success"]


def test_the_evaluation_json_counts_wrong_person_outcomes() -> None:
    from pepper_mj.evaluation import evaluate
    from pepper_mj.scenes.scene_files import SceneFamily
    from pepper_mj.worlds import WorldSpec

    class PaperOracle(ScriptedPolicy):
        state = FIELDS  # the paper's 6-D state: no voice cue, so the face in view wins

    families = [SceneFamily("caller-left", spec=SILENT_IN_FRONT_CALLER_LEFT)]
    result = evaluate(PaperOracle(), WorldSpec("panorama"), 5, seed=0, progress=False,
                      cases=family_cases(families)).to_json()
    row = result["scenarios"]["caller-left"]
    assert row["successes"] == 0 and row["wrong_person"] == 5 and result["total"]["wrong_person"] == 5
    assert np.isfinite(result["positive_reward_rate"])
