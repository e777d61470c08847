"""``pepper-mj hearing``: how acoustic hearing localises one caller in a room, bearing by bearing,
beside what Pepper's documentation gives for ALSoundLocalization.

Each caller is a scene of their own: a bearing drawn within its 30 deg bin of the robot's front,
1-4 m away, the mouth 1.0-1.7 m high, calling for ``--call-s`` while the robot stands at its home
pose. Every buffer of the call counts: a reading (its bearing error in the head frame; a front/back
confusion when it is more than 30 deg off and nearer the mirror bearing), or a drop-out (no reading,
or one the state discards as the robot's own noise, from far below the head).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from pepper_mj import pepper, settings
from pepper_mj.arguments import positive_int, room, seed
from pepper_mj.checks import shown
from pepper_mj.files import FolderLock, atomic_write_text, check_output, check_unlocked, staged_folder
from pepper_mj.hearing import AcousticModel, Room
from pepper_mj.observation import from_own_body
from pepper_mj.worlds.sim_config import SimConfig

BINS_DEG = tuple(range(-180, 180, 30))
"""Each bin's lower edge (the caller's bearing from the robot's front, left +)."""
FRONT_DEG = 120.0
"""ALSoundLocalization is documented as unreliable beyond this far from the front."""
CONFUSION_DEG = 30.0
DISTANCE_M = (1.0, 4.0)
MOUTH_M = (1.0, 1.7)
PEPPER_DOCUMENTED = {"mean_error_deg": 10.0, "theoretical_error_deg": 7.0, "reliable_within_deg": FRONT_DEG,
                     "above_background_db": 3.0, "sources_at_once": 1}
"""ALSoundLocalization on Pepper, as Aldebaran documents it (docs/hearing.md)."""


def add_hearing_command(sub) -> None:
    command = sub.add_parser(
        "hearing",
        help="how acoustic hearing localises a caller in a room, per 30 deg bin, beside Pepper's documented figures",
        description="Place callers all round the MuJoCo Pepper in ROOM (each its own scene: a bearing within "
        "every 30 deg bin, 1-4 m away, the mouth 1.0-1.7 m high), let each call for --call-s, and tabulate per "
        "bin the mean, median and p90 bearing error of the readings, front/back confusions and drop-outs, "
        "beside ALSoundLocalization's documented figures (about 10 deg on average, unreliable beyond 120 deg "
        "from the front). Writes FILE (its \"summary\": mean_error_front_deg, mean_error_back_deg, "
        "front_back_confusions, dropouts, sources) and, with --out, DIR/error_by_bearing.png and DIR/rates.png.",
    )
    command.add_argument("--room", type=room, required=True, metavar="KEYS",
                         help="the room, as a scene file's [scene.room] keys, e.g. "
                         "'size_m = [12, 10, 3], rt60_s = 0.6, noise_db = 45' (the free field: 'noise_db = 45')")
    command.add_argument("--json", type=Path, required=True, metavar="FILE", help="where the figures go")
    command.add_argument("--out", type=Path, metavar="DIR", help="a folder for the plots")
    command.add_argument("--callers", type=positive_int, default=60, metavar="N", help="callers per bin (default 60)")
    command.add_argument("--call-s", type=float, default=1.0, metavar="S", help="how long each calls (default 1 s)")
    command.add_argument("--seed", type=seed, default=0, help="default 0")
    command.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    command.set_defaults(func=hearing_command)


def hearing_command(args: argparse.Namespace) -> int:
    check_output(args.json, "--json")
    if args.out is not None:
        check_output(args.out, "--out", folder=True)
        check_unlocked(args.out)
    if not 0.0 < args.call_s <= 10.0:
        raise ValueError(f"--call-s: expected a call of more than 0 and at most 10 s, got {args.call_s:g}")
    result = measure(args.room, args.callers, args.call_s, args.seed, progress=not args.no_progress)
    result["command"] = (f"pepper-mj hearing --room '{result['room']}' --callers {args.callers} "
                         f"--call-s {args.call_s:g} --seed {args.seed}")
    if args.out is not None:
        with FolderLock(args.out), staged_folder(args.out) as folder:
            plots(result, folder)
    atomic_write_text(args.json, json.dumps(result, indent=1) + "\n")
    s = result["summary"]
    print(f"mean error {s['mean_error_front_deg']:.1f} deg within {FRONT_DEG:g} deg of the front, "
          f"{s['mean_error_back_deg']:.1f} deg beyond (Pepper's documented: about "
          f"{PEPPER_DOCUMENTED['mean_error_deg']:g}); front/back confusions {100 * s['front_back_confusions']:.1f} %, "
          f"drop-outs {100 * s['dropouts']:.1f} %; wrote {shown(args.json)}")
    return 0


def _room_keys(r: Room) -> str:
    """The room as ``--room`` takes it."""
    return ", ".join(f"{k} = {json.dumps(v)}" for k, v in settings.to_table(r).items() if v is not None)


