"""Hours under load: ``robot serve`` and ``robot run --rate-hz 200`` side by side, watched for growth.

The virtual Pepper serves the paper's scenarios in real time while the
deployment loop (``builtin:default``) drives it at 200 decisions a second for
--minutes of wall time. Every 5 s both processes' resident memory, open file
descriptors and threads are read from /proc; at the end the run's summary
gives the decision latency minute by minute. Printed: the first ten minutes
against the last ten (targets: each process's memory within 5 %, the loop's
p99 within 1.2 times, no more descriptors or threads at the end than at the
start), and the peer, the first window itself.

    .venv/bin/python benchmarks/load.py [--minutes 120] [--rate-hz 200] [--smoke]

``--smoke`` runs 30 s in windows of 10 s (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import machine

PEPPER_MJ = [sys.executable, "-m", "pepper_mj"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def reading(pid: int) -> tuple[float, int, int] | None:
    """Resident memory (MB), open file descriptors and threads of ``pid``, from /proc."""
    try:
        status = Path(f"/proc/{pid}/status").read_text().splitlines()
        fds = len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return None
    fields = {line.split(":")[0]: line.split(":")[1].split() for line in status if ":" in line}
    if "VmRSS" not in fields:  # exiting: its memory is gone already
        return None
    return int(fields["VmRSS"][0]) / 1024, fds, int(fields["Threads"][0])


def window(samples: list[tuple[float, tuple[float, int, int]]], lo: float, hi: float) -> tuple[float, int, int]:
    """A window's last memory reading and its most descriptors and threads."""
    inside = [r for t, r in samples if lo <= t < hi]
    return inside[-1][0], max(r[1] for r in inside), max(r[2] for r in inside)


def p99_of(summary: dict, lo: float, hi: float) -> float:
    """The median of the minutes' p99 within [lo, hi) seconds of the run (a window shorter than a minute:
    the run's own p99)."""
    values = [m["p99"] for m in summary["latency_ms_by_minute"] if lo <= 60 * m["minute"] < hi and m["p99"]]
    return float(np.median(values)) if values else float(summary["latency_ms"]["p99"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=120.0, help="wall minutes of the run (default 120)")
    parser.add_argument("--rate-hz", type=float, default=200.0)
    parser.add_argument("--smoke", action="store_true", help="30 s, to check the script runs")
    args = parser.parse_args()
    wall_s = 30.0 if args.smoke else 60.0 * args.minutes
    window_s = 10.0 if args.smoke else 600.0
    print(f"machine: {machine()}")
    url = f"tcp://127.0.0.1:{free_port()}"
    out = Path(tempfile.mkdtemp(prefix="load_")) / "run.json"
    server = subprocess.Popen([*PEPPER_MJ, "robot", "serve", "--listen", url], stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True)
    if "listening" not in server.stdout.readline():
        raise SystemExit("the virtual Pepper did not start")
    began = time.monotonic()
    client = subprocess.Popen([*PEPPER_MJ, "robot", "run", "--url", url, "--policy", "builtin:default", "--rate-hz",
                               f"{args.rate_hz:g}", "--max-seconds", f"{wall_s:g}", "--json", str(out)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    samples: dict[str, list] = {"serve": [], "run": []}
    try:
        while client.poll() is None:
            now = time.monotonic() - began
            for name, proc in (("serve", server), ("run", client)):
                got = reading(proc.pid)
                if got is not None:
                    samples[name].append((now, got))
            time.sleep(5.0 if not args.smoke else 1.0)
    finally:
        server.terminate()
        server.communicate(timeout=30)
    summary = json.loads(out.read_text())
    first, last = (0.0, window_s), (wall_s - window_s, wall_s + 60.0)
    print(f"{wall_s / 60:g} wall minutes at {args.rate_hz:g} Hz: {summary['steps']} decisions, "
          f"{summary['interactions']} interactions, ended {summary['ended']}")
    print(" process    RSS first/last (MB)   ratio   fds first/last   threads first/last")
    for name, rows in samples.items():
        (mb0, fd0, th0), (mb1, fd1, th1) = window(rows, *first), window(rows, *last)
        print(f" {name:8s} {mb0:9.1f} / {mb1:<9.1f}  {mb1 / mb0:6.3f}   {fd0:5d} / {fd1:<5d}     {th0:5d} / {th1:<5d}")
    p99_first, p99_last = p99_of(summary, *first), p99_of(summary, *last)
    print(f" loop p99 (median of the minutes) first {p99_first:.2f} ms, last {p99_last:.2f} ms")
    print(f"ratio last/first window: loop p99 {p99_last / p99_first:.3f} (target <= 1.2); RSS each <= 1.05, "
          "descriptors and threads no more than in the first window")


if __name__ == "__main__":
    main()
