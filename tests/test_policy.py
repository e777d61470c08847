"""Built-in policies: the scripted oracle solves the paper's protocol, random is seeded."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import pepper_mj  # noqa: F401  (registers the environments)
from pepper_mj.actions import Action
from pepper_mj.evaluation import evaluate
from pepper_mj.observation import FIELDS, MOTION_FIELDS, VOICE_FIELDS, cue_options
from pepper_mj.policy import Policy, RandomPolicy, ScriptedPolicy, load
from pepper_mj.scenes.scene import SCENARIOS
from pepper_mj.worlds import WorldSpec
from pepper_mj.worlds.options import WorldOptions
from pepper_mj.worlds.panorama import PanoramaConfig


@pytest.mark.parametrize("seed", [0, 12345])
def test_scripted_oracle_solves_every_scenario(seed: int) -> None:
    result = evaluate(load("builtin:scripted"), WorldSpec("panorama"), 200, seed=seed, progress=False)
    for k in SCENARIOS:
        stats = result.scenarios[k]
        assert stats.episodes == 200
        assert stats.success_rate >= 0.99, (k, dict(stats.outcomes))


def test_scripted_policy_follows_the_rules_on_hand_made_states() -> None:
    p = ScriptedPolicy()
    assert p.act(np.array([-1, -1, -1, -1, -2, 1.0])) == 0, "nothing: wait"
    assert p.act(np.array([-1, -1, -1, -1, 90 / 180, 1.0])) == 1, "sound on the left: body left"
    assert p.act(np.array([-1, -1, -1, -1, -90 / 180, 1.0])) == 2, "sound on the right: body right"
    assert p.act(np.array([-1, -1, -1, -1, 10 / 180, 1.0])) == 1, "sound 10 deg left: face it squarely first"
    assert p.act(np.array([-1, -1, -1, -1, 2 / 180, 1.0])) == 7, "sound in front, nobody: reset"
    assert p.act(np.array([-1, -1, 0.0, 0.1, -2, 0.4])) == 5, "only a body: look up"
    assert p.act(np.array([0.05, 0.05, 0.05, 0.3, -2, 0.4])) == 8, "centred close face: interact"
    assert p.act(np.array([0.05, 0.05, 0.05, 0.3, -2, 0.7])) == 0, "centred far face: wait"
    assert p.act(np.array([-0.4, 0.0, -0.4, 0.3, -2, 0.4])) == 1, "face far to the left: body left"
    assert p.act(np.array([0.0, -0.4, 0.0, 0.1, -2, 0.4])) == 5, "face high: look up"


def test_scripted_looks_down_for_someone_close_below_the_view_as_far_as_the_head_goes() -> None:
    policy = ScriptedPolicy()
    close_unseen = np.array([-1.0, -1.0, -1.0, -1.0, -2.0, 0.2])  # sonar 0.6 m, nothing in view or heard
    # Pepper's head pitches 36.5 deg down; 3 deg steps: 12 of them (36 deg), then the 13th would pass it
    actions = [Action(policy.act(close_unseen)) for _ in range(14)]
    assert actions == [Action.LOOK_DOWN] * 12 + [Action.WAIT] * 2
    policy.reset()
    assert Action(policy.act(close_unseen)) is Action.LOOK_DOWN, "a new episode starts level"
    far_unseen = np.array([-1.0, -1.0, -1.0, -1.0, -2.0, 0.7])
    assert Action(ScriptedPolicy().act(far_unseen)) is Action.WAIT, "nothing close: wait, as the paper"


def test_scripted_greets_a_child_at_the_tablet_below_the_view_in_mujoco() -> None:
    from pepper_mj.worlds.mujoco import MujocoEnv

    env = MujocoEnv()
    scene = {"people": [{"azimuth_deg": 0.0, "distance_m": 0.52, "height_m": 1.02}]}
    obs, _ = env.reset(seed=0, options={"scene": scene})
    assert obs[0] == -1.0 and obs[2] == -1.0 and obs[5] < 0.5, "the child is below the view; the sonar sees them"
    policy, done = ScriptedPolicy(), False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        done = terminated or truncated
    assert info["outcome"] == "interacted" and info["greeted"] == 0 and info["is_success"]
    env.close()


@pytest.mark.parametrize("spec", ["builtin:default", "builtin:scripted"])
def test_waiting_that_goes_on_is_kept_up_as_on_the_robot(spec: str) -> None:
    """On the robot watching is WAIT after WAIT (the virtual Pepper judges it after 3 s without a
    move). Judged so in the panorama (``evaluate --keep-waiting``), the shipped default and the oracle
    are still rightly waiting when time runs out: a policy with memory that alternated WAIT and a move
    there (65 % in scenario 1) failed the qi acceptance the same way."""
    world = WorldSpec("panorama", PanoramaConfig(max_episode_steps=100), WorldOptions(keep_waiting=True))
    result = evaluate(load(spec), world, 30, seed=8, progress=False)
    for key, row in result.scenarios.items():
        assert row.success_rate >= 0.95, (key, dict(row.outcomes))
    assert result.scenarios[5].mean_steps == 100, "nobody there: WAIT until time runs out"


def test_random_policy_is_seeded_per_episode() -> None:
    obs = np.zeros(6, dtype=np.float32)
    a, b = RandomPolicy(), RandomPolicy()
    a.reset(5)
    b.reset(5)
    seq_a = [a.act(obs) for _ in range(50)]
    assert seq_a == [b.act(obs) for _ in range(50)]
    assert set(seq_a) <= set(range(9)) and len(set(seq_a)) > 3


@pytest.mark.parametrize("spec, state, memory", [
    ("builtin:default", MOTION_FIELDS, True),
    ("builtin:scripted", VOICE_FIELDS, True),
    ("builtin:basic-awareness", FIELDS, True),
    ("builtin:random", FIELDS, True),
])
def test_a_loaded_policy_says_what_it_needs(spec: str, state: tuple, memory: bool) -> None:
    """Its spec, the state it reads and the world options that give it, and whether it has memory; a
    world made with those options gives it states of that size."""
    policy = load(spec)
    assert isinstance(policy, Policy) and policy.spec == spec
    assert (policy.state, policy.memory) == (state, memory)
    assert policy.world_options == cue_options(state)
    env = gym.make("pepper_mj/Panorama-v0", **policy.world_options)
    obs, _ = env.reset(seed=0)
    policy.reset(0)
    assert obs.shape == (len(state),) and 0 <= policy.act(obs) < 9


@pytest.mark.parametrize("spec", ["builtin:nope", "scripted", "", "builtin:"])
def test_unknown_policies_are_refused(spec: str) -> None:
    with pytest.raises(ValueError, match="unknown policy"):
        load(spec)


def test_basic_awareness_finds_and_engages_people_but_looks_at_sounds_with_its_head() -> None:
    result = evaluate(load("builtin:basic-awareness"), WorldSpec("panorama"), 100, seed=3, progress=False)
    for k in (1, 2, 4, 5):
        assert result.scenarios[k].success_rate >= 0.95, (k, dict(result.scenarios[k].outcomes))
    # scenario 3: it looks at the empty source with the head and goes back without turning its body,
    # which the paper does not count as "turning towards the sound source" (Eq. 4: |theta| <= 15)
    assert result.scenarios[3].outcomes["wrong_reset"] >= 80
    assert result.scenarios[1].mean_steps > 3 * evaluate(
        load("builtin:scripted"), WorldSpec("panorama"), 100, seed=3, progress=False
    ).scenarios[1].mean_steps, "head-first looking at 1 deg a step is slow"


def test_basic_awareness_counts_its_head_steps_and_resets_per_episode() -> None:
    policy = load("builtin:basic-awareness")
    sound_left = np.array([-1, -1, -1, -1, 40 / 180, 1.0], dtype=np.float32)
    assert [policy.act(sound_left) for _ in range(3)] == [3, 3, 3], "head first, towards the sound"
    assert policy.head_yaw == 3.0
    policy.reset(0)
    assert policy.head_yaw == 0.0


def test_scripted_looks_either_side_of_a_voice_it_faces_before_giving_up_on_it() -> None:
    def voice(bearing_deg: float, v: float = 1.0) -> np.ndarray:
        return np.array([-1.0, -1.0, -1.0, -1.0, bearing_deg / 180.0, 1.0, v])

    policy = ScriptedPolicy()
    # turning left moves the voice to the right of the body (negative bearings), and back
    steps = [(0.0, Action.BODY_LEFT), (-25.0, Action.BODY_LEFT), (-31.0, Action.BODY_RIGHT), (0.0, Action.BODY_RIGHT),
             (31.0, Action.BODY_LEFT), (10.0, Action.BODY_LEFT), (1.0, Action.RESET)]
    for bearing, expected in steps:
        assert Action(policy.act(voice(bearing))) is expected, bearing
    assert Action(ScriptedPolicy().act(voice(1.0, v=0.0))) is Action.RESET, "a noise in front, nobody: return"
