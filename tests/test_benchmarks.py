"""Every benchmark runs (its ``--smoke`` mode: each measurement at a size of seconds), so a change to
what it measures cannot break it unnoticed; the figures themselves come from full runs
(docs/benchmarks.md)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
SCRIPTS = sorted(p for p in BENCHMARKS.glob("*.py") if p.name != "common.py")
NEEDS = {"robot_latency.py": "qi", "endurance.py": "qi", "sweep_speed.py": "ray", "train_speed.py": "stable_baselines3",
         "hearing_speed.py": "pyroomacoustics", "hall_speed.py": "jupedsim", "site_tuning.py": "jupedsim",
         "load.py": "qi", "hall_memory.py": "jupedsim"}
PRINTS = {"panorama_speed.py": "ratio panorama/CartPole", "mujoco_speed.py": "ratio MuJoCo/panorama",
          "train_speed.py": "ratio ours/SB3", "robot_latency.py": "ratio loop/bare",
          "sweep_speed.py": "ratio ray/local", "endurance.py": "ratio last/first window",
          "hearing_speed.py": "ratio acoustic/model", "hall_speed.py": "ratio service/pedestrians",
          "site_tuning.py": "ratio site/plain", "load.py": "ratio last/first window",
          "hall_memory.py": "ratio long/short"}


def test_every_benchmark_is_covered() -> None:
    assert {p.name for p in SCRIPTS} == set(PRINTS)


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_a_benchmark_runs_in_its_smoke_mode_and_prints_its_ratio_against_the_peer(script: Path) -> None:
    if script.name in NEEDS:
        pytest.importorskip(NEEDS[script.name])
    done = subprocess.run([sys.executable, script.name, "--smoke"], capture_output=True, text=True, cwd=BENCHMARKS,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.startswith("machine: ") and PRINTS[script.name] in done.stdout, done.stdout
