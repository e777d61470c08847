"""Hours of deployment: a continuous ``robot run`` against the virtual Pepper, its server killed.

``robot run`` (``builtin:default``, 5 Hz) runs against ``robot serve`` for
--sim-hours of simulated time at --time-factor, and every --restart-sim-min
simulated minutes the server is killed (``kill -9``) and started again on the
same port, so the loop loses the robot and finds it again. Printed per 10
simulated minutes: the run's resident memory and its decision latency (from
the summary's minute-by-minute figures); then the last window against the
first (targets: memory within 10 % of the first 10 minutes, p99 within 20 %),
the reconnects against the restarts, and whether the summary is complete.

    .venv/bin/python benchmarks/endurance.py [--sim-hours 2] [--time-factor 10] [--restart-sim-min 20] [--smoke]

``--smoke`` runs 18 s of wall time with two restarts (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import machine

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]
SUMMARY_KEYS = {"steps", "interactions", "actions", "latency_ms", "latency_ms_by_minute", "faults", "reconnects",
                "halted", "seconds", "ended", "gave_back", "policy", "url", "wall_seconds"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve(url: str, time_factor: float) -> subprocess.Popen:
    server = subprocess.Popen([*PEPPER_MJ, "robot", "serve", "--listen", url, "--time-factor", f"{time_factor:g}"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    if "listening" not in server.stdout.readline():
        raise SystemExit("the virtual Pepper did not start")
    return server


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sim-hours", type=float, default=2.0)
    parser.add_argument("--time-factor", type=float, default=10.0)
    parser.add_argument("--restart-sim-min", type=float, default=20.0)
    parser.add_argument("--smoke", action="store_true", help="18 s, two restarts: to check the script runs")
    args = parser.parse_args()
    if args.smoke:
        args.sim_hours, args.restart_sim_min = 0.05, 1.0
    wall_s = args.sim_hours * 3600 / args.time_factor
    restart_s = args.restart_sim_min * 60 / args.time_factor
    window_s = 600 / args.time_factor  # ten simulated minutes
    print(f"machine: {machine()}")
    url = f"tcp://127.0.0.1:{free_port()}"
    out = Path(tempfile.mkdtemp(prefix="endurance_")) / "run.json"
    server = serve(url, args.time_factor)
    began = time.monotonic()
    client = subprocess.Popen([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:default",
                               "--max-seconds", f"{wall_s:g}", "--json", str(out)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    memory: list[tuple[float, float]] = []
    restarts, next_restart = 0, restart_s
    try:
        while client.poll() is None:
            now = time.monotonic() - began
            if now >= next_restart and now < wall_s - 5:
                server.kill()
                server.wait()
                server.stdout.close()
                server = serve(url, args.time_factor)
                restarts += 1
                next_restart += restart_s
            mb = rss_mb(client.pid)
            if mb is not None:
                memory.append((now, mb))
            time.sleep(1.0)
    finally:
        server.kill()
        server.wait()
        server.stdout.close()
    summary = json.loads(out.read_text())
    windows = max(1, int(np.ceil(wall_s / window_s)))
    print(f"{args.sim_hours:g} simulated hours at time factor {args.time_factor:g} ({wall_s:.0f} s wall), the server "
          f"killed and restarted {restarts} times:")
    print(" sim. minutes   RSS (MB)   decisions   p50 (ms)   p99 (ms)")
    rows = []
    for w in range(windows):
        lo, hi = w * window_s, (w + 1) * window_s
        mbs = [mb for t, mb in memory if lo <= t < hi]
        minutes = [m for m in summary["latency_ms_by_minute"] if lo <= 60 * m["minute"] < hi]
        p50 = float(np.median([m["p50"] for m in minutes])) if minutes else float("nan")
        p99 = float(max(m["p99"] for m in minutes)) if minutes else float("nan")
        rows.append((mbs[-1] if mbs else float("nan"), p99))
        print(f"  {10 * w:4d}-{10 * (w + 1):<4d} {rows[-1][0]:10.1f} {sum(m['decisions'] for m in minutes):11d} "
              f"{p50:10.2f} {p99:10.2f}")
    (first_mb, first_p99), (last_mb, last_p99) = rows[0], rows[-1]
    print(f"ratio last/first window: RSS {last_mb / first_mb:.3f} (target <= 1.10), "
          f"p99 {last_p99 / first_p99:.3f} (target <= 1.20)")
    print(f"reconnects {summary['reconnects']} for {restarts} restarts; ended {summary['ended']}, gave back "
          f"{summary['gave_back']}; summary complete: {SUMMARY_KEYS <= set(summary)}")


if __name__ == "__main__":
    main()
