"""Make pepper_mj/hearing/held_errors.json: the held bearing's error under acoustic hearing, by room and
by the caller's bearing, for the panorama to draw from (pepper_mj.hearing.calibration).

For each room (the free field at 35 dB(A); a 12 x 10 x 3 m room at RT60 0.3, 0.6 and 1.0 s and
45 dB(A)) and each 30-degree bin of bearing from the robot's heading, --scenes callers (bearing
uniform in the bin, 1-4 m away, mouth 1.0-1.7 m high, the robot still at its home pose) call for
one second; the error of the bearing the state holds at the end (the readings fused, as the MuJoCo
world and the robot do) is recorded, and its 21 quantiles (0, 5, ..., 100 %) written with the
command, commit, date and machine.

    .venv/bin/python scripts/calibrate_hearing.py [--scenes 200]
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
from common import machine  # noqa: E402

from pepper_mj import pepper  # noqa: E402
from pepper_mj.hearing import Room  # noqa: E402
from pepper_mj.hearing.calibration import BIN_DEG, TABLE  # noqa: E402
from pepper_mj.worlds.pepper_sim import PepperSim
from pepper_mj.worlds.sim_config import SimConfig  # noqa: E402

ROOMS = {
    "free-field": Room(noise_db=35.0),
    "rt60-0.3": Room((12.0, 10.0, 3.0), rt60_s=0.3, noise_db=45.0),
    "rt60-0.6": Room((12.0, 10.0, 3.0), rt60_s=0.6, noise_db=45.0),
    "rt60-1.0": Room((12.0, 10.0, 3.0), rt60_s=1.0, noise_db=45.0),
}


def held_errors(room: Room, scenes: int, seed: int) -> list[list[float]]:
    sim = PepperSim(SimConfig(hearing="acoustic"))
    mujoco.mj_forward(sim.model, sim.data)
    localizer, head = sim.localizer, sim.ears(None).head
    rng = np.random.default_rng(seed)
    bins = []
    for k in range(int(360 / BIN_DEG)):
        errors = []
        for _ in range(scenes):
            azimuth = -180.0 + BIN_DEG * (k + rng.random())
            distance, height = rng.uniform(1.0, 4.0), rng.uniform(1.0, 1.7)
            source = np.array([distance * math.cos(math.radians(azimuth)), distance * math.sin(math.radians(azimuth)),
                               height])
            localizer.reset(np.random.default_rng(rng.integers(2**63)), room=room)
            ears = sim.ears(source)
            t = 0.0
            while t <= localizer.sound.speech_s + localizer.sound.period_s:
                localizer.update(t, ears)
                t += localizer.sound.period_s
            held = localizer.hold.world_bearing_deg()
            truth = math.degrees(math.atan2(source[1] - head[1], source[0] - head[0]))
            errors.append(180.0 if held is None else pepper.wrap_deg(held - truth))
        bins.append([float(q) for q in np.quantile(errors, np.linspace(0.0, 1.0, 21))])
    return bins


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", type=int, default=200, help="callers per room and bin (default 200)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip() or None
    rooms = {}
    for name, room in tqdm(ROOMS.items(), desc="rooms"):
        rooms[name] = {"room": {"size_m": room.size_m, "rt60_s": room.rt60_s, "noise_db": room.noise_db},
                       "quantiles_deg": held_errors(room, args.scenes, args.seed)}
    provenance = {"command": f"python scripts/calibrate_hearing.py --scenes {args.scenes} --seed {args.seed}",
                  "commit": commit, "date": datetime.date.today().isoformat(),
                  "machine": machine(),
                  "bins": f"{BIN_DEG:g}-degree bins of the caller's bearing from the heading, from -180",
                  "quantiles": "21 levels, 0 to 1"}
    TABLE.write_text(json.dumps({"provenance": provenance, "rooms": rooms}, indent=1) + "\n")
    for name, entry in rooms.items():
        spread = [q[15] - q[5] for q in entry["quantiles_deg"]]  # 75 % - 25 %
        print(f"{name}: interquartile range of the held error {min(spread):.1f}..{max(spread):.1f} deg over the bins")


if __name__ == "__main__":
    main()
