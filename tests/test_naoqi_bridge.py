"""The NAOqi bridge against the virtual Pepper, over a real qi session on loopback.

The virtual robot runs in this process (so tests can inject faults into it) or
as the ``pepper-mj robot serve`` command; clients are real qi sessions: a
client written from NAOqi's documentation, QiRobot, and ``pepper-mj robot run``.
"""

from __future__ import annotations

import json
import math
import shutil
import signal
import socket
import ssl
import struct
import subprocess
import threading
import time
from contextlib import contextmanager

import pytest

qi = pytest.importorskip("qi")

from qi_peers import (  # noqa: E402
    ACOUSTIC_ARGS,
    ACOUSTIC_WORLD,
    PEPPER_MJ,
    CountingQiRobot,
    commands_between,
    free_port,
    loop_in_thread,
    loop_log,
    virtual_pepper,
    wait_for,
)

from pepper_mj import pepper  # noqa: E402
from pepper_mj.naoqi import keys  # noqa: E402
from pepper_mj.naoqi.qi_robot import QiRobot, QiRobotConfig  # noqa: E402
from pepper_mj.naoqi.qi_session import close_session  # noqa: E402
from pepper_mj.naoqi.virtual import VirtualPepper  # noqa: E402
from pepper_mj.service.robot import Disconnected, RobotError  # noqa: E402
from pepper_mj.worlds import WorldSpec  # noqa: E402


# -- a client written from NAOqi's documentation alone --------------------------------------------
def test_a_client_written_from_the_naoqi_docs_works_unchanged():
    with virtual_pepper() as (robot, url):
        session = qi.Session()
        session.connect(url)
        motion, memory = session.service("ALMotion"), session.service("ALMemory")
        session.service("ALSonar").subscribe("doc_client")
        session.service("ALSoundLocalization").subscribe("doc_client")
        motion.wakeUp()

        # commands past the ranges are clamped; the servos settle at the clamped targets
        motion.setAngles("HeadYaw", 3.0, 0.5)  # past the 2.0857 rad limit
        assert motion.getAngles("HeadYaw", False) == pytest.approx([pepper.HEAD_YAW_LIMIT_RAD])
        assert wait_for(lambda: abs(motion.getAngles("HeadYaw", True)[0] - pepper.HEAD_YAW_LIMIT_RAD) < 0.01)
        motion.setAngles(["HeadYaw", "HeadPitch"], [0.0, -1.5], 0.5)  # past -0.7069 rad (up)
        assert motion.getAngles(["HeadYaw", "HeadPitch"], False) == pytest.approx([0.0, pepper.HEAD_PITCH_MIN_RAD])
        assert wait_for(lambda: abs(motion.getAngles("HeadPitch", True)[0] - pepper.HEAD_PITCH_MIN_RAD) < 0.01)
        assert motion.getLimits("HeadYaw")[0][:2] == pytest.approx([-2.08567, 2.08567])

        sonar = memory.getData(keys.SONAR_FRONT)
        assert isinstance(sonar, float) and 0.0 <= sonar <= 5.0

        # standing up starts the staged scenes; paper scenario 1 comes first: someone calls from outside the view
        session.service("ALRobotPosture").goToPosture("StandInit", 0.5)
        assert wait_for(lambda: memory.getData(keys.SOUND_LOCATED) is not None, 5.0)
        (sec, usec), (azimuth, elevation, confidence, energy), torso, robot_frame = memory.getData(keys.SOUND_LOCATED)
        assert sec > 1e9 and 0 <= usec < 1e6 and -math.pi <= azimuth <= math.pi and len(torso) == len(robot_frame) == 6

        motion.setAngles(["HeadYaw", "HeadPitch"], [0.0, 0.0], 0.5)
        before = motion.getRobotPosition(True)[2]
        motion.moveTo(0.0, 0.0, 0.5)  # blocking, as NAOqi's
        assert motion.getRobotPosition(True)[2] - before == pytest.approx(0.5, abs=0.01)

        session.service("ALTextToSpeech").say("hello from the docs")
        assert "hello from the docs" in memory.getData(keys.SAID)
        close_session(session)


def test_memory_subscribers_get_events_as_on_naoqi_29():
    with virtual_pepper() as (robot, url):
        session = qi.Session()
        session.connect(url)
        memory = session.service("ALMemory")
        got = []
        subscriber = memory.subscriber("MyApp/Event")
        link = subscriber.signal.connect(got.append)
        memory.insertData("MyApp/Event", [1, "two"])
        assert wait_for(lambda: got == [[1, "two"]], 5.0)
        assert memory.getData("MyApp/Event") == [1, "two"]
        subscriber.signal.disconnect(link)
        close_session(session)


