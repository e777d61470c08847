"""The hearing report: how acoustic hearing localises, room by room, beside NAO's documented figures.

For an anechoic room and a 12 x 10 x 3 m room at RT60 0.3 / 0.6 / 1.0 s, each at 35, 45 and 55 dB(A)
of background, a caller (a raised voice, 68 dB at 1 m, mouth 1.6 m high) is placed all around the
robot (every 15 deg) at 1, 2, 3 and 4 m; each place is heard for three buffers, each place and seed
its own scene. It writes, into --out (default docs/hearing):

* ``error_by_azimuth.png``, ``error_by_distance.png``: the mean absolute bearing error, NAO's
  documented average (about 20 deg) and theoretical (about 10 deg) accuracy beside it;
* ``rates.png``: the front/back confusions (a reading nearer the mirror bearing than the true one,
  and more than 30 deg off), the drop-outs (buffers of speech that gave no reading) and the false
  sources while the head moves with nobody speaking (readings, and readings the state would keep);
* ``hearing.json``: every figure, with the command that made it.

    .venv/bin/python scripts/hearing_report.py [--out docs/hearing] [--seeds 2]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import mujoco
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from tqdm import tqdm

from pepper_mj import pepper
from pepper_mj.hearing import Room
from pepper_mj.observation import from_own_body
from pepper_mj.worlds.pepper_sim import PepperSim
from pepper_mj.worlds.sim_config import SimConfig

NAO_AVERAGE_ERROR_DEG = 20.0
NAO_THEORETICAL_ERROR_DEG = 10.0
ROOMS = {"anechoic": None, "RT60 0.3 s": 0.3, "RT60 0.6 s": 0.6, "RT60 1.0 s": 1.0}
NOISES_DB = (35.0, 45.0, 55.0)
AZIMUTHS = tuple(range(-180, 180, 15))
DISTANCES_M = (1.0, 2.0, 3.0, 4.0)
BUFFERS = 3


def room(rt60: float | None, noise_db: float) -> Room:
    return Room(noise_db=noise_db) if rt60 is None else Room((12.0, 10.0, 3.0), rt60_s=rt60, noise_db=noise_db)


def measure(sim: PepperSim, rt60: float | None, noise_db: float, seeds: int) -> dict:
    """The figures of one room: ``sim`` (acoustic hearing, at its home pose) hears each place."""
    localizer = sim.localizer
    centre = sim.ears(None).mics.mean(axis=0)
    errors = {(a, d): [] for a in AZIMUTHS for d in DISTANCES_M}
    confusions = dropouts = buffers = 0
    for seed in range(seeds):
        for k, (azimuth, distance) in enumerate(errors):
            localizer.reset(np.random.default_rng(1000 * seed + k), room=room(rt60, noise_db))
            source = np.array([distance * math.cos(math.radians(azimuth)), distance * math.sin(math.radians(azimuth)),
                               1.6])
            truth = math.degrees(math.atan2(source[1] - centre[1], source[0] - centre[0]))
            for b in range(BUFFERS):
                buffers += 1
                reading = localizer.listen(b * localizer.sound.period_s, sim.ears(source))
                if reading is None:
                    dropouts += 1
                    continue
                error = pepper.wrap_deg(reading.azimuth_deg - truth)
                mirror = pepper.wrap_deg(reading.azimuth_deg - (180.0 - truth))
                confusions += abs(error) > 30.0 and abs(mirror) < abs(error)
                errors[(azimuth, distance)].append(abs(error))
    false_readings = kept = motion_buffers = 0
    for seed in range(seeds * 20):
        localizer.reset(np.random.default_rng(seed))
        motion_buffers += 1
        reading = localizer.listen(0.0, sim.ears(None), head_moved=True)
        if reading is not None:
            false_readings += 1
            kept += not from_own_body(reading.elevation_deg)
    heard = sum(len(v) for v in errors.values())
    return {
        "rt60_s": rt60, "noise_db": noise_db,
        "mean_error_deg": float(np.mean([e for v in errors.values() for e in v])) if heard else None,
        "median_error_deg": float(np.median([e for v in errors.values() for e in v])) if heard else None,
        "error_by_azimuth_deg": {str(a): float(np.mean([e for d in DISTANCES_M for e in errors[(a, d)]] or [np.nan]))
                                 for a in AZIMUTHS},
        "error_by_distance_deg": {str(d): float(np.mean([e for a in AZIMUTHS for e in errors[(a, d)]] or [np.nan]))
                                  for d in DISTANCES_M},
        "front_back_confusion_rate": confusions / max(heard, 1),
        "dropout_rate": dropouts / buffers,
        "false_source_rate_while_moving": false_readings / motion_buffers,
        "false_sources_kept_rate": kept / motion_buffers,
    }


def plots(results: list[dict], out: Path) -> None:
    def figure() -> tuple[Figure, object]:
        fig = Figure(figsize=(11, 4), dpi=100)
        FigureCanvasAgg(fig)
        return fig, fig.add_subplot(1, 1, 1)

    for key, xlabel, name in (("error_by_azimuth_deg", "true azimuth (deg, head frame)", "error_by_azimuth.png"),
                              ("error_by_distance_deg", "distance (m)", "error_by_distance.png")):
        fig, ax = figure()
        for r in results:
            if r["noise_db"] != 45.0:
                continue
            xs = [float(x) for x in r[key]]
            ax.plot(xs, list(r[key].values()), marker="o", label=f"{r['label']}, 45 dB(A)")
        ax.axhline(NAO_AVERAGE_ERROR_DEG, color="k", linestyle="--", label="NAO, documented average (~20 deg)")
        ax.axhline(NAO_THEORETICAL_ERROR_DEG, color="grey", linestyle=":",
                   label="NAO, documented theoretical (~10 deg)")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("mean |bearing error| (deg)")
        ax.set_yscale("log")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / name)
    fig, ax = figure()
    labels = [f"{r['label']}\n{r['noise_db']:g} dB" for r in results]
    x = np.arange(len(results))
    for i, (key, label) in enumerate((("front_back_confusion_rate", "front/back confusions"),
                                      ("dropout_rate", "drop-outs"),
                                      ("false_source_rate_while_moving", "false sources while moving"),
                                      ("false_sources_kept_rate", "false sources the state keeps"))):
        ax.bar(x + (i - 1.5) * 0.2, [100 * r[key] for r in results], 0.2, label=label)
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylabel("% of buffers (confusions: of readings)")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "rates.png")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("docs/hearing"))
    parser.add_argument("--seeds", type=int, default=2, help="scenes per place (default 2)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    sim = PepperSim(SimConfig(hearing="acoustic"))
    mujoco.mj_forward(sim.model, sim.data)
    results = []
    for label, rt60 in tqdm(ROOMS.items(), desc="rooms"):
        for noise in NOISES_DB:
            results.append({"label": label, **measure(sim, rt60, noise, args.seeds)})
    plots(results, args.out)
    command = f"python scripts/hearing_report.py --out {args.out} --seeds {args.seeds}"
    (args.out / "hearing.json").write_text(json.dumps({"command": command, "rooms": results}, indent=2) + "\n")
    for r in results:
        print(f"{r['label']:>11} {r['noise_db']:4.0f} dB: mean error {r['mean_error_deg']:.1f} deg, front/back "
              f"{100 * r['front_back_confusion_rate']:.1f} %, drop-outs {100 * r['dropout_rate']:.1f} %, false sources "
              f"while moving {100 * r['false_source_rate_while_moving']:.0f} % (kept "
              f"{100 * r['false_sources_kept_rate']:.0f} %)")


if __name__ == "__main__":
    main()
