"""A hall's traffic measured with PedPy: walking speeds, who stood, time near the station and closest
approach against hand-made tracks whose figures are known, and the command that writes them."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jupedsim")
pytest.importorskip("pedpy")

from pepper_mj.hall.traffic import FRAME_S, _people  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _track(person: int, points: list[tuple[float, float]], first_frame: int = 0) -> np.ndarray:
    return np.array([(person, first_frame + i, x, y) for i, (x, y) in enumerate(points)], dtype=float)


def _line(start: tuple[float, float], end: tuple[float, float], speed: float) -> list[tuple[float, float]]:
    n = round(math.dist(start, end) / speed / FRAME_S)
    return [(start[0] + (end[0] - start[0]) * i / n, start[1] + (end[1] - start[1]) * i / n) for i in range(n + 1)]


def test_speeds_standing_time_near_and_closest_approach_match_the_tracks() -> None:
    # person 1 walks along y = 1 at 1 m/s from x = -5 to 5, stands there 3 s; person 2 along y = 4 at 1.5 m/s
    one = _line((-5.0, 1.0), (5.0, 1.0), 1.0) + [(5.0, 1.0)] * 30
    two = _line((-6.0, 4.0), (6.0, 4.0), 1.5)
    people = _people(np.vstack([_track(1, one), _track(2, two)]))
    assert people["speed"] == pytest.approx([1.0, 1.5], abs=1e-6)  # their speed while they walk
    assert people["stood"].tolist() == [True, False]
    assert people["closest"] == pytest.approx([1.0, 4.0], abs=1e-9)
    # within 1.5 m of the station: |x| <= sqrt(1.5² - 1²) = 1.118 m, 2.24 s at 1 m/s, counted a frame at a time
    assert people["near_1"] == pytest.approx([2.3, 0.0], abs=FRAME_S)
    # within 3.5 m: |x| <= sqrt(3.5² - 1) = 3.354 m, 6.7 s; person 2 never (4 m off)
    assert people["near_2"] == pytest.approx([6.8, 0.0], abs=FRAME_S)


def test_a_stand_of_under_two_seconds_is_not_standing() -> None:
    brief = _line((-3.0, 2.0), (0.0, 2.0), 1.0) + [(0.0, 2.0)] * 15 + _line((0.0, 2.0), (3.0, 2.0), 1.0)[1:]
    people = _people(_track(1, brief))
    assert people["stood"].tolist() == [False]  # 1.5 s still, less PedPy's 1 s window


def test_the_command_writes_each_sources_figures_and_a_plot(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "traffic", "--hall", "corridor", "--hours", "0.1",
                           "--seed", "2", "--out", str(out), "--no-progress"], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads((out / "traffic.json").read_text())
    assert result["hall"] == "lab corridor" and result["hours"] == 0.1 and result["beside"] == []
    assert result["sources"]["recorded"] == {"people": 0}
    simulated, passers_by = result["sources"]["simulated"], result["sources"]["passers_by"]
    assert 0 < passers_by["people"] <= simulated["people"]
    assert simulated["people"] >= 5 and 0.85 <= simulated["speed_mps"]["p50"] <= 2.15
    assert simulated["arrivals_per_hour"] == pytest.approx(simulated["people"] / 0.1)
    assert (out / "traffic.png").stat().st_size > 10_000
    assert "lab corridor, 0.1 h: simulated" in done.stdout


def test_a_bad_hall_is_one_line_and_nothing_is_written(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "pepper_mj", "traffic", "--hall", "corridor", "--beside",
                           str(tmp_path / "none.toml"), "--out", str(tmp_path / "out")], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "none.toml" in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()
