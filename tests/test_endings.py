"""``robot run`` gives the robot back however it ends: a signal (SIGINT, SIGTERM, a closing terminal's
SIGHUP) at any moment, give-back calls that hang, Ctrl-C at the password prompt; and it writes its
summary. Real processes, the virtual Pepper over qi on loopback, a real pseudo-terminal."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import termios
import time
from pathlib import Path

import pytest

qi = pytest.importorskip("qi")

from qi_peers import PEPPER_MJ, virtual_pepper, wait_for  # noqa: E402
from terminals import hang_up, on_a_terminal, read_until  # noqa: E402

from pepper_mj.naoqi import keys  # noqa: E402
from pepper_mj.naoqi.qi_session import close_session, new_session  # noqa: E402

SIGNAL_S = 2.0
"""How long after a signal the run may take to end (docs/deployment.md)."""


def robot_run(url: str, out: Path, *extra: str, **popen) -> subprocess.Popen:
    return subprocess.Popen([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted", "--json",
                             str(out), *extra], text=True, **{"stdout": subprocess.PIPE, "stderr": subprocess.PIPE,
                                                               **popen})


def life_over_qi(url: str) -> str:
    """``ALAutonomousLife.getState()`` asked over qi, as anyone would after the run."""
    session = new_session(None)
    session.connect(url)
    try:
        return session.service("ALAutonomousLife").getState()
    finally:
        close_session(session)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_every_ending_signal_gives_the_robot_back_and_writes_the_summary(sig: signal.Signals, tmp_path: Path) -> None:
    out = tmp_path / "run.json"
    with virtual_pepper() as (robot, url):
        before = life_over_qi(url)
        proc = robot_run(url, out)
        assert "connected" in proc.stdout.readline()
        assert wait_for(lambda: len(robot.motion_log) >= 3, 60.0), "the loop is commanding the robot"
        sent = time.monotonic()
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=30)
        took = time.monotonic() - sent
        assert took <= SIGNAL_S, took
        assert proc.returncode == 128 + sig, stderr
        assert life_over_qi(url) == before == "solitary" and robot.awareness
        assert all(not who for who in robot.subscribers.values()), robot.subscribers
        assert any(name == "ALMotion.stopMove" and when > sent for when, name in robot.call_log)
    summary = json.loads(out.read_text())
    assert (summary["ended"], summary["signal"], summary["gave_back"]) == ("signal", sig.name, True)


def test_give_back_calls_that_hang_hold_back_none_of_the_others_and_are_reported(tmp_path: Path) -> None:
    """stopMove and BasicAwareness hang at the end: Life is still given back (it is sent beside them, not
    after them), and the summary and the exit status say what could not be."""
    out = tmp_path / "run.json"
    with virtual_pepper() as (robot, url):
        proc = robot_run(url, out, "--max-seconds", "8")
        assert "connected" in proc.stdout.readline()
        assert wait_for(lambda: len(robot.motion_log) >= 3, 60.0)
        robot.hangs.update({"ALMotion.stopMove", "ALBasicAwareness.setEnabled"})
        _, stderr = proc.communicate(timeout=60)
        life = life_over_qi(url)
        robot.hangs.clear()
    assert life == "solitary", "Life given back though two other give-back calls hung"
    assert proc.returncode == 1, stderr
    assert "could not give the robot back" in stderr and "Traceback" not in stderr
    summary = json.loads(out.read_text())
    assert summary["ended"] == "max_seconds" and summary["gave_back"] is False
    failed = [f["fault"] for f in summary["faults"] if f["fault"].startswith("give back")]
    assert any("ALMotion.stopMove" in f for f in failed) and any("ALBasicAwareness.setEnabled" in f for f in failed)
    assert not any("setState" in f or "unsubscribe" in f for f in failed), failed


def test_a_signal_in_the_first_second_still_writes_the_summary(tmp_path: Path) -> None:
    out = tmp_path / "run.json"
    with virtual_pepper() as (_, url):
        proc = robot_run(url, out, "--policy", "builtin:default")  # a network to load: torch, the weights
        time.sleep(0.3)  # the program is still loading
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=30)
        took = time.monotonic() - sent
    assert proc.returncode == 128 + signal.SIGINT and took <= SIGNAL_S, (proc.returncode, took, stderr)
    assert "Traceback" not in stderr
    summary = json.loads(out.read_text())
    assert summary["ended"] == "signal" and summary["signal"] == "SIGINT" and summary["steps"] == 0


MAX_SECONDS_AT_PROMPT = 8.0
"""Long enough for the prompt to come up on a loaded machine (the bound covers the whole start)."""


@pytest.mark.parametrize("ending", ["SIGINT", "SIGTERM", "max_seconds"])
def test_the_password_prompt_gives_way_to_ctrl_c_a_signal_or_max_seconds(ending: str, tmp_path: Path) -> None:
    out = tmp_path / "run.json"
    env = {k: v for k, v in os.environ.items() if k != "PEPPER_PASSWORD"}
    limit = MAX_SECONDS_AT_PROMPT if ending == "max_seconds" else 60.0
    proc, master = on_a_terminal([*PEPPER_MJ, "robot", "run", "--url", "tcps://127.0.0.1:9503", "--json", str(out),
                                   "--policy", "builtin:scripted", "--max-seconds", f"{limit:g}"], env)
    try:
        shown = read_until(master, b"password for")
        assert b"password for nao on the robot:" in shown, f"the prompt is up: {shown!r}"
        echo_off = not termios.tcgetattr(master)[3] & termios.ECHO
        sent = time.monotonic()
        if ending == "SIGINT":
            os.write(master, b"\x03")  # Ctrl-C typed at the prompt: the terminal sends SIGINT
        elif ending == "SIGTERM":
            proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=30)
        took = time.monotonic() - sent
        echo_back = bool(termios.tcgetattr(master)[3] & termios.ECHO)
    finally:
        hang_up(proc, master)
    assert echo_off and echo_back, "no echo while asking; the terminal as it was after"
    if ending == "max_seconds":
        assert took <= limit + SIGNAL_S and proc.returncode == 1, (took, stderr)
        assert "not started within --max-seconds" in stderr
    else:
        assert took <= SIGNAL_S and proc.returncode == 128 + signal.Signals[ending], (took, stderr)
    assert "Traceback" not in stderr and json.loads(out.read_text())["steps"] == 0


@pytest.mark.parametrize("where", ["environment", "prompt"])
def test_an_empty_password_is_refused_from_the_environment_and_the_prompt_alike(where: str, tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "PEPPER_PASSWORD"}
    args = [*PEPPER_MJ, "robot", "run", "--url", "tcps://127.0.0.1:9503", "--max-seconds", "30"]
    if where == "environment":
        done = subprocess.run(args, capture_output=True, text=True, env={**env, "PEPPER_PASSWORD": ""}, timeout=60)
        returncode, stderr = done.returncode, done.stderr
    else:
        proc, master = on_a_terminal(args, env)
        try:
            read_until(master, b"password for")
            os.write(master, b"\n")
            _, stderr = proc.communicate(timeout=30)
            returncode = proc.returncode
        finally:
            hang_up(proc, master)
    assert returncode == 1 and "the password is empty" in stderr and stderr.count("\n") == 1, stderr


@pytest.mark.parametrize("value", ["inf", "1e300", "nan", "-1", "0"])
def test_max_seconds_out_of_range_is_one_error_line(value: str) -> None:
    done = subprocess.run([*PEPPER_MJ, "robot", "run", "--url", "tcp://127.0.0.1:9559", "--max-seconds", value],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert [line for line in done.stderr.splitlines() if "error" in line] == [
        "pepper-mj robot run: error: argument --max-seconds: expected seconds above 0 and at most 1e+08 (leave the "
        f"flag out for no end), got '{value}'"]


def test_every_extractor_is_unsubscribed_when_the_start_fails_half_way(tmp_path: Path) -> None:
    """wakeUp refused (``robot serve --inject wakeUp=fail``): the run ends as a fault, everything it
    had changed on the robot is given back."""
    out = tmp_path / "run.json"
    with virtual_pepper() as (robot, url):
        robot.failures["ALMotion.wakeUp"] = "motors are off"
        done = robot_run(url, out)
        _, stderr = done.communicate(timeout=60)
        assert done.returncode == 1 and "motors are off" in stderr, stderr
        assert robot.life_state == "solitary" and robot.awareness
        assert all(not robot.subscribers[name] for name in keys.EXTRACTORS)
    assert json.loads(out.read_text())["gave_back"] is True
