"""An engine's workers end with their driver, on every signal, and the driver ends as a signal says;
no more workers than cores. Real processes, real engines."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

pytest.importorskip("jupedsim")

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]
HALL = [*PEPPER_MJ, "hall", "--hall", "shop", "--policy", "builtin:scripted", "--hours", "2", "--no-progress"]


def _children(pid: int) -> set[int]:
    """Every living process below ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            parents[int(stat.parent.name)] = int(fields[1])
    below, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - below
        below |= frontier
    return below


def _alive(pids: set[int]) -> set[int]:
    living = set()
    for pid in pids:
        try:
            if Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                living.add(pid)
        except OSError:
            pass
    return living


def _working(pids: set[int], name: str) -> int:
    """How many of ``pids`` have ``name`` in their command line (a Ray worker names the task it runs)."""
    count = 0
    for pid in pids:
        try:
            count += name in Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
        except OSError:
            pass
    return count


@pytest.fixture
def start() -> Iterator[Callable[..., tuple[subprocess.Popen, set[int]]]]:
    """Starts the command, returning once two of its workers (processes whose command line holds
    ``working``) are at work; whatever a failed test leaves running is killed after it."""
    started: list[tuple[subprocess.Popen, set[int]]] = []

    def started_command(args: list[str], out: Path, working: str = "spawn_main") -> tuple[subprocess.Popen, set[int]]:
        proc = subprocess.Popen([*args, "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while _working(_children(proc.pid), working) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(2.0)  # into their first shard
        started.append((proc, _children(proc.pid)))
        return started[-1]

    yield started_command
    for proc, workers in started:
        for pid in _alive(workers | _children(proc.pid)):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT], ids=lambda s: s.name)
def test_a_signal_to_a_local_engines_driver_ends_it_and_every_worker(sig: signal.Signals, tmp_path: Path,
                                                                     start) -> None:
    proc, workers = start([*HALL, "--engine", "local", "--workers", "2"], tmp_path / "out")
    assert len(workers) >= 2, "the pool's workers (and its resource tracker) are running"
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=30)
    deadline = time.monotonic() + 10
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(workers), f"workers left behind: {_alive(workers)}"
    assert proc.returncode == (130 if sig == signal.SIGINT else 128 + sig), stderr
    assert "Traceback" not in stderr and not (tmp_path / "out" / "hall.json").exists()


def test_the_workers_end_when_their_driver_is_killed(tmp_path: Path, start) -> None:
    proc, workers = start([*HALL, "--engine", "local", "--workers", "2"], tmp_path / "out")
    proc.kill()  # SIGKILL: the driver can do nothing; the kernel tells the workers
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 15
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(workers), f"workers left behind: {_alive(workers)}"


def test_sigterm_to_a_ray_driver_ends_it_as_sigterm_without_rays_dump(tmp_path: Path, start) -> None:
    pytest.importorskip("ray")
    proc, _ = start([*HALL, "--engine", "ray", "--workers", "2"], tmp_path / "out", working="_one_thread_call")
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert "SIGTERM received" not in stderr and "Traceback" not in stderr, stderr


def test_more_local_workers_than_cores_are_refused_in_one_line(tmp_path: Path) -> None:
    done = subprocess.run([*HALL, "--engine", "local", "--workers", "1000", "--out", str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "--workers 1000" in done.stderr, done.stderr
