"""Engines: the same results on every engine, against a real local Ray instance (no mocks).

A tiny sweep through ``--engine ray`` writes what ``--engine local`` writes; an
evaluation sharded over two Ray workers equals the serial JSON; a task whose
worker is killed is retried and completes; workers import this checkout's
pepper_mj; bad engine flags are one-line errors before anything starts.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

from pepper_mj.engines import RayEngine, make_engine  # noqa: E402
from pepper_mj.evaluation import evaluate  # noqa: E402
from pepper_mj.policy import load  # noqa: E402
from pepper_mj.scenes.cases import family_cases  # noqa: E402
from pepper_mj.scenes.scene_files import load_scene_file  # noqa: E402
from pepper_mj.worlds import WorldSpec  # noqa: E402

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]
TINY = ("[algorithm]\nepisodes = 20\nbuffer_size = 200\nlearning_starts = 64\nbatch_size = 32\n"
        "[run]\neval_every = 0\ncheckpoint_every = 10\n[network]\nhidden = [16, 8]\n")


# Ray workers import the project from their own environment (the editable install here); this test
# module's helper tasks travel by value, since tests/ is not a package the workers can import.
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module")
def ray_engine():
    engine = RayEngine(2)
    yield engine
    engine.close()


def _pid_of_worker(_: int) -> tuple[int, str]:
    import pepper_mj

    return os.getpid(), pepper_mj.__file__


def test_ray_workers_import_this_checkouts_package(ray_engine) -> None:
    import pepper_mj

    results = list(ray_engine.map_unordered(_pid_of_worker, [0, 1, 2, 3]))
    assert {path for _, path in results} == {pepper_mj.__file__}
    assert all(pid != os.getpid() for pid, _ in results), "tasks run in Ray's worker processes"


def _die_once(marker: str) -> str:
    """Kill this worker the first time (as an out-of-memory kill or a lost node would); succeed after."""
    path = Path(marker)
    if not path.exists():
        path.write_text("killed once")
        os.kill(os.getpid(), signal.SIGKILL)
    return path.read_text()


def test_a_task_whose_worker_is_killed_is_retried_and_completes(ray_engine, tmp_path: Path) -> None:
    markers = [str(tmp_path / f"marker{i}") for i in range(2)]
    assert sorted(ray_engine.map_unordered(_die_once, markers)) == ["killed once", "killed once"]


def test_an_evaluation_sharded_over_two_ray_workers_equals_the_serial_json(ray_engine) -> None:
    default = load("builtin:default")
    serial = evaluate(default, WorldSpec("panorama"), 60, seed=3, progress=False)
    sharded = evaluate(default, WorldSpec("panorama"), 60, seed=3, progress=False, engine=ray_engine)
    assert sharded.to_json() == serial.to_json()
    cases = family_cases(load_scene_file("lobby", ["caller-behind-a-near-silent-one", "door-bangs", "at-the-tablet"]))
    scripted = load("builtin:scripted")
    serial = evaluate(scripted, WorldSpec("mujoco"), 6, seed=8, progress=False, cases=cases)
    sharded = evaluate(scripted, WorldSpec("mujoco"), 6, seed=8, progress=False, cases=cases, engine=ray_engine)
    assert sharded.to_json() == serial.to_json()


CUES = {"voice_cue": True, "motion_cue": True}
"""The world options of the shipped default (it reads both cues)."""


@pytest.mark.parametrize("flags, options, config", [
    (["--keep-waiting"], {**CUES, "keep_waiting": True}, {}),
    (["--sampler", "paper-literal", "--literal-d", "0.45", "0.55"], {**CUES, "sampler": "paper-literal"},
     {"sampler": {"literal_d": [0.45, 0.55]}}),
    (["--world", "mujoco", "--scenes", "lobby", "--family", "caller-behind-a-near-silent-one", "--family",
      "door-bangs"], CUES, {}),
], ids=["keep-waiting", "paper-literal", "scenes-and-families"])
def test_every_option_of_evaluate_gives_the_same_json_on_every_engine(ray_engine, tmp_path: Path, flags: list,
                                                                       options: dict, config: dict) -> None:
    """``pepper-mj evaluate`` with an option, on the serial engine, a process pool and Ray (the running
    instance): the same JSON, whose header records the options."""
    from pepper_mj.cli import main

    outputs = {}
    for engine in ("serial", "local", "ray"):
        out = tmp_path / f"{engine}.json"
        args = ["evaluate", "--policy", "builtin:default", "--episodes-per-scenario", "8", "--seed", "5",
                "--engine", engine, "--workers", "2", "--json", str(out), "--no-progress", *flags]
        assert main(args) == 0
        outputs[engine] = json.loads(out.read_text())
    assert outputs["serial"] == outputs["local"] == outputs["ray"]
    assert outputs["serial"]["world_spec"]["options"] == options
    assert outputs["serial"]["world_spec"]["config"] == config
    if "--scenes" in flags:
        assert set(outputs["serial"]["scenarios"]) == {"caller-behind-a-near-silent-one", "door-bangs"}
        assert outputs["serial"]["world"] == "mujoco"


def _sweep(tmp_path: Path, engine: str, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*PEPPER_MJ, "sweep", "--config", str(tmp_path / "relu.toml"), str(tmp_path / "sigmoid.toml"),
         "--seeds", "0", "1", "--engine", engine, "--workers", "2", "--out", str(out),
         "--episodes-per-scenario", "4"],
        capture_output=True, text=True, timeout=600,
    )


def test_a_sweep_through_ray_writes_what_the_local_pool_writes(tmp_path: Path) -> None:
    (tmp_path / "relu.toml").write_text('name = "relu"\n' + TINY + 'activation = "relu"\n')
    (tmp_path / "sigmoid.toml").write_text('name = "sigmoid"\n' + TINY + 'activation = "sigmoid"\n')
    local, remote = tmp_path / "local", tmp_path / "ray"
    for engine, out in (("local", local), ("ray", remote)):
        proc = _sweep(tmp_path, engine, out)
        assert proc.returncode == 0, proc.stderr[-2000:]
    runs = sorted(p.name for p in local.iterdir() if p.is_dir())
    assert runs == ["relu-seed0", "relu-seed1", "sigmoid-seed0", "sigmoid-seed1"]
    assert sorted(p.name for p in remote.iterdir() if p.is_dir()) == runs
    for run in runs:
        a, b = (json.loads((out / run / "evaluation.json").read_text().replace(str(out), "SWEEP"))
                for out in (local, remote))  # the policy's path names its sweep folder
        assert a.pop("train_wall_s") > 0 and b.pop("train_wall_s") > 0  # the one field that is a clock
        assert a == b, run
        assert (local / run / "metrics.csv").read_text() == (remote / run / "metrics.csv").read_text()
    rows = json.loads((remote / "summary.json").read_text())["runs"]
    assert len(rows) == 4
    again = _sweep(tmp_path, "ray", remote)
    assert again.returncode == 0 and "(4 already done)" in again.stdout, "a restarted driver skips finished runs"


def test_bad_engine_flags_are_one_line_errors_before_anything_starts(tmp_path: Path) -> None:
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "e.json"
    base = [*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--episodes-per-scenario", "2", "--json", str(out)]
    for extra, text in (
        (["--engine", "ray", "--address", f"127.0.0.1:{port}"], f"cannot reach the Ray cluster at 127.0.0.1:{port}"),
        (["--engine", "ray", "--workers", "0"], "--workers"),
        (["--engine", "nonsense"], "invalid choice: 'nonsense'"),
        (["--engine", "local", "--address", "127.0.0.1:6379"], "--address is for --engine ray"),
    ):
        done = subprocess.run([*base, *extra], capture_output=True, text=True, timeout=120)
        assert done.returncode == 2 and text in done.stderr, done.stderr
        assert not out.exists()
    without_ray = ("import sys; sys.modules['ray'] = None; from pepper_mj.cli import main; "
                   f"sys.exit(main(['evaluate', '--policy', 'builtin:scripted', '--json', {str(out)!r}, "
                   "'--engine', 'ray']))")
    done = subprocess.run([sys.executable, "-c", without_ray], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "pepper_mj[cluster]" in done.stderr and not out.exists()


def test_make_engine_refuses_what_it_cannot_run() -> None:
    with pytest.raises(ValueError, match="unknown engine"):
        make_engine("threads", 2)
    with pytest.raises(ValueError, match="at least 1"):
        make_engine("serial", 0)


@pytest.mark.parametrize("kind", ["silent", "http"])
def test_an_address_that_answers_but_is_not_ray_is_one_line_within_ten_seconds(kind: str) -> None:
    import threading
    import time

    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]
    accepted: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                conn, _ = listener.accept()
            except OSError:
                return
            accepted.append(conn)
            if kind == "http":
                conn.recv(4096)
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")
                conn.close()

    threading.Thread(target=serve, daemon=True).start()
    try:
        began = time.monotonic()
        done = subprocess.run([*PEPPER_MJ, "evaluate", "--policy", "builtin:scripted", "--engine", "ray", "--address",
                               f"127.0.0.1:{port}", "--no-progress"], capture_output=True, text=True, timeout=120)
        took = time.monotonic() - began
    finally:
        listener.close()
        for conn in accepted:
            conn.close()
    assert took <= 10.0, took
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "not as Ray does" in done.stderr, done.stderr


def test_the_running_ray_gcs_passes_the_address_check(ray_engine) -> None:
    from pepper_mj.engines import check_reachable

    check_reachable(ray.get_runtime_context().gcs_address)
