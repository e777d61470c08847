"""Faults rehearsed through ``pepper-mj robot serve --inject``: parsed, refused in one line when wrong,
and applied over qi at their times."""

from __future__ import annotations

import json
import math
import subprocess
import time
from pathlib import Path

import pytest

qi = pytest.importorskip("qi")

from qi_peers import PEPPER_MJ, free_port  # noqa: E402

from pepper_mj.naoqi.virtual import VirtualPepper  # noqa: E402
from pepper_mj.naoqi.virtual.faults import Fault, nan, parse_faults, short  # noqa: E402


def test_a_spec_names_calls_whole_or_by_a_method_one_service_has() -> None:
    robot = VirtualPepper()
    faults = parse_faults("wakeUp=fail:motors off, ALMemory.getListData=hang@10s+5s,getRobotPosition=nan@2", robot)
    assert faults == [Fault("ALMotion.wakeUp", "fail", "motors off"),
                      Fault("ALMemory.getListData", "hang", start_s=10.0, last_s=5.0),
                      Fault("ALMotion.getRobotPosition", "nan", start_s=2.0, last_s=math.inf)]
    assert short([1, 2, 3]) == [1, 2] and nan([[0, "x"], [1.5, 2.0]])[0][0] != nan([[0, "x"]])[0][0]


@pytest.mark.parametrize("spec, message", [
    ("subscribe=fail", "subscribe is a method of ALSoundLocalization"),
    ("wakeUp=explode", "unknown kind 'explode'"),
    ("ALMotion.fly=hang", "the virtual Pepper has no ALMotion.fly"),
    ("teleport=hang", "teleport is no method"),
    ("wakeUp=hang:why", "only fail takes a :MESSAGE"),
    ("wakeUp", "write CALL=KIND"),
])
def test_a_bad_spec_is_one_line_and_nothing_is_served(spec: str, message: str) -> None:
    done = subprocess.run([*PEPPER_MJ, "robot", "serve", "--listen", f"tcp://127.0.0.1:{free_port()}", "--inject",
                           spec], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
    assert "listening" not in done.stdout


def _serve(*inject: str) -> tuple[subprocess.Popen, str]:
    url = f"tcp://127.0.0.1:{free_port()}"
    server = subprocess.Popen([*PEPPER_MJ, "robot", "serve", "--listen", url, "--time-factor", "4",
                               *[arg for spec in inject for arg in ("--inject", spec)]],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert "listening" in server.stdout.readline()
    return server, url


def test_an_injected_failure_refuses_the_start_over_qi(tmp_path: Path) -> None:
    server, url = _serve("wakeUp=fail:the motors are off")
    try:
        done = subprocess.run([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted", "--json",
                               str(tmp_path / "run.json")], capture_output=True, text=True, timeout=120)
    finally:
        server.terminate()
        server.wait(timeout=30)
        server.stdout.close()
    assert done.returncode == 1 and "the motors are off" in done.stderr and done.stderr.count("\n") == 1, done.stderr
    summary = json.loads((tmp_path / "run.json").read_text())
    assert summary["ended"] == "fault" and summary["gave_back"] is True


def test_the_robots_own_error_text_reaches_the_terminal_escaped_commas_and_all(tmp_path: Path) -> None:
    server, url = _serve("wakeUp=fail:motors, \x1b[31mtoo hot")
    try:
        done = subprocess.run([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted"],
                              capture_output=True, text=True, timeout=120)
    finally:
        server.terminate()
        server.wait(timeout=30)
        server.stdout.close()
    assert done.returncode == 1 and done.stderr.count("\n") == 1, done.stderr
    assert "motors, \\x1b[31mtoo hot" in done.stderr and "\x1b" not in done.stderr, done.stderr


def test_an_injected_hang_of_the_memory_reads_is_a_stall_the_run_survives(tmp_path: Path) -> None:
    """Memory reads stall three seconds into serving, for five: the loop records the stall, reconnects
    when the link answers again, and runs on to --max-seconds."""
    server, url = _serve("getListData=hang@3s+5s")
    try:
        began = time.monotonic()
        done = subprocess.run([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted",
                               "--max-seconds", "15", "--json", str(tmp_path / "run.json")], capture_output=True,
                              text=True, timeout=120)
        took = time.monotonic() - began
    finally:
        server.terminate()
        server.wait(timeout=30)
        server.stdout.close()
    summary = json.loads((tmp_path / "run.json").read_text())
    assert done.returncode == 0 and took <= 15 + 3, (done.returncode, took, done.stderr)
    assert any("getListData" in f["fault"] for f in summary["faults"]), summary["faults"]
    assert summary["reconnects"] >= 1 and summary["steps"] > 0 and summary["gave_back"] is True