def measure(where: Room, callers: int, call_s: float, seed: int, progress: bool = False,
            model: AcousticModel | None = None) -> dict[str, Any]:
    """The figures of ``callers`` callers per bin in ``where`` (the report's JSON, without its command)."""
    import mujoco

    from pepper_mj.worlds.mujoco import PepperSim  # MuJoCo's world, loaded where it is used

    sim = PepperSim(SimConfig(hearing="acoustic", acoustic=model or AcousticModel(), room=where))
    mujoco.mj_forward(sim.model, sim.data)
    localizer = sim.localizer
    rng = np.random.default_rng(seed)
    centre = sim.ears(None).mics.mean(axis=0)
    period = localizer.sound.period_s
    buffers = max(1, math.ceil(call_s / period))
    bins, errors_by_bin = [], []
    with tqdm(total=len(BINS_DEG) * callers, desc="callers", disable=not progress) as bar:
        for low in BINS_DEG:
            errors, confusions, dropouts = [], 0, 0
            for _ in range(callers):
                source = _caller(rng, low, where)
                localizer.reset(np.random.default_rng(rng.integers(2**32)), room=where)
                truth = math.degrees(math.atan2(source[1] - centre[1], source[0] - centre[0]))
                for b in range(buffers):
                    reading = localizer.listen(b * period, sim.ears(source))
                    if reading is None or from_own_body(reading.elevation_deg):
                        dropouts += 1
                        continue
                    error = pepper.wrap_deg(reading.azimuth_deg - truth)
                    mirror = pepper.wrap_deg(reading.azimuth_deg - (180.0 - truth))
                    confusions += abs(error) > CONFUSION_DEG and abs(mirror) < abs(error)
                    errors.append(abs(error))
                bar.update()
            bins.append(_bin(low, errors, confusions, dropouts, callers * buffers))
            errors_by_bin.append(errors)
    sources = localizer.voices.sources if localizer.voices is not None else ("speech-shaped noise",)
    return {"room": _room_keys(where), "callers_per_bin": callers, "call_s": call_s, "buffers_per_call": buffers,
            "seed": seed, "summary": _summary(bins, errors_by_bin, sources), "bins": bins,
            "pepper_documented": PEPPER_DOCUMENTED}


def _caller(rng: np.random.Generator, low_deg: float, where: Room) -> np.ndarray:
    """A mouth within the bin, 1-4 m from the robot's axis, inside the room (the robot's frame at its home
    pose: x ahead, y left, z up from the floor)."""
    for _ in range(1000):
        bearing, distance = rng.uniform(low_deg, low_deg + 30.0), rng.uniform(*DISTANCE_M)
        if where.holds(bearing, distance):
            a = math.radians(bearing)
            return np.array([distance * math.cos(a), distance * math.sin(a), rng.uniform(*MOUTH_M)])
    raise ValueError(f"--room: holds no caller 1-4 m away between {low_deg:g} and {low_deg + 30:g} deg; "
                     "give a larger room or move robot_m")


def _bin(low: float, errors: list[float], confusions: int, dropouts: int, buffers: int) -> dict[str, Any]:
    e = np.asarray(errors)
    return {"from_deg": low, "to_deg": low + 30.0, "readings": len(errors), "buffers": buffers,
            "mean_error_deg": float(e.mean()) if e.size else None,
            "median_error_deg": float(np.median(e)) if e.size else None,
            "p90_error_deg": float(np.percentile(e, 90)) if e.size else None,
            "front_back_confusions": confusions / max(len(errors), 1), "dropouts": dropouts / buffers}


def _summary(bins: list[dict[str, Any]], errors_by_bin: list[list[float]], sources: tuple[str, ...]) -> dict[str, Any]:
    def mean_where(front: bool) -> float | None:
        chosen = [e for b, errors in zip(bins, errors_by_bin, strict=True)
                  if (max(abs(b["from_deg"]), abs(b["to_deg"])) <= FRONT_DEG) == front for e in errors]
        return float(np.mean(chosen)) if chosen else None

    readings = sum(b["readings"] for b in bins)
    return {"mean_error_front_deg": mean_where(True), "mean_error_back_deg": mean_where(False),
            "front_back_confusions": sum(b["front_back_confusions"] * b["readings"] for b in bins) / max(readings, 1),
            "dropouts": sum(b["dropouts"] * b["buffers"] for b in bins) / sum(b["buffers"] for b in bins),
            "sources": list(sources)}


def plots(result: dict[str, Any], out: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    bins = result["bins"]
    x = np.array([b["from_deg"] + 15.0 for b in bins])
    fig = Figure(figsize=(10, 4), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for i, (key, label) in enumerate((("mean_error_deg", "mean"), ("median_error_deg", "median"),
                                      ("p90_error_deg", "p90"))):
        ax.bar(x + (i - 1) * 8.0, [b[key] if b[key] is not None else np.nan for b in bins], 8.0, label=label)
    ax.axhline(PEPPER_DOCUMENTED["mean_error_deg"], color="k", linestyle="--", label="Pepper, documented (~10 deg)")
    ax.axhline(PEPPER_DOCUMENTED["theoretical_error_deg"], color="grey", linestyle=":",
               label="Pepper, documented in theory (~7 deg)")
    for edge in (-FRONT_DEG, FRONT_DEG):
        ax.axvline(edge, color="r", alpha=0.4)
    ax.set_xlabel("caller's bearing from the robot's front (deg, left +); red: 120 deg, beyond which Pepper's "
                  "is unreliable")
    ax.set_ylabel("|bearing error| (deg)")
    ax.set_title(f"acoustic hearing: {result['room']}", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "error_by_bearing.png")
    fig = Figure(figsize=(10, 3.5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.bar(x - 5.0, [100 * b["front_back_confusions"] for b in bins], 10.0, label="front/back confusions (of readings)")
    ax.bar(x + 5.0, [100 * b["dropouts"] for b in bins], 10.0, label="drop-outs (of buffers)")
    ax.set_xlabel("caller's bearing from the robot's front (deg, left +)")
    ax.set_ylabel("%")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "rates.png")