# -- the control loop over qi -------------------------------------------------------------------
@pytest.mark.parametrize("world", [WorldSpec("mujoco"), ACOUSTIC_WORLD], ids=["model-hearing", "acoustic-hearing"])
def test_one_run_through_the_five_scenarios_over_qi(world):
    """The fast end-to-end check: QiRobot + loop + builtin:default against the virtual Pepper (either hearing)."""
    with virtual_pepper(time_factor=5.0, episodes=5, seed=6, world=world) as (robot, url):  # 3 of 5 call
        with loop_in_thread(QiRobot(url), rate_hz=25.0) as (summary, stop, _):
            assert wait_for(lambda: robot.finished, 120.0), robot.memory[keys.EPISODES]
            stop.set()
        records = robot.memory[keys.EPISODES]
        assert [r["scene"] for r in records] == ["1", "2", "3", "4", "5"]
        assert sum(r["success"] for r in records) >= 4, records
        assert set(summary) >= {"steps", "interactions", "actions", "latency_ms", "faults"}
        assert summary["interactions"] >= 1 and len(robot.memory[keys.SAID]) == summary["interactions"]
        assert summary["latency_ms"]["p50"] <= summary["latency_ms"]["p99"]
        assert not [f for f in summary["faults"] if "malformed" in f["fault"]], summary["faults"]
        # on exit the robot got its Autonomous Life and BasicAwareness back
        assert robot.life_state == "solitary" and robot.awareness


# -- safety ----------------------------------------------------------------------------------------
def loop_holds_after(inject, fault_text: str, reads: int = 15) -> dict:
    """Run the loop against a virtual Pepper, ``inject(robot)`` a fault once scenes are judged, and
    check that no motion command reaches the robot from the moment the loop logs ``fault_text``
    until it has read the robot ``reads`` more times (it goes on reading while it holds)."""
    with virtual_pepper(time_factor=2.0) as (robot, url), loop_log() as logged:
        client = CountingQiRobot(url)
        with loop_in_thread(client) as (summary, stop, _):
            assert wait_for(lambda: robot.judging, 30.0)
            assert client.wait_reads(5)
            injected = time.monotonic()
            inject(robot)
            held = logged(fault_text, injected)
            assert client.wait_reads(reads)
            ended = time.monotonic()
        assert commands_between(robot, held, ended) == []
    return summary


def test_stale_percepts_hold_the_robot():
    def pause(robot: VirtualPepper) -> None:
        robot.perception_paused = True  # timestamps stop advancing

    summary = loop_holds_after(pause, "no fresh percept", reads=20)
    assert any("no fresh percept" in f["fault"] for f in summary["faults"])


@pytest.mark.parametrize(
    "key, value",
    [
        (keys.FACE_DETECTED, [[1, 2], "garbage"]),
        (keys.SONAR_FRONT, float("nan")),
        (keys.SOUND_LOCATED, [[1, 2], [float("nan"), 0.0, 0.5, 0.5], [0] * 6, [0] * 6]),
    ],
)
def test_malformed_memory_values_send_no_command_and_are_logged(key, value):
    def corrupt(robot: VirtualPepper) -> None:
        with robot.lock:
            robot.overrides[key] = value
            robot.memory[key] = value

    summary = loop_holds_after(corrupt, f"malformed {key}")
    assert any(f"malformed {key}" in f["fault"] for f in summary["faults"])


def test_injected_latency_trips_the_watchdog():
    def slow_down(robot: VirtualPepper) -> None:
        robot.memory_latency_s = 0.2

    summary = loop_holds_after(slow_down, "to read (>", reads=6)
    assert any("took" in f["fault"] and "holding" in f["fault"] for f in summary["faults"])


def test_a_fall_halts_the_loop():
    with virtual_pepper(time_factor=2.0) as (robot, url), loop_log() as logged:
        client = CountingQiRobot(url)
        with loop_in_thread(client) as (summary, stop, _):
            assert wait_for(lambda: robot.judging, 30.0)
            fell = time.monotonic()
            with robot.lock:
                robot.memory[keys.ROBOT_HAS_FALLEN] = 1
            halted = logged("halt: robotHasFallen", fell)
            assert wait_for(lambda: client.closing_at is not None, 30.0), "the loop ends by itself"
        assert commands_between(robot, halted, client.closing_at) == []
    assert summary["halted"] and "robotHasFallen" in summary["halted"] and summary["ended"] == "fall"


