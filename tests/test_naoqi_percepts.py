"""NAOqi memory values -> 6-D state: documented formats by hand, then 10k+ malformed inputs fuzzed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pepper_mj import pepper
from pepper_mj.naoqi import keys
from pepper_mj.naoqi.percepts import (
    body_angles,
    face_angles,
    face_detected_value,
    malformed_keys,
    people_detected_value,
    sonar_m,
    sonar_value,
    sound_bearing_deg,
    sound_located_value,
    speech_detected,
    speech_detected_value,
    stamp_value,
    state_from_memory,
    timestamp_s,
)
from pepper_mj.observation import SoundHold, observation_space, sonar_state

SPACE = observation_space()


def _sound(azimuth_rad: float, head_yaw_rad: float) -> list:
    head = [0, 0, 0.9, 0, 0, head_yaw_rad]
    return [[1700000000, 0], [azimuth_rad, 0.1, 0.8, 0.5], head, head]


def test_documented_formats_give_the_papers_state() -> None:
    face = [[1700000000, 0], [[[0, math.radians(10), math.radians(-5), 0.1, 0.1], []], []], [], [], 0]
    people = [[1700000000, 0], [[7, 1.2, math.radians(8), math.radians(10)]], [], [], 0]
    obs = state_from_memory(_sound(math.radians(20), math.radians(10)), face, people, 1.2)
    assert math.isclose(obs.fx, -10 / 56) and math.isclose(obs.fy, -5 / 44), "10 deg left, 5 up: (-, -) (Eq. 1)"
    assert math.isclose(obs.bx, -10 / 56) and math.isclose(obs.by, 8 / 44)
    assert math.isclose(obs.theta * 180, 30.0), "head-frame azimuth + head yaw = bearing from the body"
    assert math.isclose(obs.d, 1.2 / 3.0)
    nothing = state_from_memory(None, [], None, None)
    assert tuple(nothing.to_array()) == (-1, -1, -1, -1, -2, 1) and nothing.v == 0.0


def test_the_nearest_face_and_person_are_reported() -> None:
    faces = [[[0, 0.3, 0.0, 0.25, 0.25], []], [[0, -0.05, 0.02, 0.1, 0.1], []], []]  # the first is larger
    people = [0, [[1, 2.5, 0.0, 0.0], [2, 1.1, 0.1, -0.2]], [], [], 0]  # the second is nearer
    obs = state_from_memory(None, [0, faces, [], [], 0], people, None)
    assert math.isclose(obs.fx, -math.degrees(0.3) / 56), "the larger face, though further from the centre"
    assert math.isclose(obs.bx, math.degrees(0.2) / 56) and math.isclose(obs.by, math.degrees(0.1) / 44)
    equal = [[[0, 0.3, 0.0, 0.1, 0.1], []], [[0, -0.05, 0.02, 0.1, 0.1], []], []]  # equal size: the central one
    obs = state_from_memory(None, [0, equal, [], [], 0], None, None)
    assert math.isclose(obs.fx, math.degrees(0.05) / 56)


anything = st.recursive(
    st.none() | st.booleans() | st.integers(-10**12, 10**12) | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=4),
    lambda children: st.lists(children, max_size=6),
    max_leaves=12,
)


@settings(max_examples=2_000, deadline=None, database=None)
@given(anything, anything, anything, anything)
def test_any_malformed_input_gives_a_finite_state_inside_the_space(sound, face, people, sonar) -> None:
    state = state_from_memory(sound, face, people, sonar).to_array()
    assert np.all(np.isfinite(state)) and SPACE.contains(state)


def test_sound_hold_averages_one_call_on_the_circle_and_restarts_after_silence() -> None:
    hold = SoundHold(gap_s=0.6)
    assert hold.body_bearing_deg(0.0) is None
    for t, bearing in ((0.0, 170.0), (0.17, -170.0), (0.34, 180.0)):  # one call, straddling +-180
        hold.add(t, bearing)
    assert abs(pepper.wrap_deg(hold.world_bearing_deg() - 180.0)) < 1e-9
    assert hold.body_bearing_deg(170.0) == pytest.approx(10.0)  # the body turned 170 deg left since
    hold.add(0.51, 90.0)  # still the same call: mean of unit vectors at 170, -170, 180, 90
    x = math.cos(math.radians(170)) * 2 + math.cos(math.pi) + math.cos(math.radians(90))
    y = math.sin(math.radians(170)) + math.sin(math.radians(-170)) + math.sin(math.pi) + math.sin(math.radians(90))
    assert hold.world_bearing_deg() == pytest.approx(math.degrees(math.atan2(y, x)))
    hold.add(2.0, -45.0)  # after 1.5 s of silence: a new sound replaces the old
    assert hold.world_bearing_deg() == pytest.approx(-45.0)
    hold.clear()
    assert hold.world_bearing_deg() is None
    hold.add(3.0, 10.0, voice=True)
    hold.add(3.17, 12.0)  # the same call: still a voice
    assert hold.voice
    hold.add(5.0, 40.0)  # a new sound, a noise
    assert not hold.voice


def test_malformed_values_are_told_apart_from_absent_and_empty_ones() -> None:
    stamp = [1_700_000_000, 250_000]
    assert timestamp_s([stamp, []]) == pytest.approx(1_700_000_000.25)
    assert timestamp_s([[1, 2_000_000], []]) is None
    fine = {
        keys.FACE_DETECTED: [],
        keys.PEOPLE_DETECTED: [stamp, [], [0] * 6, [0] * 6, 0],
        keys.SOUND_LOCATED: None,
        keys.SONAR_FRONT: 1.2,
    }
    assert malformed_keys(fine) == []
    bad = {
        keys.FACE_DETECTED: [stamp, "garbage"],
        keys.PEOPLE_DETECTED: [stamp, [[1, 1.0, float("nan"), 0.1]], [], [], 0],
        keys.SOUND_LOCATED: [stamp, [float("inf"), 0, 0, 0], [0] * 6, [0] * 6],
        keys.SONAR_FRONT: "far",
        keys.SPEECH_DETECTED: 0.5,
    }
    assert sorted(malformed_keys(bad)) == sorted(bad)


ANGLE = st.floats(-60.0, 60.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(
    seconds=st.floats(1.0, 2e9, allow_nan=False),
    face=st.none() | st.tuples(ANGLE, ANGLE),
    body=st.none() | st.tuples(ANGLE, ANGLE),
    azimuth=st.floats(-179.0, 179.0, allow_nan=False),
    head_yaw=st.floats(-119.0, 119.0, allow_nan=False),
    sonar=st.none() | st.floats(0.3, 2.5, allow_nan=False),
    voice=st.booleans(),
)
def test_the_virtual_robots_encoders_round_trip_through_the_bridges_decoders(
    seconds, face, body, azimuth, head_yaw, sonar, voice
) -> None:
    """What the virtual robot writes into ALMemory is read back by the bridge as what was sensed."""
    stamp = stamp_value(seconds)
    assert timestamp_s([stamp]) == pytest.approx(seconds, abs=1.5e-6), "truncated to the microsecond"
    camera = [0.09, 0.0, 1.15, 0.0, 0.1, 0.2]
    face_value = face_detected_value(stamp, face, camera)
    people_value = people_detected_value(stamp, body, camera)
    if face is None:
        assert face_value == [] and face_angles(face_value) is None
    else:
        assert face_angles(face_value) == pytest.approx(face, abs=1e-9)
        assert timestamp_s(face_value) == timestamp_s([stamp])
    assert body_angles(people_value) == (None if body is None else pytest.approx(body, abs=1e-9))
    head = [0.0, 0.0, pepper.HEAD_YAW_AXIS_HEIGHT_M, 0.0, 0.0, math.radians(head_yaw)]
    sound_value = sound_located_value(stamp, azimuth, head)
    assert sound_bearing_deg(sound_value) == pytest.approx(pepper.wrap_deg(azimuth + head_yaw), abs=1e-6)
    decoded = sonar_m(sonar_value(sonar))
    assert sonar_state(decoded) == pytest.approx(sonar_state(None if sonar is None else round(sonar, 2)))
    assert speech_detected(speech_detected_value(voice)) is voice
    state = state_from_memory(sound_value, face_value, people_value, sonar_value(sonar), speech_detected_value(voice))
    assert state.v == float(voice), "a located sound heard with SpeechDetected = 1 is a voice"
    assert malformed_keys({keys.FACE_DETECTED: face_value, keys.PEOPLE_DETECTED: people_value,
                           keys.SOUND_LOCATED: sound_value, keys.SONAR_FRONT: sonar_value(sonar),
                           keys.SPEECH_DETECTED: speech_detected_value(voice)}) == []
