"""Decision latency of the deployment loop over qi on loopback: percept in to command out.

The virtual Pepper (``pepper-mj robot serve``) runs in its own process at real
time; this process runs the control loop (QiRobot + builtin:default) at
--rate-hz for --seconds and reports the loop's p50/p99 latency (target:
p99 <= 10 ms). The peer, measured side by side on the same server: a
bare qi client doing only the loop's two reads (ALMemory.getListData of the
percept keys and ALMotion.getRobotPosition), i.e. the protocol's floor.

    .venv/bin/python benchmarks/robot_latency.py [--seconds 60] [--rate-hz 20] [--smoke]

``--smoke`` runs for two seconds (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import socket
import subprocess
import sys
import threading
import time

import numpy as np
from common import machine

from pepper_mj.threads import single_thread

single_thread()

import qi  # noqa: E402

from pepper_mj.naoqi.qi_robot import READ_KEYS, QiRobot  # noqa: E402
from pepper_mj.naoqi.qi_session import close_session, quiet_qi_logs  # noqa: E402
from pepper_mj.policy import load  # noqa: E402
from pepper_mj.service.loop import LoopConfig, run_loop  # noqa: E402


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def bare_reads(url: str, samples: int) -> np.ndarray:
    session = qi.Session()
    session.connect(url)
    memory, motion = session.service("ALMemory"), session.service("ALMotion")
    times = []
    for _ in range(samples):
        t0 = time.perf_counter()
        memory.getListData(list(READ_KEYS))
        motion.getRobotPosition(True)
        times.append(time.perf_counter() - t0)
    close_session(session)
    return np.asarray(times) * 1000.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--rate-hz", type=float, default=20.0)
    parser.add_argument("--smoke", action="store_true", help="two seconds, to check the script runs")
    args = parser.parse_args()
    if args.smoke:
        args.seconds = 2.0
    quiet_qi_logs()
    url = f"tcp://127.0.0.1:{free_port()}"
    server = subprocess.Popen([sys.executable, "-m", "pepper_mj", "robot", "serve", "--listen", url],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        server.stdout.readline()
        stop = threading.Event()
        threading.Timer(args.seconds, stop.set).start()
        with QiRobot(url) as robot:
            summary = run_loop(robot, load("builtin:default"), LoopConfig(rate_hz=args.rate_hz), stop)
        floor = bare_reads(url, max(20 if args.smoke else 200, summary["steps"]))
    finally:
        server.terminate()
        server.wait()
        server.stdout.close()
    lat = summary["latency_ms"]
    print(f"machine: {machine()}")
    print(f"control loop, builtin:default at {args.rate_hz:g} Hz for {args.seconds:g} s: {summary['steps']} decisions, "
          f"{summary['interactions']} interactions")
    print(f"  decision latency  p50 {lat['p50']:.2f} ms   p99 {lat['p99']:.2f} ms   (target p99 <= 10 ms)")
    print(f"peer, bare qi reads (getListData + getRobotPosition), {floor.size} samples:")
    print(f"  read latency      p50 {np.percentile(floor, 50):.2f} ms   p99 {np.percentile(floor, 99):.2f} ms")
    print(f"ratio loop/bare: p50 {lat['p50'] / np.percentile(floor, 50):.2f}x   "
          f"p99 {lat['p99'] / np.percentile(floor, 99):.2f}x")


if __name__ == "__main__":
    main()
