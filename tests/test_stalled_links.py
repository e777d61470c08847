"""A link that stalls or a peer that is not a robot: ``robot run`` ends in time and says why.

Real peers on loopback: raw TCP servers that never answer, answer HTTP and
close, or answer bytes that are not qi's; and a virtual Pepper whose services
hang. The run must end within ``--max-seconds`` + 3 s and within 2 s of
SIGINT, write its summary with how it ended, command stopMove where the link
allows, and leave Life and BasicAwareness as it found them.
"""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import threading
import time
from contextlib import contextmanager

import pytest

qi = pytest.importorskip("qi")

from qi_peers import PEPPER_MJ, CountingQiRobot, free_port, loop_in_thread, virtual_pepper, wait_for  # noqa: E402

HTTP_400 = b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
GRACE_S = 3.0
"""How long after --max-seconds the run may take to end (the bound the deployment docs promise)."""
SIGINT_S = 2.0
"""How long after SIGINT or SIGTERM the run may take to end."""


@contextmanager
def raw_peer(kind: str):
    """A TCP server that accepts, then: ``silent`` never answers; ``http`` reads the client's first
    bytes, answers HTTP 400 and closes (a web server on the port); ``not-qi`` answers bytes without
    qi's magic. Yields (port, accepted: a list that grows with each connection)."""
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(0.1)
    accepted: list[socket.socket] = []
    done = threading.Event()

    def answer(conn: socket.socket) -> None:
        if kind == "silent":
            return  # the connection stays open; nothing is ever sent
        conn.settimeout(10.0)
        try:
            conn.recv(4096)
            conn.sendall(HTTP_400 if kind == "http" else bytes(range(256)))
            if kind == "http":
                conn.close()
        except OSError:
            pass

    def accept() -> None:
        while not done.is_set():
            try:
                conn, _ = listener.accept()
            except TimeoutError:
                continue
            accepted.append(conn)
            threading.Thread(target=answer, args=(conn,), daemon=True).start()

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        yield listener.getsockname()[1], accepted
    finally:
        done.set()
        thread.join(timeout=5)
        for conn in accepted:
            conn.close()
        listener.close()


def robot_run(url: str, out, *extra: str, env: dict | None = None) -> subprocess.Popen:
    cmd = [*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:scripted", "--json", str(out), *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.parametrize("kind, scheme", [("silent", "tcp"), ("silent", "tcps"), ("http", "tcp"), ("not-qi", "tcp")])
def test_a_peer_that_is_not_a_robot_ends_the_run_in_time_with_one_line(kind, scheme, tmp_path, monkeypatch):
    monkeypatch.setenv("PEPPER_PASSWORD", "not-a-real-one")
    out = tmp_path / "run.json"
    with raw_peer(kind) as (port, accepted):
        url = f"{scheme}://127.0.0.1:{port}"
        began = time.monotonic()
        proc = robot_run(url, out, "--max-seconds", "4")
        _, stderr = proc.communicate(timeout=60)
        took = time.monotonic() - began
        assert accepted, "the run reached the peer"
    assert took <= 4 + GRACE_S, took
    assert proc.returncode == 1, stderr
    assert stderr.count("\n") == 1 and url in stderr and "Fatal" not in stderr and "Traceback" not in stderr, stderr
    summary = json.loads(out.read_text())
    assert summary["ended"] == "fault" and summary["steps"] == 0
    assert url in summary["faults"][0]["fault"]


def test_sigint_while_connecting_to_a_silent_peer_ends_within_two_seconds(tmp_path):
    out = tmp_path / "run.json"
    with raw_peer("silent") as (port, accepted):
        proc = robot_run(f"tcp://127.0.0.1:{port}", out)
        assert wait_for(lambda: bool(accepted), 60.0), "the run is connecting"
        time.sleep(0.5)  # well inside the connect's own 5 s deadline
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=30)
        took = time.monotonic() - sent
    assert took <= SIGINT_S, took
    assert proc.returncode == 128 + signal.SIGINT, stderr
    assert json.loads(out.read_text())["ended"] == "signal"


def _served_after(robot, call: str, since: float) -> bool:
    return any(name == call and when > since for when, name in list(robot.call_log))


@pytest.mark.parametrize("call, ending", [
    ("ALMemory.getListData", "max_seconds"),
    ("ALMemory.getListData", "SIGINT"),
    ("ALMotion.moveTo", "SIGTERM"),
    ("ALMotion.moveTo", "max_seconds"),
])
def test_a_call_that_never_returns_ends_the_run_in_time_and_gives_the_robot_back(call, ending, tmp_path):
    out = tmp_path / "run.json"
    max_seconds = 12.0
    with virtual_pepper() as (robot, url):
        began = time.monotonic()
        proc = robot_run(url, out, *(["--max-seconds", f"{max_seconds:g}"] if ending == "max_seconds" else []))
        assert "connected" in proc.stdout.readline()
        assert wait_for(lambda: len(robot.motion_log) >= 3, 60.0), "the loop is commanding the robot"
        hung = time.monotonic()
        robot.hangs.add(call)
        assert wait_for(lambda: _served_after(robot, call, hung), 60.0), f"the loop called {call}"
        if ending != "max_seconds":
            time.sleep(1.0)  # in the middle of the stall
            sent = time.monotonic()
            proc.send_signal(signal.Signals[ending])
        _, stderr = proc.communicate(timeout=60)
        ended = time.monotonic()
        life, awareness = robot.life_state, robot.awareness
        assert _served_after(robot, "ALMotion.stopMove", hung), "stopMove was sent"
        robot.hangs.clear()
    assert out.exists(), (proc.returncode, stderr)
    summary = json.loads(out.read_text())
    # a hung moveTo holds back nothing else: the stopMove beside it (NAOqi's way to cut a motion short) is
    # answered, as on a Pepper, whose ALMotion takes calls side by side
    assert summary["gave_back"] is True
    assert not any(f["fault"].startswith("give back") for f in summary["faults"]), summary["faults"]
    if ending != "max_seconds":
        assert ended - sent <= SIGINT_S, ended - sent
        assert proc.returncode == 128 + signal.Signals[ending], stderr
    else:
        assert ended - began <= max_seconds + GRACE_S, ended - began
        assert proc.returncode == 0, stderr
    assert life == "solitary" and awareness, "Life and BasicAwareness as the run found them"
    assert summary["ended"] == ("max_seconds" if ending == "max_seconds" else "signal") and summary["steps"] > 0
    assert summary.get("signal") == (None if ending == "max_seconds" else ending)
    method = call.split(".")[1]
    assert any(method in f["fault"] for f in summary["faults"]), summary["faults"]  # the stall is on record


def test_a_robot_that_stays_unreachable_ends_the_run_as_a_fault():
    port = free_port()
    url = f"tcp://127.0.0.1:{port}"
    server = subprocess.Popen([*PEPPER_MJ, "robot", "serve", "--listen", url, "--time-factor", "4"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert "listening" in server.stdout.readline()
        client = CountingQiRobot(url)
        with loop_in_thread(client, backoff_s=(0.1, 0.5), give_up_s=2.0) as (summary, _, _):
            assert client.wait_reads(5)
            server.kill()
            lost = time.monotonic()
            assert wait_for(lambda: "ended" in summary, 60.0), "the loop ends by itself"
            gave_up = time.monotonic()
    finally:
        server.kill()
        server.wait()
        server.stdout.close()
    assert summary["ended"] == "fault" and gave_up - lost >= 2.0
    assert any("gave up" in f["fault"] for f in summary["faults"]), summary["faults"]
