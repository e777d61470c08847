"""Random crowds: seeded, within the lobby's ranges, unambiguous for the rule, and solvable by the oracle."""

from __future__ import annotations

import numpy as np
import pytest

from pepper_mj import pepper
from pepper_mj.evaluation import evaluate
from pepper_mj.policy import ScriptedPolicy
from pepper_mj.scenes.cases import crowd_case
from pepper_mj.scenes.crowds import (
    EDGE_BAND_DEG,
    STOP_BEARING_DEG,
    TARGET_CLEAR_DEG,
    clear,
    sample_crowd,
    sample_walker,
)
from pepper_mj.scenes.scene import Scene, expected_outcome, who_to_greet
from pepper_mj.task import Outcome
from pepper_mj.worlds import WorldSpec


def test_the_same_seed_draws_the_same_crowd() -> None:
    assert sample_crowd(np.random.default_rng(5)) == sample_crowd(np.random.default_rng(5))
    assert sample_crowd(np.random.default_rng(5)) != sample_crowd(np.random.default_rng(6))


def test_crowds_keep_to_the_rule_and_its_clear_cases() -> None:
    rng = np.random.default_rng(0)
    sizes, outcomes = set(), set()
    for _ in range(500):
        scene = sample_crowd(rng)
        assert (scene.target, scene.expected) == who_to_greet(scene), "the rule names the target"
        assert clear(scene)
        callers = sum(p.speaking for p in scene.people)
        assert callers <= 1 and not (scene.sounds and callers), "one sound at most: a voice or a noise"
        for p in scene.people:
            assert 1.0 <= p.height_m <= 1.95 and 0.8 <= p.build <= 1.6
            assert not EDGE_BAND_DEG[0] <= abs(pepper.wrap_deg(p.azimuth_deg)) <= EDGE_BAND_DEG[1]
            if p.speaking:
                assert p.facing_deg == 0.0, "a caller looks at the robot"
        sizes.add(len(scene.people))
        outcomes.add(scene.expected)
    assert sizes == {0, 1, 2, 3, 4}
    assert outcomes == {Outcome.INTERACTED, Outcome.WATCHING, Outcome.RETURNED, Outcome.IDLE}


def test_clear_refuses_a_caller_hidden_behind_a_nearer_person() -> None:
    from pepper_mj.scenes.people import Person

    caller = Person(azimuth_deg=90.0, distance_m=2.5, speaking=True)
    nearer = Person(azimuth_deg=90.0 + TARGET_CLEAR_DEG / 2, distance_m=1.2)
    assert not clear(Scene(people=(caller, nearer)))
    assert clear(Scene(people=(caller, Person(azimuth_deg=90.0 + 2 * TARGET_CLEAR_DEG, distance_m=1.2))))


@pytest.mark.parametrize("world, episodes", [("panorama", 300), ("mujoco", 60)])
def test_the_scripted_oracle_greets_the_right_person_in_crowds(world: str, episodes: int) -> None:
    result = evaluate(ScriptedPolicy(), WorldSpec(world), episodes, seed=31,
                      progress=False, cases=[crowd_case()])
    row = result.scenarios["crowd"]
    assert row.success_rate >= 0.97 and row.wrong_person <= 0.01 * episodes, (row.success_rate, row.outcomes)


def test_walkers_come_up_from_anywhere_and_the_scene_names_them_with_the_outcome_where_they_stop() -> None:
    from dataclasses import replace

    rng = np.random.default_rng(3)
    outcomes, starts = set(), []
    for _ in range(300):
        scene = sample_walker(rng)
        (walker,) = scene.people
        assert scene.target == 0 and scene.keep_waiting and not walker.speaking
        ((stop_bearing, stop_distance),) = walker.waypoints
        assert abs(stop_bearing) <= STOP_BEARING_DEG and 0.4 <= walker.speed_mps <= 1.0
        assert scene.expected == expected_outcome(replace(walker, azimuth_deg=stop_bearing, distance_m=stop_distance))
        outcomes.add(scene.expected)
        starts.append(walker.azimuth_deg)
    assert outcomes == {Outcome.INTERACTED, Outcome.WATCHING}
    assert min(starts) < -150 and max(starts) > 150, "from behind as well as from in front"


@pytest.mark.parametrize("world, episodes", [("panorama", 200), ("mujoco", 30)])
def test_the_scripted_oracle_greets_or_watches_walkers_as_they_stop(world: str, episodes: int) -> None:
    result = evaluate(ScriptedPolicy(), WorldSpec(world), episodes, seed=32,
                      progress=False, cases=[crowd_case(kind="walker")])
    row = result.scenarios["walker"]
    assert row.success_rate >= 0.97, (row.success_rate, row.outcomes)


def test_people_at_the_tablet_stand_close_in_front_to_be_greeted_and_children_may_be_below_the_view() -> None:
    from pepper_mj.scenes.crowds import AT_THE_TABLET_DEG, AT_THE_TABLET_M, sample_at_the_tablet
    from pepper_mj.worlds.panorama import PanoramaEnv

    rng = np.random.default_rng(4)
    env = PanoramaEnv()
    unseen = 0
    for i in range(300):
        scene = sample_at_the_tablet(rng)
        (person,) = scene.people
        assert scene.target == 0 and scene.expected is Outcome.INTERACTED and not person.speaking
        assert abs(person.azimuth_deg) <= AT_THE_TABLET_DEG
        assert AT_THE_TABLET_M[0] <= person.distance_m <= AT_THE_TABLET_M[1]
        obs, _ = env.reset(seed=i, options={"scene": scene})
        assert 0.0 < obs[5] < 0.5, "the sonar reads them within interaction range"
        unseen += bool(obs[0] == obs[2] == -1.0)
    assert unseen > 0, "some (children this close) are below the view: only the sonar says they are there"
