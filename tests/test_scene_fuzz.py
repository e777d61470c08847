"""Any scene dict or scene-file text either starts an episode or is one ValueError line (hypothesis).

Values are drawn from what a careless user or a hostile file could write: the
right keys and wrong ones, huge integers, NaN, infinities, strings, lists and
tables where numbers belong.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from pepper_mj.scenes.scene_files import load_scene_file
from pepper_mj.worlds.panorama import PanoramaEnv

SCENE_KEYS = ["name", "expected", "target", "keep_waiting", "scenario", "sensors", "people", "sounds", "obstacles"]
PERSON_KEYS = ["azimuth_deg", "distance_m", "height_m", "build", "facing_deg", "speaking", "waypoints", "speed_mps"]
SENSOR_KEYS = ["sound_noise_deg", "sound_dropout", "front_back_confusion", "speech_s"]
OTHER_KEYS = ["center", "size", "hair", "x"]

scalars = (
    st.booleans()
    | st.integers(-(10**420), 10**420)
    | st.integers(-5, 5)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.floats(-400, 400)
    | st.sampled_from(["interacted", "watching", "returned", "idle", "scene", "", "lobby"])
)
numbers_or_ranges = scalars | st.lists(scalars, min_size=0, max_size=4)


def tables(keys: list[str]) -> st.SearchStrategy:
    return st.dictionaries(st.sampled_from(keys + OTHER_KEYS), numbers_or_ranges | st.lists(numbers_or_ranges,
                                                                                            max_size=3), max_size=6)


good_person = st.fixed_dictionaries(
    {"azimuth_deg": st.floats(-200, 200), "distance_m": st.floats(0.3, 4.0) | st.tuples(
        st.floats(0.3, 2.0), st.floats(2.0, 4.0)).map(list)},
    optional={"height_m": st.floats(0.5, 2.5), "speaking": st.booleans(), "facing_deg": st.floats(-180, 180),
              "build": st.floats(0.5, 2.0) | scalars},
)
scenes = st.fixed_dictionaries(
    {},
    optional={
        "name": st.sampled_from(["a", "b", "c", "lobby"]) | st.text(max_size=6) | scalars,
        "expected": scalars | st.lists(scalars, max_size=2),
        "target": scalars,
        "keep_waiting": scalars,
        "scenario": scalars,
        "sensors": tables(SENSOR_KEYS) | scalars,
        "people": st.lists(good_person | tables(PERSON_KEYS), max_size=5) | scalars,
        "sounds": st.lists(tables(["azimuth_deg", "distance_m", "height_m"]), max_size=3) | scalars,
        "obstacles": st.lists(tables(["center", "size"]), max_size=5) | scalars,
        "crowd": scalars,
    },
)


def check_one_line(err: ValueError) -> None:
    message = str(err)
    assert message and "\n" not in message.strip(), message


@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes, seed=st.integers(0, 2**32 - 1))
def test_a_scene_dict_starts_an_episode_or_is_one_value_error(scene: dict, seed: int) -> None:
    env = PanoramaEnv()
    try:
        obs, _ = env.reset(seed=seed, options={"scene": scene})
    except ValueError as err:
        check_one_line(err)
        event("refused")
        return
    event("started")
    assert env.observation_space.contains(obs)


def toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def scene_file_text(families: list[dict]) -> str:
    parts = []
    for family in families:
        parts.append("[[scene]]")
        parts += [f"{json.dumps(key)} = {toml_value(value)}" for key, value in family.items()]
    return "\n".join(parts) + "\n"


@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(families=st.lists(scenes, min_size=0, max_size=3))
def test_a_scene_file_loads_or_is_one_value_error(families: list[dict]) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.toml"
        path.write_text(scene_file_text(families))
        try:
            loaded = load_scene_file(path)
        except ValueError as err:
            check_one_line(err)
            event("refused")
            return
    event("loaded")
    env = PanoramaEnv()
    for family in loaded:
        env.reset(seed=0, options={"scene": family.sample(np.random.default_rng(0))})
