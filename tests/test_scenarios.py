"""The scenario sampler keeps the paper's rules (Section III.C) over many draws."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pepper_mj import pepper
from pepper_mj.scenes.paper import DEFAULT_SAMPLER, SamplerConfig, sample_scene
from pepper_mj.scenes.people import Person
from pepper_mj.scenes.projection import elevation_deg, panorama_body, panorama_face
from pepper_mj.scenes.scene import SCENARIOS, check_scenario
from pepper_mj.task import Outcome
from pepper_mj.worlds.panorama import PanoramaEnv

DRAWS = 10_000
REF_Y = pepper.VIEW_REFERENCE_Y_DEG


def _bearing_gap(a: float, b: float) -> float:
    return abs(pepper.wrap_deg(a - b))


def _check_person_rules(person: Person) -> None:
    fx, fy = panorama_face(person)
    bx, by = panorama_body(person)
    assert abs(by - REF_Y) <= 22.0, "B_y within mu_y +- 22 (visible when facing the person)"
    assert fy > by, "the face is above the body"
    assert abs(fx - bx) <= 2.0, "face and body within 2 deg in x"
    close = person.sonar_range_m / pepper.SONAR_NORMALISER_M <= 0.5
    lo, hi = DEFAULT_SAMPLER.near_range_m if close else DEFAULT_SAMPLER.far_range_m
    assert lo <= person.sonar_range_m <= hi
    assert DEFAULT_SAMPLER.height_m[0] <= person.height_m <= DEFAULT_SAMPLER.height_m[1]


def _expected_for(person: Person) -> Outcome:
    return Outcome.INTERACTED if person.sonar_range_m <= 1.5 else Outcome.WATCHING


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_generator_invariants_hold_over_10k_draws(scenario: int) -> None:
    rng = np.random.default_rng(scenario)
    near = 0
    for _ in range(DRAWS):
        scene = sample_scene(scenario, rng)
        assert scene.scenario == scenario
        for person in scene.people:
            _check_person_rules(person)
        if scenario == 1:  # a speaking person, out of the initial view
            (person,) = scene.people
            assert person.speaking and scene.sounds == ()
            assert scene.sound_azimuth_deg == person.azimuth_deg, "a present person is aligned with the sound"
            assert abs(person.azimuth_deg) >= DEFAULT_SAMPLER.off_view_deg
            assert scene.expected is _expected_for(person)
        elif scenario == 2:  # a person in front, a sound from elsewhere
            (person,) = scene.people
            (sound,) = scene.sounds
            assert not person.speaking and abs(person.azimuth_deg) <= DEFAULT_SAMPLER.front_bearing_deg
            assert _bearing_gap(sound.azimuth_deg, person.azimuth_deg) >= DEFAULT_SAMPLER.off_view_deg
            assert scene.expected is _expected_for(person)
        elif scenario == 3:  # a sound, nobody
            assert scene.people == () and len(scene.sounds) == 1
            assert -180.0 <= scene.sound_azimuth_deg < 180.0
            assert scene.expected is Outcome.RETURNED
        elif scenario == 4:  # a person in front, silence
            (person,) = scene.people
            assert scene.sound_azimuth_deg is None and abs(person.azimuth_deg) <= DEFAULT_SAMPLER.front_bearing_deg
            assert scene.expected is _expected_for(person)
        else:
            assert scene.people == () and scene.sound_azimuth_deg is None and scene.expected is Outcome.IDLE
        near += scene.expected is Outcome.INTERACTED
    if scenario in (1, 2, 4):
        assert 0.45 < near / DRAWS < 0.55, "near and far people are equally likely"


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_first_state_matches_the_scenario(scenario: int) -> None:
    env = PanoramaEnv()
    for seed in range(500):
        obs, info = env.reset(seed=seed, options={"scenario": scenario})
        fx, fy, bx, by, theta, d = obs
        assert info["scenario"] == scenario
        in_view = bx != -1.0 or fx != -1.0
        assert in_view == (scenario in (2, 4)), "only scenarios 2 and 4 start with somebody in view"
        assert bx != -1.0 if scenario in (2, 4) else True, "a person in front shows at least their body"
        assert (theta == -2.0) == (scenario in (4, 5)), "scenarios 1-3 have a sound"
        if scenario in (3, 5):
            assert d == 1.0, "nobody in front: the sonar reads its maximum"


def test_sonar_range_is_from_the_base_front_to_the_legs() -> None:
    person = Person(azimuth_deg=0.0, distance_m=1.5, height_m=1.7)
    assert person.sonar_range_m == pytest.approx(1.5 - 0.225 - 0.032 * 1.7)


def test_elevation_geometry() -> None:
    assert elevation_deg(pepper.CAMERA_HEIGHT_M + 1.0, 1.0) == pytest.approx(45.0)
    assert elevation_deg(pepper.CAMERA_HEIGHT_M, 2.0) == pytest.approx(0.0)
    person = Person(azimuth_deg=10.0, distance_m=1.0, height_m=1.70)
    face_y = REF_Y + math.degrees(math.atan2(0.93 * 1.70 - 1.15, 1.0))
    assert panorama_face(person) == pytest.approx((10.0, face_y))


@pytest.mark.parametrize("bad", [0, 6, -1, "1", 2.5, True, None])
def test_unknown_scenarios_are_refused(bad: object) -> None:
    with pytest.raises(ValueError, match="unknown scenario"):
        check_scenario(bad)


def test_sampler_config_is_validated() -> None:
    with pytest.raises(ValueError, match="near_probability"):
        SamplerConfig(near_probability=math.nan)
    with pytest.raises(ValueError, match="height_m"):
        SamplerConfig(height_m=(1.9, 1.5))
    with pytest.raises(ValueError, match="near_range_m: must keep d below 0.5"):
        SamplerConfig(near_range_m=(0.5, 1.6))
    with pytest.raises(ValueError, match="far_range_m: must keep d above 0.5"):
        SamplerConfig(far_range_m=(1.4, 2.0))
    with pytest.raises(ValueError, match="fits the view"):  # a half-metre figure at the sonar's foot
        sample_scene(4, np.random.default_rng(0), SamplerConfig(height_m=(0.5, 0.5), near_range_m=(0.3, 0.3),
                                                                near_probability=1.0))
