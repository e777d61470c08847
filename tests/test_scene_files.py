"""Scene files: the library loads, ranges are drawn within bounds, malformed files name line and key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pepper_mj.scenes.scene_files import SceneFileError, load_scene_file
from pepper_mj.task import Outcome

ROOT = Path(__file__).resolve().parent.parent


def test_the_scenario_library_loads() -> None:
    paper = load_scene_file(ROOT / "scenarios/paper.toml")
    assert [f.scenario for f in paper] == [1, 2, 3, 4, 5]
    harder = {f.name: f for f in load_scene_file(ROOT / "scenarios/harder.toml")}
    assert harder["walk-in"].keep_waiting and harder["calling-noisy-20deg"].sound().noise_deg == 20.0
    rng = np.random.default_rng(0)
    for _ in range(200):
        scene = harder["walk-in"].sample(rng)
        (person,) = scene.people
        assert -15 <= person.azimuth_deg <= 15 and 3.2 <= person.distance_m <= 3.8
        assert 0.4 <= person.speed_mps <= 0.7 and person.waypoints == ((0.0, 1.1),)
        assert scene.expected is Outcome.INTERACTED
        child = harder["child-calling"].sample(rng).people[0]
        assert 1.0 <= child.height_m <= 1.2 and child.speaking


@pytest.mark.parametrize(
    "text, line, message",
    [
        ('[[scene]]\nname = "a"\n[[scene.people]]\nazimuth_deg = 0\ndistance_m = 1\nhair = "red"\n', 6,
         "scene[0].people[0].hair: unknown key"),
        ('[[scene]]\nname = "a"\n[[scene.people]]\nazimuth_deg = 0\ndistance_m = -2\n', 5, "people[0].distance_m"),
        ('[[scene]]\nname = "a"\n\n[[scene]]\nname = "b"\nexpected = "dance"\n', 6, "expected"),
        ('[[scene]]\nname = "a"\ncolour = 1\n', 3, "scene[0].colour: unknown key"),
        ('[[scene]]\nname = "a"\n[[scene.people]]\nazimuth_deg = [10, 0]\ndistance_m = 1\n', 4, "low <= high"),
        ('[[scene]]\nname = "a"\n[scene.sensors]\nsound_noise_deg = -3\n', 4, "sensors.sound_noise_deg: must be"),
        ('[[scene]]\nname = "a"\nscenario = 9\n', 3, "scene[0].scenario: unknown scenario"),
        ('[[scene]]\nname = "a"\n[[scene]]\nname = "a"\n', 4, "repeats"),
        ('[[scene]]\nname = "a\n', 2, "line 2"),
    ],
)
def test_malformed_files_name_the_line_and_key(tmp_path: Path, text: str, line: int, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SceneFileError) as caught:
        load_scene_file(path)
    error = str(caught.value)
    assert error.startswith(f"{path}:") and message in error
    assert f"{path}:{line}:" in error or f"line {line}" in error, error


def test_a_scene_dict_takes_the_keys_of_a_scene_file() -> None:
    from pepper_mj.worlds.mujoco import MujocoEnv

    env = MujocoEnv()
    scene = {"name": "quiet caller", "keep_waiting": True, "target": 0, "sensors": {"sound_noise_deg": 0.0},
             "people": [{"azimuth_deg": [60, 60], "distance_m": 1.2, "speaking": True}]}
    obs, info = env.reset(seed=0, options={"scene": scene})
    assert env.sim.scene.sound.noise_deg == 0.0 and env.sim.scene.keep_waiting and env.sim.scene.target == 0
    head = env.data.xpos[env.model.body("Head").id]
    mouth = env.data.site_xpos[env.sim.slots.people[0].mouth_site]
    true_bearing = np.degrees(np.arctan2(mouth[1] - head[1], mouth[0] - head[0]))  # seen from the head
    assert obs[4] * 180 == pytest.approx(true_bearing, abs=1e-3), "no localisation error, as the sensors table says"
    assert info["expected"] == "interacted"


@pytest.mark.parametrize("scene, message", [
    ({"people": [{"azimuth_deg": 0, "distance_m": 1.2}], "target": 1}, r"scene.target: must be a person index 0..0"),
    ({"sounds": [{"azimuth_deg": 40}], "target": 0}, r"scene.target: names person 0, but the scene has no people"),
    ({"people": [{"azimuth_deg": 0, "distance_m": 1.2}], "target": "her"}, r"scene.target: must be a person index"),
    ({"scenario": 2, "target": 0}, r"scene.scenario: .* cannot be combined"),
    ({"sensors": {"sound_noise_deg": [10, 5]}}, r"scene.sensors.sound_noise_deg: must be a range"),
])
def test_bad_targets_in_a_scene_dict_name_the_key(scene: dict, message: str) -> None:
    from pepper_mj.worlds.panorama import PanoramaEnv

    with pytest.raises(ValueError, match=message):
        PanoramaEnv().reset(seed=0, options={"scene": scene})


def test_bad_targets_and_families_are_one_line_errors_with_nothing_run(tmp_path: Path) -> None:
    import subprocess
    import sys

    bad = tmp_path / "bad.toml"
    bad.write_text('[[scene]]\nname = "a"\ntarget = 3\n[[scene.people]]\nazimuth_deg = 0\ndistance_m = 1.2\n')
    empty = tmp_path / "empty.toml"
    empty.write_text('[[scene]]\nname = "a"\ntarget = 0\n[[scene.sounds]]\nazimuth_deg = 40\n')
    out = tmp_path / "out.json"
    for args, text in (
        (["--scenes", str(bad)], "bad.toml:3: scene[0].target: must be a person index 0..0, got 3"),
        (["--scenes", str(empty)], "empty.toml:3: scene[0].target: names person 0, but the scene has no people"),
        (["--scenes", "lobby", "--family", "ballroom"], "unknown family 'ballroom'"),
        (["--scenes", "lobbby"], "unknown scene file 'lobbby'"),
    ):
        done = subprocess.run([sys.executable, "-m", "pepper_mj", "evaluate", "--policy", "builtin:scripted",
                               "--json", str(out), *args], capture_output=True, text=True, timeout=120)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and text in done.stderr, done.stderr
        assert not out.exists()


def test_numpy_numbers_are_numbers_and_odd_values_are_errors() -> None:
    from pepper_mj.scenes.dicts import scene_from_dict

    scene = scene_from_dict({"people": [{"azimuth_deg": np.float32(10.0), "distance_m": np.int64(2)}],
                             "obstacles": [{"center": np.array([1.0, 0.0, 0.5]), "size": [0.1, 0.1, 0.1]}]})
    assert scene.people[0].azimuth_deg == 10.0 and scene.obstacles[0].center == (1.0, 0.0, 0.5)
    for bad, message in (({"expected": []}, "scene.expected: must be one of"),
                         ({"people": [{"azimuth_deg": np.bool_(True), "distance_m": 1}]},
                          r"scene.people\[0\].azimuth_deg: must be a number")):
        with pytest.raises(ValueError, match=message):
            scene_from_dict(bad)


@pytest.mark.parametrize("text, line, message", [
    ('[[scene]]\nname = "a"\n[[scene.people]]\nazimuth_deg = 0\ndistance_m = [0.1, 3.0]\n', 5,
     "distance_m: must be within [0.3, 20], got 0.1"),  # a random draw would pass most of the time
    ('[[scene]]\nname = "a"\n' + '[[scene.sounds]]\nazimuth_deg = 0\n' * 3, 3, "at most 2 sounds"),
])
def test_ranges_are_checked_by_their_bounds_and_scene_sizes_at_load(tmp_path: Path, text: str, line: int,
                                                                     message: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(text)
    import re

    with pytest.raises(SceneFileError, match=rf"s.toml:{line}: .*{re.escape(message)}"):
        load_scene_file(path)
