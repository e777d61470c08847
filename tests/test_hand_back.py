"""Hand the robot back, third round: a terminal that closes at the prompt or under a run, a second signal
while the summary is written, --json that cannot be written, nohup. Real processes, the virtual Pepper
over qi on loopback, a real pseudo-terminal."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

qi = pytest.importorskip("qi")

from qi_peers import PEPPER_MJ, end_of, free_port, virtual_pepper, wait_for  # noqa: E402
from terminals import on_a_terminal, read_until  # noqa: E402

NO_PASSWORD = {k: v for k, v in os.environ.items() if k != "PEPPER_PASSWORD"}


def test_a_terminal_closed_at_the_password_prompt_ends_the_run_as_its_hangup(tmp_path: Path) -> None:
    out = tmp_path / "run.json"
    proc, master = on_a_terminal([*PEPPER_MJ, "robot", "run", "--url", "tcps://127.0.0.1:9503", "--json", str(out),
                                  "--policy", "builtin:scripted"], NO_PASSWORD)
    assert b"password for" in read_until(master, b"password for")
    os.close(master)  # the terminal goes away: the kernel hangs it up
    stderr = end_of(proc)
    assert proc.returncode == 128 + signal.SIGHUP, stderr
    assert "termios" not in stderr and "Traceback" not in stderr, stderr
    summary = json.loads(out.read_text())
    assert (summary["ended"], summary["signal"], summary["steps"]) == ("signal", "SIGHUP", 0)


def test_a_terminal_that_closes_under_a_run_ends_it_as_its_hangup_with_the_summary(tmp_path: Path) -> None:
    out = tmp_path / "run.json"
    with virtual_pepper() as (robot, url):
        proc, master = on_a_terminal([*PEPPER_MJ, "robot", "run", "--url", url, "--json", str(out), "--policy",
                                      "builtin:scripted"], dict(os.environ), output=True)
        assert b"connected" in read_until(master, b"connected")
        assert wait_for(lambda: len(robot.motion_log) >= 3, 60.0)
        os.close(master)
        stderr = end_of(proc)
        assert robot.life_state == "solitary" and robot.awareness, "the robot is given back"
    assert proc.returncode == 128 + signal.SIGHUP and "Input/output error" not in stderr, stderr
    summary = json.loads(out.read_text())
    assert (summary["ended"], summary["signal"], summary["gave_back"]) == ("signal", "SIGHUP", True)


def _serve_hall(out: Path, **popen) -> tuple[subprocess.Popen, str]:
    port = free_port()
    args = [*PEPPER_MJ, "robot", "serve", "--listen", f"tcp://127.0.0.1:{port}", "--hall", "shop",
            "--time-factor", "10", "--json", str(out)]
    return subprocess.Popen(args, text=True, stderr=subprocess.PIPE, **popen), f"tcp://127.0.0.1:{port}"


def test_a_hall_server_whose_terminal_closes_writes_its_records(tmp_path: Path) -> None:
    out = tmp_path / "served.json"
    port = free_port()
    proc, master = on_a_terminal([*PEPPER_MJ, "robot", "serve", "--listen", f"tcp://127.0.0.1:{port}", "--hall", "shop",
                                  "--time-factor", "10", "--json", str(out)], dict(os.environ), output=True)
    assert b"listening" in read_until(master, b"listening")
    time.sleep(2.0)  # twenty robot seconds of the shop
    os.close(master)
    stderr = end_of(proc)
    assert proc.returncode == 128 + signal.SIGHUP, stderr
    served = json.loads(out.read_text())
    assert served["hall"] == "shop entrance" and served["seconds"] > 10 and "summary" in served


def test_a_second_signal_while_the_server_shuts_down_does_not_lose_its_records(tmp_path: Path) -> None:
    out = tmp_path / "served.json"
    proc, _ = _serve_hall(out, stdout=subprocess.PIPE)
    assert "listening" in proc.stdout.readline()
    time.sleep(1.5)
    proc.send_signal(signal.SIGTERM)
    time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)  # as `timeout` does to a process group, or an impatient user
    stderr = end_of(proc)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert json.loads(out.read_text())["hall"] == "shop entrance"


@pytest.mark.parametrize("path", ["/proc/x/y", "/dev/full"])
@pytest.mark.parametrize("command", ["run", "serve"])
def test_a_json_that_cannot_be_written_is_refused_before_anything_runs(command: str, path: str) -> None:
    args = ["--url", "tcp://127.0.0.1:9"] if command == "run" else ["--listen", f"tcp://127.0.0.1:{free_port()}"]
    started = time.monotonic()
    done = subprocess.run([*PEPPER_MJ, "robot", command, *args, "--json", path], capture_output=True, text=True,
                          timeout=60)
    took = time.monotonic() - started
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and f"--json {path}" in done.stderr, done.stderr
    assert "listening" not in done.stdout and "connected" not in done.stdout and took < 20


def test_nohup_keeps_a_run_going_through_a_hangup_and_a_signal_still_ends_it(tmp_path: Path) -> None:
    out = tmp_path / "run.json"

    def as_nohup() -> None:
        signal.signal(signal.SIGHUP, signal.SIG_IGN)

    with virtual_pepper() as (robot, url):
        proc = subprocess.Popen([*PEPPER_MJ, "robot", "run", "--url", url, "--json", str(out), "--policy",
                                 "builtin:scripted"], text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                preexec_fn=as_nohup)
        assert "connected" in proc.stdout.readline()
        proc.send_signal(signal.SIGHUP)
        time.sleep(1.5)
        assert proc.poll() is None, "nohup's ignored hangup does not end the run"
        proc.send_signal(signal.SIGTERM)
        stderr = end_of(proc)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert json.loads(out.read_text())["signal"] == "SIGTERM"


def test_the_server_and_the_run_end_alike_on_a_signal(tmp_path: Path) -> None:
    out = tmp_path / "served.json"
    port = free_port()
    proc = subprocess.Popen([*PEPPER_MJ, "robot", "serve", "--listen", f"tcp://127.0.0.1:{port}", "--json", str(out)],
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert "listening" in proc.stdout.readline()
    proc.send_signal(signal.SIGHUP)
    stderr = end_of(proc)
    assert proc.returncode == 128 + signal.SIGHUP, stderr  # as robot run's: 128 + N after signal N
    assert "episodes" in json.loads(out.read_text())


def test_one_nan_head_angle_is_not_kept_to_steer_the_steps_after_it() -> None:
    """``--inject getAngles=nan`` for a moment: the head steps after the fault move the head again at once
    (a NaN kept as the head's angle made every later target NaN until the next RESET)."""
    import math

    from pepper_mj.actions import Action
    from pepper_mj.naoqi.qi_robot import QiRobot
    from pepper_mj.naoqi.virtual.faults import nan

    with virtual_pepper() as (robot, url):
        client = QiRobot(url)
        with client:
            robot.tampered["ALMotion.getAngles"] = nan
            client.execute(Action.RESET)  # reads the head's angles after the posture: one NaN
            del robot.tampered["ALMotion.getAngles"]
            client.execute(Action.HEAD_LEFT)
            yaw_target = float(robot.sim.joint_targets()[1])
    assert math.isfinite(yaw_target) and yaw_target == pytest.approx(math.radians(1.0), abs=1e-6)


def test_an_injected_hang_stalls_only_its_own_call() -> None:
    """stopMove hung: setAngles on the same service is still answered; three calls hung at once: every other
    call still is (a hang held a thread of the service, and three held all of libqi's); a hung call is
    answered once its hang is lifted."""
    from pepper_mj.naoqi.qi_session import close_session, new_session

    with virtual_pepper() as (robot, url):
        session = new_session(None)
        session.connect(url)
        try:
            motion, memory = session.service("ALMotion"), session.service("ALMemory")
            robot.hangs.update({"ALMotion.stopMove", "ALMotion.moveTo", "ALRobotPosture.goToPosture"})
            hung = [motion.stopMove(_async=True), motion.moveTo(0.0, 0.0, 0.1, _async=True)]
            time.sleep(0.5)
            started = time.monotonic()
            motion.wakeUp()
            motion.setAngles(["HeadYaw"], [0.1], 0.2)
            assert memory.getData("Device/SubDeviceList/Platform/Front/Sonar/Sensor/Value") is not None
            assert motion.getAngles("Head", False) == pytest.approx([0.1, 0.0])
            assert time.monotonic() - started < 2.0, "the other calls are answered at once"
            assert not any(future.isFinished() for future in hung)
            robot.hangs.clear()
            assert wait_for(lambda: all(future.isFinished() for future in hung), 10.0), "answered once lifted"
        finally:
            close_session(session)
