"""The panorama world: Gymnasium conformance, conventions, determinism, bad input."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pepper_mj  # noqa: F401  (registers the environments)
from pepper_mj import pepper
from pepper_mj.actions import Action
from pepper_mj.scenes.people import Person, Sound
from pepper_mj.scenes.scene import Scene
from pepper_mj.task import Outcome
from pepper_mj.worlds.mujoco import MujocoConfig, MujocoEnv
from pepper_mj.worlds.panorama import PanoramaConfig, PanoramaEnv


def test_gymnasium_env_checker_passes_with_warnings_as_errors() -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make("pepper_mj/Panorama-v0")
    check_env(env.unwrapped, skip_render_check=False)


def test_sb3_env_checker_passes_with_warnings_as_errors() -> None:
    from stable_baselines3.common.env_checker import check_env

    check_env(PanoramaEnv(), warn=True)


def _steps_until_truncated(env: gym.Env) -> int:
    """Look left and right in an empty room (never an ending action) until time runs out."""
    env.reset(seed=0, options={"scene": {}})
    for step in range(1, 10_000):
        _, _, terminated, truncated, info = env.step(Action.HEAD_LEFT if step % 2 else Action.HEAD_RIGHT)
        assert not terminated
        if truncated:
            assert info["outcome"] == Outcome.TIMEOUT and info["is_success"] is False
            return step
    raise AssertionError("never truncated")


@pytest.mark.parametrize("world, config", [("Panorama-v0", PanoramaConfig), ("Mujoco-v1", MujocoConfig)])
def test_the_worlds_config_owns_the_step_limit_through_gym_make(world: str, config: type) -> None:
    default = gym.make(f"pepper_mj/{world}")
    assert isinstance(default.unwrapped, PanoramaEnv if world.startswith("Panorama") else MujocoEnv)
    assert _steps_until_truncated(default) == pepper.MAX_EPISODE_STEPS == 300, "the paper's limit by default"
    longer = gym.make(f"pepper_mj/{world}", config=config(max_episode_steps=500))
    assert _steps_until_truncated(longer) == 500


def _rollout(env: gym.Env, seed: int, steps: int = 400) -> list[tuple]:
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    trace = [(obs.tobytes(), info["scenario"])]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(int(rng.integers(9)))
        trace.append((obs.tobytes(), reward, terminated, truncated, info["outcome"]))
        if terminated or truncated:
            obs, info = env.reset()
            trace.append((obs.tobytes(), info["scenario"]))
    return trace


def test_same_seed_same_episodes_different_seeds_differ() -> None:
    assert _rollout(PanoramaEnv(), 7) == _rollout(PanoramaEnv(), 7)
    assert _rollout(PanoramaEnv(), 7) != _rollout(PanoramaEnv(), 8)


def test_every_observation_lies_in_the_observation_space() -> None:
    env = PanoramaEnv()
    rng = np.random.default_rng(0)
    for episode in range(300):
        obs, _ = env.reset(seed=episode, options={"scenario": episode % 5 + 1})
        assert env.observation_space.contains(obs)
        for _ in range(300):
            obs, _, terminated, truncated, _ = env.step(int(rng.integers(7)))  # no terminal actions: long walks
            assert env.observation_space.contains(obs), obs
            if terminated or truncated:
                break


def _scene_env(scene: Scene) -> tuple[PanoramaEnv, np.ndarray]:
    env = PanoramaEnv()
    obs, _ = env.reset(seed=0, options={"scene": scene})
    return env, obs


def test_body_left_raises_body_yaw_and_lowers_theta_for_a_sound_on_the_left() -> None:
    env, obs = _scene_env(Scene(sounds=(Sound(60.0),), expected=Outcome.RETURNED))
    assert obs[4] == pytest.approx(60 / 180)
    obs, reward, *_ = env.step(Action.BODY_LEFT)
    assert env.percept.pose.body_yaw == 5.0
    assert obs[4] == pytest.approx(55 / 180)
    assert reward == 2.0  # Eq. 4 through the world


def test_look_up_raises_the_view_and_a_face_up_left_reads_negative() -> None:
    # a person 10 deg to the left, 1.4 m away: the face is up and left of the view centre
    env, obs = _scene_env(Scene(people=(Person(10.0, 1.4, 1.7),), expected=Outcome.INTERACTED))
    fx, fy, bx, by, theta, d = obs
    assert fx < 0 and bx < 0, "left of centre reads negative (Eq. 1)"
    assert fy < 0, "above centre reads negative (Eq. 1)"
    assert fx == pytest.approx(-10 / 56)
    face_elevation = math.degrees(math.atan2(0.93 * 1.7 - 1.15, 1.4))
    assert fy == pytest.approx(-face_elevation / 44)
    obs2, *_ = env.step(Action.LOOK_UP)
    assert env.percept.pose.view_y == 68.0
    assert obs2[1] == pytest.approx(fy + 3 / 44)
    obs3, *_ = env.step(Action.HEAD_LEFT)
    assert env.percept.pose.head_yaw == 1.0 and obs3[0] == pytest.approx(fx + 1 / 56)
    assert d == pytest.approx((1.4 - 0.225 - 0.032 * 1.7) / 3.0), "the sonar reads the person in front of the body"


def test_the_sonar_looks_along_the_body_not_the_head() -> None:
    env, obs = _scene_env(Scene(people=(Person(45.0, 1.0),), expected=Outcome.INTERACTED))
    assert obs[5] == 1.0, "45 deg off the body's front is outside the 60 deg cone"
    for _ in range(3):
        obs, *_ = env.step(Action.BODY_LEFT)
    assert obs[5] == pytest.approx((1.0 - 0.225 - 0.032 * 1.7) / 3.0), "30 deg off: inside the cone"


def test_boundaries_end_the_episode_through_the_world() -> None:
    env, _ = _scene_env(Scene(expected=Outcome.IDLE))
    for step in range(1, 91):
        _, reward, terminated, _, _ = env.step(Action.HEAD_LEFT)
        assert not terminated, step
    _, reward, terminated, _, info = env.step(Action.HEAD_LEFT)
    assert (reward, terminated, info["outcome"], info["is_success"]) == (-10.0, True, Outcome.BOUNDARY, False)
    env, _ = _scene_env(Scene(expected=Outcome.IDLE))
    results = [env.step(Action.BODY_RIGHT) for _ in range(37)]
    assert [r[2] for r in results] == [False] * 36 + [True], "185 deg is past the 180 deg limit"


def test_timeout_truncates_at_300_steps_and_is_a_failure() -> None:
    env, _ = _scene_env(Scene(sounds=(Sound(100.0),), expected=Outcome.RETURNED))
    for step in range(300):
        _, _, terminated, truncated, info = env.step(Action.HEAD_LEFT if step % 2 else Action.HEAD_RIGHT)
        assert not terminated
    assert truncated and info["outcome"] == "timeout" and info["is_success"] is False


def test_info_carries_scenario_reward_terms_and_success_at_the_end() -> None:
    env = PanoramaEnv()
    env.reset(seed=3, options={"scenario": 5})
    _, reward, terminated, _, info = env.step(Action.WAIT)
    assert terminated and info["is_success"] is True and info["scenario"] == 5
    assert info["reward_idle"] == reward == 100.0
    assert {k for k in info if k.startswith("reward_")} == {
        "reward_boundary",
        "reward_voice",
        "reward_face",
        "reward_body",
        "reward_sound",
        "reward_idle",
    }


def test_reset_returns_to_the_start_pose() -> None:
    env, _ = _scene_env(Scene(sounds=(Sound(100.0),), expected=Outcome.RETURNED))
    env.step(Action.BODY_LEFT)
    env.step(Action.LOOK_UP)
    env.step(Action.RESET)
    assert tuple(env.percept.pose) == (0.0, 0.0, 65.0)


@pytest.mark.parametrize("bad", [9, -1, 2.5, "3", None, np.int64(12)])
def test_actions_outside_0_to_8_are_refused(bad: object) -> None:
    env = PanoramaEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="an action is an integer 0..8"):
        env.step(bad)


def test_numpy_and_enum_actions_are_accepted() -> None:
    env = PanoramaEnv()
    env.reset(seed=0, options={"scenario": 5})
    assert env.step(np.int64(0))[2] is True
    env.reset(seed=0, options={"scenario": 5})
    assert env.step(Action.WAIT)[2] is True


def test_bad_options_and_config_are_refused() -> None:
    env = PanoramaEnv()
    with pytest.raises(ValueError, match="unknown scenario"):
        env.reset(options={"scenario": 6})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"scenari": 1})
    with pytest.raises(ValueError, match="view_width_deg"):
        PanoramaConfig(view_width_deg=math.nan)
    with pytest.raises(ValueError, match="render_mode"):
        PanoramaEnv(render_mode="video")


def test_rgb_array_render_draws_the_view_moving() -> None:
    env = PanoramaEnv(render_mode="rgb_array")
    env.reset(seed=1, options={"scenario": 1})
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    env.step(Action.HEAD_LEFT)
    for _ in range(10):
        env.step(Action.HEAD_LEFT)
    assert not np.array_equal(first, env.render())
    env.close()


def test_sensor_imperfections_for_training_are_seeded_and_off_by_default() -> None:
    scene = Scene(people=(Person(0.0, 1.4, 1.7),), sounds=(Sound(90.0),), expected=Outcome.INTERACTED)
    exact = PanoramaEnv()
    assert exact.reset(seed=0, options={"scene": scene})[0][4] == pytest.approx(0.5)
    noisy = PanoramaEnv(PanoramaConfig(sound_noise_deg=10.0, detection_jitter=0.02))
    bearings = [noisy.reset(seed=s, options={"scene": scene})[0][4] * 180 for s in range(400)]
    assert np.std(bearings) == pytest.approx(10.0, rel=0.15) and np.mean(bearings) == pytest.approx(90.0, abs=1.5)
    first, again = noisy.reset(seed=3, options={"scene": scene})[0], noisy.reset(seed=3, options={"scene": scene})[0]
    np.testing.assert_array_equal(first, again)
    clean = exact.reset(seed=3, options={"scene": scene})[0]
    assert first[0] != clean[0] and abs(first[0] - clean[0]) < 0.1, "the face offset jitters a little"
    with pytest.raises(ValueError, match="sound_noise_deg"):
        PanoramaConfig(sound_noise_deg=-1.0)


def test_sound_outliers_err_uniformly_up_to_their_bound_in_their_share_of_episodes() -> None:
    """3 in 10 episodes hold a bearing up to 50 deg off (uniform), the rest the Gaussian 5 deg; with no
    outliers asked for the stream of draws is the one before (the paper's configs stay as they were)."""
    scene = Scene(people=(Person(0.0, 1.4, 1.7),), sounds=(Sound(90.0),), expected=Outcome.INTERACTED)
    env = PanoramaEnv(PanoramaConfig(sound_noise_deg=5.0, sound_outlier_probability=0.3, sound_outlier_deg=50.0))
    errors = np.array([env.reset(seed=s, options={"scene": scene})[0][4] * 180 - 90 for s in range(2000)])
    wide = np.abs(errors) > 20  # beyond 4 sigma of the Gaussian: outliers only
    assert np.abs(errors).max() <= 50.0 + 1e-4
    assert wide.mean() == pytest.approx(0.3 * 30 / 50, abs=0.03), "30 % outliers, 3/5 of them beyond 20 deg"
    assert np.std(errors[~wide & (np.abs(errors) < 12)]) < 6.0
    plain = PanoramaEnv(PanoramaConfig(sound_noise_deg=5.0))
    same = PanoramaEnv(PanoramaConfig(sound_noise_deg=5.0, sound_outlier_probability=0.0))
    for s in range(5):
        np.testing.assert_array_equal(plain.reset(seed=s)[0], same.reset(seed=s)[0])
    with pytest.raises(ValueError, match="sound_outlier_probability"):
        PanoramaConfig(sound_outlier_probability=1.5)


def test_keep_waiting_episodes_go_on_after_a_rightful_wait_and_end_as_that_wait() -> None:
    """With ``keep_waiting`` a rightful WAIT pays the waiting reward and the episode goes on until
    time runs out, judged a success (as waiting on the robot is); wrong moves still end it. The option
    draws nothing: the scenes are those of a world without it."""
    nobody = Scene(expected=Outcome.IDLE)
    env = PanoramaEnv(PanoramaConfig(max_episode_steps=10), keep_waiting=True)
    env.reset(seed=0, options={"scene": nobody})
    for step in range(10):
        _, reward, terminated, truncated, info = env.step(Action.WAIT)
        assert (reward, terminated, truncated) == (5.0, False, step == 9)
    assert info["outcome"] == Outcome.IDLE and info["is_success"]
    env.reset(seed=0, options={"scene": nobody})
    env.step(Action.WAIT)
    _, _, terminated, _, info = env.step(Action.INTERACT)
    assert terminated and info["outcome"] == Outcome.WRONG_INTERACT
    plain, keep = PanoramaEnv(), PanoramaEnv(keep_waiting=True)
    for s in range(5):
        np.testing.assert_array_equal(plain.reset(seed=s)[0], keep.reset(seed=s)[0])
    assert plain.config.task.wait_ends_episode and not keep.config.task.wait_ends_episode


def test_once_faced_the_voice_no_longer_comes_first_so_a_caller_off_a_wrong_bearing_is_greeted() -> None:
    """The held voice 35-45 deg left of a caller in front: the robot turns to it (nobody there), then
    back to the caller and greets them. The who-to-greet rewards latch: once the voice was faced it no
    longer comes first, so the caller's face, over 30 deg from the voice, can be greeted."""
    from pepper_mj.task import TaskConfig

    task = TaskConfig(voice_cue=True, rewards="who-to-greet")
    env = PanoramaEnv(PanoramaConfig(sound_outlier_probability=1.0, sound_outlier_deg=45.0, task=task))
    scene = Scene(people=(Person(0.0, 1.2, 1.7, speaking=True),), expected=Outcome.INTERACTED, target=0)
    seed = next(s for s in range(500) if 35 <= env.reset(seed=s, options={"scene": scene})[0][4] * 180 <= 45)
    obs, _ = env.reset(seed=seed, options={"scene": scene})
    while abs(obs[4] * 180) > 2.5:  # to the voice, the caller's face 35-45 deg off it: the voice first
        obs, reward, *_, info = env.step(Action.BODY_LEFT)
        assert info["mode"] == "voice" and reward == 2.0
    assert obs[0] == -1.0, "nobody where the voice seems to be"
    modes = []
    while env.percept.pose.body_yaw > 0:  # back to the caller
        obs, _, _, _, info = env.step(Action.BODY_RIGHT)
        modes.append(info["mode"])
    assert "voice" not in modes
    for _ in range(20):  # raise the view to the face
        if obs[0] != -1.0 and math.hypot(obs[0], obs[1]) < 0.25:
            break
        obs, *_ = env.step(Action.LOOK_UP if obs[1] < 0 or obs[0] == -1.0 else Action.LOOK_DOWN)
    _, reward, terminated, _, info = env.step(Action.INTERACT)
    assert terminated and info["outcome"] == Outcome.INTERACTED and info["greeted"] == 0


def test_random_start_pitch_is_off_by_default_and_in_look_steps_when_on() -> None:
    neutral = PanoramaEnv()
    views = set()
    for i in range(50):
        neutral.reset(seed=i)
        views.add(neutral.percept.pose.view_y)
    assert views == {pepper.VIEW_REFERENCE_Y_DEG}
    env = PanoramaEnv(PanoramaConfig(start_pitch_steps=5))
    offsets = []
    for i in range(400):
        env.reset(seed=i)
        offsets.append(round((env.percept.pose.view_y - pepper.VIEW_REFERENCE_Y_DEG) / env.config.pitch_step_deg, 9))
    assert set(offsets) <= set(range(-5, 6)) and all(float(o).is_integer() for o in offsets)
    assert 0.4 < offsets.count(0) / len(offsets) < 0.6  # half of the episodes start neutral
    assert min(offsets) == -5 and max(offsets) == 5


def test_stepping_after_the_end_of_an_episode_raises_instead_of_paying_again() -> None:
    env = PanoramaEnv()
    with pytest.raises(gym.error.ResetNeeded):
        env.step(Action.WAIT)
    env.reset(seed=0, options={"scenario": 5})
    _, reward, terminated, _, _ = env.step(Action.WAIT)
    assert terminated and reward == 100.0
    with pytest.raises(gym.error.ResetNeeded, match="call reset"):
        env.step(Action.WAIT)


def test_the_voice_cue_is_the_seventh_value_only_when_asked_for() -> None:
    caller = {"people": [{"azimuth_deg": 90.0, "distance_m": 1.2, "speaking": True}]}
    noise = {"sounds": [{"azimuth_deg": 90.0}]}
    paper = PanoramaEnv()
    assert paper.observation_space.shape == (6,) and paper.reset(seed=0, options={"scene": caller})[0].shape == (6,)
    env = PanoramaEnv(voice_cue=True)
    assert env.observation_space.shape == (7,)
    obs, _ = env.reset(seed=0, options={"scene": caller})
    assert obs.shape == (7,) and obs[4] == pytest.approx(0.5) and obs[6] == 1.0, "a caller: a voice"
    obs, _ = env.reset(seed=0, options={"scene": noise})
    assert obs[4] == pytest.approx(0.5) and obs[6] == 0.0, "a door bang: a noise"
    obs, _ = env.reset(seed=0, options={"scenario": 5})
    assert obs[6] == 0.0, "no sound, no voice"
    assert env.observation_space.contains(obs)


def test_walkers_move_their_dots_along_the_waypoints_as_in_mujoco() -> None:
    """The same walk as test_mujoco's: 3 m in front at 1 m/s, to 1.5 m, then 20 deg to the left;
    one action is 0.2 s of the world, so 16 WAITs reach the second waypoint, facing the robot."""
    env = PanoramaEnv()
    scene = {"keep_waiting": True,
             "people": [{"azimuth_deg": 0.0, "distance_m": 3.0, "height_m": 1.7, "waypoints": [[0.0, 1.5], [20.0, 1.5]],
                         "speed_mps": 1.0}]}
    env.reset(seed=0, options={"scene": scene})
    assert env.percept.obs.d == 1.0, "3 m away: beyond the sonar's range"
    env.step(Action.WAIT)
    start = Person(azimuth_deg=0.0, distance_m=3.0, height_m=1.7)
    assert env.snapshot()["bodies"][0][1] == pytest.approx(
        65 + math.degrees(math.atan2(pepper.BODY_HEIGHT_FRACTION * 1.7 - pepper.CAMERA_HEIGHT_M, 2.8)), abs=1e-9)
    assert env._targets[0].sonar_range == pytest.approx(start.sonar_range_m - 0.2)
    assert env._targets[0].shows_face, "walking straight at the robot, they face it"
    for _ in range(15):
        env.step(Action.WAIT)
    target = env._targets[0]
    assert target.azimuth == pytest.approx(20.0, abs=1e-6)
    assert target.sonar_range == pytest.approx(Person(20.0, 1.5, 1.7).sonar_range_m, abs=1e-6)
    assert target.shows_face, "past the last waypoint they face the robot"
    assert env.percept.obs.d < 0.5 and env.percept.obs.bx != -1.0, "in the sonar cone and the view"


def test_walking_sideways_shows_no_face_and_the_walker_is_the_one_tracked() -> None:
    env = PanoramaEnv()
    scene = {"keep_waiting": True, "target": 0, "expected": "interacted",
             "people": [{"azimuth_deg": 20.0, "distance_m": 2.0, "height_m": 1.7, "waypoints": [[-20.0, 2.0]],
                         "speed_mps": 0.5}]}
    env.reset(seed=0, options={"scene": scene})
    assert env._targets[0].shows_face, "standing: they face the robot"
    env.step(Action.WAIT)
    assert not env._targets[0].shows_face, "crossing the view side-on: no face for a face detector"
    assert env._targets[0].azimuth < 20.0


def test_the_torso_band_keeps_a_body_whose_centre_left_the_view_at_its_edge() -> None:
    """A 1.7 m adult 0.6 m away: body centre (0.6 H = 1.02 m) 12.2 deg below the camera, the band's top
    (0.7 H = 1.19 m) 3.8 deg above it. Looking up 12 LOOK steps (36 deg) puts the view's bottom edge at
    +14.15 deg: centre and band below it, nothing reported. At 6 steps (18 deg) the edge is at -3.85:
    the centre is below, the band's top in view, so with the band the body sits at the bottom edge."""
    person = {"azimuth_deg": 0.0, "distance_m": 0.6, "height_m": 1.7}
    for body_band, seen in ((False, False), (True, True)):
        env = PanoramaEnv(PanoramaConfig(body_band=body_band))
        env.reset(seed=0, options={"scene": {"people": [person]}})
        for _ in range(6):
            env.step(Action.LOOK_UP)
        obs = env.percept.obs
        assert obs.body_seen is seen
        if seen:
            from pepper_mj.observation import image_offsets

            edge = image_offsets(0.0, pepper.VIEW_HEIGHT_DEG / 2)[1]
            assert obs.by == pytest.approx(edge) and edge > 0.49, "reported at the bottom edge of the view"
        for _ in range(6):
            env.step(Action.LOOK_UP)
        assert not env.percept.obs.body_seen, "the band below the view too"