def test_collision_protection_off_refuses_to_move_unless_forced():
    with virtual_pepper() as (robot, url):
        robot.collision_protection = False
        with pytest.raises(RobotError, match="collision protection"):
            QiRobot(url).connect()
        assert not robot.awake and not robot.motion_log
        forced = QiRobot(url, QiRobotConfig(force=True))
        with forced:
            assert robot.awake


@contextmanager
def refusing_tls_peer(tmp_path):
    """A TLS endpoint that reads the qi client's first message (its authentication request, which
    carries the user and token) and then refuses the session by closing it. Yields (url, received)."""
    if shutil.which("openssl") is None:
        pytest.skip("openssl is needed to make a test certificate")
    key, cert = tmp_path / "key.pem", tmp_path / "cert.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out",
                    str(cert), "-days", "1", "-subj", "/CN=localhost"], check=True, capture_output=True)
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(cert, key)
    received = bytearray()
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)

    def refuse():
        conn, _ = listener.accept()
        with context.wrap_socket(conn, server_side=True) as tls:
            header = tls.recv(28)  # qi's message header: magic, id, size, ...
            size = struct.unpack("<I", header[8:12])[0]
            while len(received) < size:
                chunk = tls.recv(size - len(received))
                if not chunk:
                    break
                received.extend(chunk)

    thread = threading.Thread(target=refuse, daemon=True)
    thread.start()
    try:
        yield f"tcps://127.0.0.1:{listener.getsockname()[1]}", received
    finally:
        thread.join(timeout=5)
        listener.close()


def test_tcps_needs_a_password_and_a_refused_authentication_is_a_clean_error(monkeypatch, caplog, tmp_path):
    monkeypatch.delenv("PEPPER_PASSWORD", raising=False)
    with pytest.raises(RobotError, match="PEPPER_PASSWORD"):
        QiRobot("tcps://127.0.0.1:9503")  # no terminal under pytest: the environment must say
    secret = "s3cr3t-pepper"
    monkeypatch.setenv("PEPPER_PASSWORD", secret)
    monkeypatch.setenv("PEPPER_USER", "nao")
    with refusing_tls_peer(tmp_path) as (url, received):
        with pytest.raises(Disconnected, match="cannot connect") as err:
            QiRobot(url).connect()
    assert secret.encode() in received and b"nao" in received  # the credentials went out, inside TLS
    assert secret not in str(err.value) and secret not in caplog.text
    # the plain-tcp virtual robot cannot speak tcps either: a clean error, and nothing moved
    with virtual_pepper() as (robot, plain):
        with pytest.raises(Disconnected, match="cannot connect"):
            QiRobot(plain.replace("tcp://", "tcps://")).connect()
        assert not robot.awake and not robot.motion_log


def test_bad_robot_urls_are_rejected_before_connecting():
    for url in ("http://pepper:9559", "tcp://pepper", "tcp://nao:pw@pepper:9559", "pepper"):
        with pytest.raises(RobotError):
            QiRobot(url)


