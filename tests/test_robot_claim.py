"""One run holds a robot at a time: a second ``robot run`` is refused in one line (or takes over
knowingly), a run taken over ends touching nothing, and whoever ends last gives back the state the
first run found, even after a run was killed. Real processes, the virtual Pepper over qi on loopback."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import pytest

qi = pytest.importorskip("qi")

from qi_peers import PEPPER_MJ, end_of, virtual_pepper, wait_for  # noqa: E402

HELD_KEY = "PepperMJ/HeldBy"
"""The claim's ALMemory key (docs/deployment.md): a contract other tools on the robot may read."""


def _run(url: str, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted", "--json",
                             str(out), *extra], text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _connected(proc: subprocess.Popen) -> None:
    line = proc.stdout.readline()
    assert "connected" in line, line + proc.stderr.read()


def test_a_second_run_on_a_held_robot_is_refused_in_one_line_and_changes_nothing(tmp_path: Path) -> None:
    with virtual_pepper() as (robot, url):
        first = _run(url, tmp_path / "first.json", "--max-seconds", "20")
        _connected(first)
        assert wait_for(lambda: len(robot.motion_log) >= 3, 30.0)
        second = _run(url, tmp_path / "second.json", "--max-seconds", "20")
        stderr = end_of(second, timeout=40)
        assert second.returncode == 1, stderr
        assert stderr.count("\n") == 1 and "held by another pepper-mj run" in stderr and "--take-over" in stderr
        time.sleep(1.5)
        assert first.poll() is None, "the first run goes on"
        assert robot.subscribers["ALSoundLocalization"], "the refused run unsubscribed nothing"
        first.send_signal(signal.SIGINT)
        first_err = end_of(first)
        assert robot.life_state == "solitary" and robot.awareness, "the first run gave the robot back"
        assert robot.memory[HELD_KEY] == "", "and its claim"
    assert json.loads((tmp_path / "first.json").read_text())["gave_back"] is True, first_err
    refused = json.loads((tmp_path / "second.json").read_text())
    assert refused["steps"] == 0 and "held by another" in refused["faults"][0]["fault"]


def test_a_run_that_takes_over_ends_the_holder_and_gives_back_what_the_first_found(tmp_path: Path) -> None:
    with virtual_pepper() as (robot, url):
        robot.life_state = "interactive"  # what the robot was doing before anyone came
        first = _run(url, tmp_path / "first.json")
        _connected(first)
        assert wait_for(lambda: robot.life_state == "disabled", 30.0)
        second = _run(url, tmp_path / "second.json", "--take-over", "--max-seconds", "12")
        _connected(second)
        first_err = end_of(first, timeout=20)
        assert first.returncode == 4, first_err  # taken over
        assert robot.life_state == "disabled" and not robot.awareness, "the holder ends touching nothing"
        assert robot.subscribers["ALSoundLocalization"], "the taker still hears"
        second_err = end_of(second)
        assert second.returncode == 0, second_err
        assert robot.life_state == "interactive" and robot.awareness, "the state the first run found is back"
    first_summary = json.loads((tmp_path / "first.json").read_text())
    assert first_summary["ended"] == "taken_over" and first_summary["gave_back"] is False
    assert json.loads((tmp_path / "second.json").read_text())["gave_back"] is True


@pytest.mark.slow  # it waits out the dead claim (12 s) between two runs
def test_after_a_killed_run_the_next_gives_back_the_state_the_killed_one_found(tmp_path: Path) -> None:
    with virtual_pepper() as (robot, url):
        first = _run(url, tmp_path / "first.json")
        _connected(first)
        assert wait_for(lambda: robot.life_state == "disabled", 30.0)
        first.kill()  # nothing given back: Life stays disabled, the claim stays
        first.communicate(timeout=30)
        assert robot.life_state == "disabled" and robot.memory[HELD_KEY]
        second = _run(url, tmp_path / "second.json", "--max-seconds", "25")  # waits out the dead claim
        _connected(second)
        second_err = end_of(second)
        assert second.returncode == 0, second_err
        assert robot.life_state == "solitary" and robot.awareness, "not the 'disabled' it found"
    assert "no run holds" in second_err


def test_the_claims_key_is_the_documented_one() -> None:
    from pepper_mj.naoqi.claim import HELD_KEY as OWNED

    assert OWNED == HELD_KEY and f"`{HELD_KEY}`" in (Path(__file__).parents[1] / "docs" / "deployment.md").read_text()
