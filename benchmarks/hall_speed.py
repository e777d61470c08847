"""A simulated hour in a hall: wall time of builtin:default serving the shop for an hour on one core,
beside the pedestrians alone (JuPedSim's crowd, no robot) over the same hour.

Target: one simulated hour in at most 2 minutes of wall time on one core.

    .venv/bin/python benchmarks/hall_speed.py [--hall shop] [--minutes 60] [--smoke]

``--smoke`` runs one simulated minute (the tests run it); its figures mean nothing.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import machine

from pepper_mj.threads import single_thread

single_thread()

from pepper_mj.hall.crowd import Crowd  # noqa: E402
from pepper_mj.hall.halls import load_hall  # noqa: E402
from pepper_mj.hall.run import serve_hour  # noqa: E402
from pepper_mj.hall.world import hall_world  # noqa: E402
from pepper_mj.policy import load  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hall", default="shop")
    parser.add_argument("--minutes", type=float, default=60.0, help="simulated minutes (default 60)")
    parser.add_argument("--smoke", action="store_true", help="one simulated minute, to check the script runs")
    args = parser.parse_args()
    seconds = 60.0 if args.smoke else 60.0 * args.minutes
    hall = load_hall(args.hall)
    print(f"machine: {machine()}")
    start = time.perf_counter()
    hour = serve_hour(hall, hall_world(hall), load("builtin:default"), 0, 0, seconds)
    served = time.perf_counter() - start
    crowd = Crowd(hall, np.random.default_rng(0), np.random.default_rng(1))
    start = time.perf_counter()
    for _ in range(int(seconds / 0.02)):
        crowd.tick(0.02, 0.0)
    alone = time.perf_counter() - start
    print(f"{hall.name}: {seconds / 60:g} simulated minutes, {len(hour['visitors'])} people, "
          f"{len(hour['greetings'])} greetings")
    print(f"served by builtin:default: {served:7.1f} s wall ({served * 3600 / seconds:6.1f} s per simulated hour; "
          "target <= 120)")
    print(f"pedestrians alone:         {alone:7.1f} s wall ({alone * 3600 / seconds:6.1f} s per simulated hour)")
    print(f"ratio service/pedestrians: {served / alone:.1f}")


if __name__ == "__main__":
    main()
