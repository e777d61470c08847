"""Scene files: the library loads, ranges are drawn within bounds, malformed files name line and key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pepper_mj.scene_files import SceneFileError, load_scene_file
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
         "unknown key 'hair'"),
        ('[[scene]]\nname = "a"\n[[scene.people]]\nazimuth_deg = 0\ndistance_m = -2\n', 5, "people[0].distance_m"),
        ('[[scene]]\nname = "a"\n\n[[scene]]\nname = "b"\nexpected = "dance"\n', 6, "expected"),
        ('[[scene]]\nname = "a"\ncolour = 1\n', 3, "unknown key 'colour'"),
        ('[[scene]]\nname = "a"\n[[scene.people]]\nazimuth_deg = [10, 0]\ndistance_m = 1\n', 4, "low <= high"),
        ('[[scene]]\nname = "a"\n[scene.sensors]\nsound_noise_deg = -3\n', 1, "sensors"),
        ('[[scene]]\nname = "a"\nscenario = 9\n', 1, "unknown scenario"),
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