def test_server_killed_mid_run_stops_commands_and_the_loop_reconnects(tmp_path):
    port = free_port()
    url = f"tcp://127.0.0.1:{port}"
    serve_cmd = [*PEPPER_MJ, "robot", "serve", "--listen", url, "--time-factor", "4"]

    def start_server():
        proc = subprocess.Popen(serve_cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        assert "listening" in proc.stdout.readline()
        return proc

    def kill(proc):
        proc.kill()
        proc.wait()
        proc.stdout.close()

    server = start_server()
    client = CountingQiRobot(url)
    try:
        with loop_log() as logged, loop_in_thread(client, backoff_s=(0.1, 0.5)) as (summary, stop, started):
            assert client.wait_reads(5)
            killed = time.monotonic()  # before the kill: a loaded machine may notice it before kill() returns
            kill(server)
            lost = logged("disconnected", killed)
            logged("reconnect failed", killed)  # it tried while nobody was there
            restarted = time.monotonic()
            server = start_server()
            back = logged("reconnected", restarted)
            assert client.wait_reads(5), "the loop runs again after reconnecting"
    finally:
        kill(server)
    assert killed <= lost <= killed + 10.0, "the loss is noticed (generous ceiling for a loaded machine)"
    assert back > restarted and summary["reconnects"] == 1
    faults = [f["fault"] for f in summary["faults"]]
    assert faults.index(next(f for f in faults if f.startswith("disconnected"))) < faults.index("reconnected")


def test_robot_run_command_stops_safely_on_sigint(tmp_path):
    with virtual_pepper() as (robot, url):
        out = tmp_path / "run.json"
        cmd = [*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted", "--json", str(out)]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert "connected" in proc.stdout.readline()
        assert wait_for(lambda: robot.life_state == "disabled" and not robot.awareness, 30.0)
        assert wait_for(lambda: len(robot.motion_log) >= 3, 60.0), "the loop is commanding the robot"
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=20)
        assert proc.returncode == 128 + signal.SIGINT, stderr  # as a shell reports a run ended by Ctrl-C
        summary = json.loads(out.read_text())
        assert summary["steps"] > 0 and summary["policy"] == "builtin:scripted"
        assert summary["ended"] == "signal" and summary["signal"] == "SIGINT"
        assert robot.life_state == "solitary" and robot.awareness  # given back
        motion = robot.sim
        assert motion.joint_targets()[1:] == pytest.approx([0.0, 0.0])  # head to neutral


def test_robot_run_with_a_bad_policy_is_one_line_and_touches_nothing():
    with virtual_pepper() as (robot, url):
        done = subprocess.run([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:nope"],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and "nope" in done.stderr
        assert not robot.motion_log and robot.life_state == "solitary"


@pytest.mark.slow
@pytest.mark.parametrize("hearing", [[], ACOUSTIC_ARGS], ids=["model-hearing", "acoustic-hearing"])
def test_robot_serve_and_run_complete_every_paper_scenario(tmp_path, hearing):
    """The acceptance run: >= 20 runs of each staged paper scenario, >= 95 % success each, all over qi;
    with acoustic hearing, the virtual Pepper serves what its simulated microphones locate."""
    port = free_port()
    url = f"tcp://127.0.0.1:{port}"
    serve_json, run_json = tmp_path / "serve.json", tmp_path / "run.json"
    log = tmp_path / "serve.log"
    with open(log, "w") as out:
        server = subprocess.Popen(
            [*PEPPER_MJ, "robot", "serve", "--listen", url, "--time-factor", "8", "--episodes", "100",
             "--json", str(serve_json), *hearing],
            stdout=out, stderr=subprocess.STDOUT,
        )
    assert wait_for(lambda: "listening" in log.read_text(), 60.0)
    client = subprocess.Popen(
        [*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:default", "--rate-hz", "40",
         "--max-seconds", "1500", "--json", str(run_json)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    try:
        assert server.wait(timeout=1500) == 0, log.read_text()[-2000:]
    finally:
        client.send_signal(signal.SIGINT)
        client.wait(timeout=30)
    scenes = json.loads(serve_json.read_text())["scenes"]
    assert sorted(scenes) == ["1", "2", "3", "4", "5"]
    for scene, row in scenes.items():
        assert row["episodes"] >= 20 and row["success_rate"] >= 0.95, (scene, row)
    assert json.loads(run_json.read_text())["interactions"] >= 1, "the client wrote its summary after SIGINT"


def test_a_failed_wake_up_gives_everything_back_and_reports_the_robots_message(tmp_path):
    with virtual_pepper() as (robot, url):
        robot.failures["ALMotion.wakeUp"] = "motors too hot, let them cool down"
        done = subprocess.run([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted"],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 1 and "motors too hot, let them cool down" in done.stderr, done.stderr
        assert done.stderr.count("\n") == 1, done.stderr
        assert robot.life_state == "solitary" and robot.awareness, "Life and BasicAwareness given back"
        assert all(not names for names in robot.subscribers.values()), "the extractors unsubscribed"
        assert not robot.motion_log


@pytest.mark.parametrize("call, tamper, fault", [
    ("ALMemory.getListData", lambda reply: reply[:-1], "getListData answered 6 values for 7 keys"),
    ("ALMotion.getRobotPosition", lambda reply: [0.0, 0.0, float("nan")], "no finite heading"),
])
def test_a_short_memory_reply_or_a_nan_heading_is_a_fault_and_no_command(call, tamper, fault):
    def corrupt(robot: VirtualPepper) -> None:
        robot.tampered[call] = tamper

    summary = loop_holds_after(corrupt, fault)
    assert any(fault in f["fault"] for f in summary["faults"]), summary["faults"]


@pytest.mark.parametrize("scenario, voice", [(1, 1.0), (3, 0.0)])
def test_a_callers_voice_and_a_noise_reach_the_bridge_as_the_voice_cue(scenario, voice):
    """Scenario 1's caller is heard with SpeechDetected = 1, scenario 3's noise with 0: the 7th value."""
    from pepper_mj.scenes.cases import Case

    with virtual_pepper([Case(scenario, scenario)]) as (robot, url):
        client = QiRobot(url)
        with client:
            readings = []
            assert wait_for(lambda: readings.append(client.read().obs) or readings[-1].sound_heard, 30.0)
            assert readings[-1].v == voice
        assert robot.subscribers["ALSpeechRecognition"] == set(), "unsubscribed on close"

