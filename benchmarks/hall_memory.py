"""A long day in the hall: the driver's memory for --hours simulated hours on the local engine.

``pepper-mj hall --hours H --engine local --workers 2`` (``builtin:scripted``,
the shop) is run, and its driver's peak resident memory read when it ends
(``ru_maxrss`` of the child, the workers apart); the peer is the same command
for one hour. Target: under 1 GB for 100 hours (a run keeps its hours' records
and its busiest ten minutes, not every hour's samples).

    .venv/bin/python benchmarks/hall_memory.py [--hours 100] [--smoke]

``--smoke`` compares 0.005 against 0.002 hours on one worker (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

from common import machine

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]


def driver_peak_mb(hours: float, out: str, workers: int = 2) -> tuple[float, float]:
    """The peak resident memory of ``pepper-mj hall``'s driver (MB) for ``hours``, and its wall time."""
    started = time.perf_counter()
    proc = subprocess.Popen([*PEPPER_MJ, "hall", "--hall", "shop", "--policy", "builtin:scripted", "--hours",
                             f"{hours:g}", "--engine", "local", "--workers", str(workers), "--out", out,
                             "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"pepper-mj hall failed: {proc.stderr.read()[-2000:]}")
    proc.stderr.close()
    return usage.ru_maxrss / 1024, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hours", type=float, default=100.0)
    parser.add_argument("--smoke", action="store_true",
                        help="0.005 against 0.002 hours on one worker, to check the script runs")
    args = parser.parse_args()
    long, short = (0.005, 0.002) if args.smoke else (args.hours, 1.0)
    workers = 1 if args.smoke else 2
    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory(prefix="hall_memory_") as folder:
        peer_mb, peer_s = driver_peak_mb(short, os.path.join(folder, "short"), workers)
        mb, wall_s = driver_peak_mb(long, os.path.join(folder, "long"), workers)
    print(f"driver peak RSS: {long:g} h {mb:.1f} MB ({wall_s:.0f} s wall), "
          f"{short:g} h {peer_mb:.1f} MB ({peer_s:.0f} s)")
    verdict = "met" if mb < 1024 else "NOT met"
    print(f"ratio long/short: {mb / peer_mb:.3f}; target: {long:g} h under 1024 MB: {verdict}")


if __name__ == "__main__":
    main()
