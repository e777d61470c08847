"""Faces only as far as the camera resolves them, bodies within the person detector's range, and
watching a person too far for a face, checked against the pinhole camera computed by hand and the
paper's rules where the camera is the paper's."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import pytest

import pepper_mj  # noqa: F401  (registers the worlds)
from pepper_mj.actions import Action
from pepper_mj.observation import Observation
from pepper_mj.rewards import judge
from pepper_mj.task import Outcome, Percept, Pose, TaskConfig
from pepper_mj.worlds.mujoco import MujocoConfig, MujocoEnv
from pepper_mj.worlds.panorama import PanoramaConfig, PanoramaEnv

# By hand: ALFaceDetection's 320-pixel image spans 56.3 deg, so its focal length is 160 / tan(28.15 deg)
# = 299.1 px, and a 0.15 m face is 20 px wide (the detector's smallest) 299.1 * 0.15 / 20 = 2.243 m away.
FOCAL_PX = 160 / math.tan(math.radians(28.15))
FACE_LIMIT_M = FOCAL_PX * 0.15 / 20
CAMERA_FORWARD_M, CAMERA_HEIGHT_M = 0.0868, 1.15


def _face_distance_m(axis_distance_m: float, height_m: float = 1.7) -> float:
    """From the head camera to the face of an upright person of ``height_m`` (face at 0.93 of stature)."""
    return math.hypot(axis_distance_m - CAMERA_FORWARD_M, 0.93 * height_m - CAMERA_HEIGHT_M)


def _first_percept(env, distance_m: float) -> Observation:
    env.reset(seed=0, options={"scene": _alone_at(distance_m)})
    return env.unwrapped.percept.obs


def _alone_at(distance_m: float) -> dict:
    """A scene with one silent person straight ahead (whom the who-to-greet rule names)."""
    return {"people": [{"azimuth_deg": 0.0, "distance_m": distance_m}]}


@pytest.fixture(scope="module")
def mujoco_env() -> MujocoEnv:
    env = MujocoEnv()
    yield env
    env.close()


@pytest.mark.parametrize("distance_m", [1.6, 2.1, 2.25, 2.45, 2.8])
def test_a_face_is_seen_exactly_as_far_as_it_is_20_pixels_wide_in_both_worlds(mujoco_env, distance_m) -> None:
    assert FACE_LIMIT_M == pytest.approx(2.243, abs=1e-3)
    resolved = _face_distance_m(distance_m) <= FACE_LIMIT_M
    panorama = PanoramaEnv(PanoramaConfig(camera_range=True))
    assert _first_percept(panorama, distance_m).face_seen is resolved
    assert _first_percept(panorama, distance_m).body_seen
    # the MuJoCo camera measures depth along its axis, a little under the distance to a face above it
    assert _first_percept(mujoco_env, distance_m).face_seen is (distance_m < 2.3)
    assert _first_percept(mujoco_env, distance_m).body_seen
    assert _first_percept(PanoramaEnv(), distance_m).face_seen  # the paper's camera sees every face


def test_a_body_beyond_the_person_detectors_35_metres_is_not_seen(mujoco_env) -> None:
    assert _first_percept(mujoco_env, 3.3).body_seen
    assert not _first_percept(mujoco_env, 3.8).body_seen
    assert not _first_percept(PanoramaEnv(PanoramaConfig(camera_range=True)), 3.8).body_seen
    assert _first_percept(PanoramaEnv(), 3.8).body_seen


def test_a_share_of_the_panoramas_episodes_may_see_with_the_papers_camera() -> None:
    """``paper_camera_probability``: in that share of the episodes the face 2.8 m away (beyond the 2.24 m
    Pepper's camera resolves) is seen and watching is judged by the face; in the rest it is not, and
    the body is watched. One draw an episode, where the share is neither 0 nor absent."""
    always = PanoramaEnv(PanoramaConfig(camera_range=True, paper_camera_probability=1.0))
    assert _first_percept(always, 2.8).face_seen and not always.episode.task.body_watching
    never = PanoramaEnv(PanoramaConfig(camera_range=True, paper_camera_probability=0.0))
    assert not _first_percept(never, 2.8).face_seen and never.episode.task.body_watching
    half = PanoramaEnv(PanoramaConfig(camera_range=True, paper_camera_probability=0.5))
    seen = []
    for seed in range(200):
        half.reset(seed=seed, options={"scene": _alone_at(2.8)})
        seen.append(half.percept.obs.face_seen)
        assert half.episode.task.body_watching is not seen[-1]
    assert 0.4 < sum(seen) / len(seen) < 0.6
    assert _first_percept(PanoramaEnv(PanoramaConfig(paper_camera_probability=1.0)), 3.8).body_seen  # the paper's


def test_mujoco_v1_has_the_cameras_range_and_v0_the_papers_camera() -> None:
    assert gym.make("pepper_mj/Mujoco-v1").unwrapped.config.sim.camera_range
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # gymnasium: "v0 is out of date"
        v0 = gym.make("pepper_mj/Mujoco-v0", hearing="acoustic").unwrapped
    assert not v0.config.sim.camera_range and not v0.config.task.body_watching
    assert v0.config.sim.hearing == "acoustic"
    assert _first_percept(v0, 2.8).face_seen
    v0.close()


def _far_body(bx: float, d: float = 0.8, head_yaw: float = 0.0) -> Percept:
    return Percept(Observation(bx=bx, by=0.1, theta=0.0, d=d), Pose(head_yaw=head_yaw))


@pytest.mark.parametrize("rewards", ["paper", "who-to-greet"])
def test_waiting_on_a_far_body_centred_in_front_is_watching_only_where_the_camera_has_a_range(rewards) -> None:
    paper, camera = TaskConfig(rewards=rewards), TaskConfig(rewards=rewards, body_watching=True)
    centred = _far_body(bx=0.1)
    assert judge(centred, Action.WAIT, centred, camera).outcome is Outcome.WATCHING
    assert judge(centred, Action.WAIT, centred, paper).outcome is Outcome.NONE  # Eq. 7 asks for the face
    # not centred (|bx| >= 0.25), too close to watch (d <= 0.5), or off the body's front (> 25 deg)
    for percept in (_far_body(bx=0.3), _far_body(bx=0.1, d=0.45), _far_body(bx=0.1, head_yaw=35.0)):
        assert judge(percept, Action.WAIT, percept, camera).outcome is Outcome.NONE
    # INTERACT still needs a face; the who-to-greet rewards watch the scene's target only
    assert judge(centred, Action.INTERACT, centred, camera).outcome is Outcome.WRONG_INTERACT
    watched_other = judge(centred, Action.WAIT, centred, camera, at_target=False).outcome
    assert watched_other is (Outcome.WATCHING if rewards == "paper" else Outcome.NONE)


def test_the_worlds_task_follows_its_camera() -> None:
    assert MujocoConfig().task.body_watching and PanoramaConfig(camera_range=True).task.body_watching
    assert not PanoramaConfig().task.body_watching
    assert not PanoramaConfig(task=TaskConfig(body_watching=True)).task.body_watching


def test_a_person_too_far_for_a_face_is_watched_by_the_body_and_judged_the_right_person(mujoco_env) -> None:
    mujoco_env.reset(seed=0, options={"scene": _alone_at(2.7)})
    assert not mujoco_env.percept.obs.face_seen and mujoco_env.percept.obs.body_seen
    *_, terminated, _, info = mujoco_env.step(Action.WAIT)
    assert terminated and info["outcome"] == Outcome.WATCHING and info["greeted"] == 0 and info["is_success"]

