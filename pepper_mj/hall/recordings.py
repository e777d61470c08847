"""Recorded pedestrians: the published trajectory formats, read into PedPy's ``TrajectoryData``.

Three formats, as the OpenTraj collection ships them:

- ``obsmat`` (BIWI/ETH, UCY): ``frame id x z y vx vz vy`` per line, metres and m/s (z unused);
- ``trajnet`` (TrajNet's resampling): ``frame id x y`` per line, metres;
- ``edinburgh-forum`` (the Informatics Forum atrium): ``TRACK.Rn=[[x y frame];...];`` lines in
  pixels of the overhead camera, :data:`FORUM_MM_PER_PIXEL` on the ground, about
  :data:`FORUM_FRAMES_PER_S` frames a second; ``Properties`` and comment lines are skipped.

Each person gets a velocity (the file's, or central differences of their positions), a facing (their
walking direction, held while they stand: below :data:`STANDING_MPS`; before their first step, the
direction of that step) and a stature drawn per person from the adult statures the halls' visitors
have; a second point of one person in one frame (a tracker's glitch) is dropped and counted. A
mistake in a file is one line: ``FILE:LINE: why``. The data are published research data,
read from where a user put them and never copied (docs/hall-files.md says where to get them).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from pepper_mj.checks import shown
from pepper_mj.hall.visitors import ADULT_STATURE_M

FORMATS = ("obsmat", "trajnet", "edinburgh-forum")
FORUM_MM_PER_PIXEL = 24.7
FORUM_FRAMES_PER_S = 9.0
FIXED_FRAME_RATE = {"edinburgh-forum": FORUM_FRAMES_PER_S}
"""The formats whose frame rate the format fixes; the others need the recording's own (``frames_per_s``)."""
JOIN_M = 0.1
"""How near a TrajNet tracklet must begin to where the one before it was heading to continue it."""
STANDING_MPS = 0.2
"""Below this speed a person stands (the data sets' README and PedPy's usual threshold)."""
_TRACK = re.compile(r"^\s*TRACK\.R(?P<id>\d+)\s*=\s*\[(?P<points>.*)\]\s*;?\s*$")


class RecordingError(ValueError):
    """A recording that cannot be read: one line naming the file and the line."""


@dataclass(frozen=True)
class Recording:
    """People as recorded: one row per person and frame, in metres and seconds from the first frame.

    ``rows`` holds columns ``id``, ``frame``, ``time_s``, ``x``, ``y``, ``vx``, ``vy`` and
    ``facing_rad``; ``stature_m`` each person's drawn stature."""

    source: Path
    format: str
    frames_per_s: float
    rows: dict[str, np.ndarray]
    stature_m: dict[int, float]
    repeated: int = 0
    """Points dropped because their person was already in that frame (the file's first is kept)."""
    joined: int = 0
    """TrajNet tracklets joined to the one before them (one person, cut into 20-frame pieces)."""

    @property
    def people(self) -> int:
        return len(self.stature_m)

    @property
    def duration_s(self) -> float:
        return float(self.rows["time_s"].max()) if self.rows["time_s"].size else 0.0

    def trajectory_data(self) -> Any:
        """The recording as PedPy's ``TrajectoryData`` (id, frame, x, y at the recording's frame rate)."""
        import pandas as pd
        import pedpy

        frame = pd.DataFrame({k: self.rows[k] for k in ("id", "frame", "x", "y")})
        return pedpy.TrajectoryData(data=frame, frame_rate=self.frames_per_s)


def read_recording(file: str | Path, format: str, frames_per_s: float | None = None, seed: int = 0) -> Recording:
    """Read ``file`` in ``format``; ``frames_per_s`` where the format does not fix it; ``seed`` draws the
    statures."""
    path = Path(file)
    if format not in FORMATS:
        raise RecordingError(f"{shown(path)}: unknown format {format!r} (use {', '.join(FORMATS)})")
    rate = FIXED_FRAME_RATE.get(format, frames_per_s)
    if rate is None or not (math.isfinite(rate) and rate > 0):
        raise RecordingError(f"{shown(path)}: a {format} recording needs its frames_per_s (a number above 0)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise RecordingError(f"{shown(path)}: cannot be read ({getattr(err, 'strerror', None) or err})") from None
    parse = _read_forum if format == "edinburgh-forum" else _read_table
    ids, frames, xs, ys, velocity = parse(path, text, format)
    if not ids:
        raise RecordingError(f"{shown(path)}: holds nobody (no {format} lines)")
    people, frames, xs, ys = np.array(ids), np.array(frames), np.array(xs, dtype=float), np.array(ys, dtype=float)
    joined = 0
    if format == "trajnet":
        people, joined = _joined(people, frames, xs, ys)
    return replace(_recording(path, format, rate, people, frames, xs, ys, velocity, seed), joined=joined)


def _read_table(path: Path, text: str, format: str) -> tuple[list, list, list, list, np.ndarray | None]:
    """obsmat or trajnet lines; the file's velocities for obsmat."""
    fields = 8 if format == "obsmat" else 4
    ids, frames, xs, ys, vel = [], [], [], [], []
    for number, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        values = _numbers(path, number, parts, fields)
        if values[0] != round(values[0]) or values[1] != round(values[1]):
            raise RecordingError(f"{shown(path)}:{number}: frame and id must be whole numbers, got {line.strip()!r}")
        frames.append(int(values[0]))
        ids.append(int(values[1]))
        if format == "obsmat":  # frame id x z y vx vz vy
            xs.append(values[2])
            ys.append(values[4])
            vel.append((values[5], values[7]))
        else:
            xs.append(values[2])
            ys.append(values[3])
    return ids, frames, xs, ys, (np.array(vel) if vel else None)


def _read_forum(path: Path, text: str, _format: str) -> tuple[list, list, list, list, None]:
    """The Forum's TRACK lines, pixels to metres."""
    scale = FORUM_MM_PER_PIXEL / 1000.0
    ids, frames, xs, ys = [], [], [], []
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if not stripped or stripped.startswith(("%", "Properties")):
            continue
        match = _TRACK.match(stripped)
        if match is None:
            raise RecordingError(f"{shown(path)}:{number}: not a TRACK.Rn=[[x y frame];...] line: {stripped[:60]!r}")
        for point in filter(None, (p.strip(" []") for p in match["points"].split(";"))):
            x, y, frame = _numbers(path, number, point.split(), 3)
            ids.append(int(match["id"]))
            frames.append(int(frame))
            xs.append(x * scale)
            ys.append(y * scale)
    return ids, frames, xs, ys, None


def _joined(ids: np.ndarray, frames: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, int]:
    """TrajNet cuts each person's track into tracklets of 20 frames under new ids: a tracklet that begins
    the frame after another ended, where that one's last step leads (within :data:`JOIN_M`, and no other
    tracklet near it), is the same person, and takes the first one's id. Returns the ids and the joins."""
    tracks = {}
    for person in np.unique(ids):
        rows = np.flatnonzero(ids == person)
        rows = rows[np.argsort(frames[rows], kind="stable")]
        step = int(np.median(np.diff(frames[rows]))) if len(rows) > 1 else 0
        ahead = (2 * xs[rows[-1]] - xs[rows[-2]], 2 * ys[rows[-1]] - ys[rows[-2]]) if len(rows) > 1 else None
        tracks[int(person)] = (rows, step, ahead)
    starting: dict[int, list[int]] = {}
    for person, (rows, _, _) in tracks.items():
        starting.setdefault(int(frames[rows[0]]), []).append(person)
    first_of = {person: person for person in tracks}
    joins = 0
    for person, (rows, step, ahead) in sorted(tracks.items(), key=lambda t: frames[t[1][0][-1]]):
        if ahead is None or step <= 0:
            continue
        near = sorted((math.dist(ahead, (xs[tracks[q][0][0]], ys[tracks[q][0][0]])), q)
                      for q in starting.get(int(frames[rows[-1]]) + step, []) if first_of[q] == q)
        if near and near[0][0] <= JOIN_M and (len(near) == 1 or near[1][0] > 3 * JOIN_M):
            first_of[near[0][1]] = first_of[person]
            joins += 1
    joined = ids.copy()
    for person, (rows, _, _) in tracks.items():
        joined[rows] = first_of[person]
    return joined, joins


def _numbers(path: Path, number: int, parts: list[str], fields: int) -> list[float]:
    if len(parts) != fields:
        raise RecordingError(f"{shown(path)}:{number}: {fields} numbers expected, found {len(parts)}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise RecordingError(f"{shown(path)}:{number}: not a number among {' '.join(parts)[:60]!r}") from None
    if not all(math.isfinite(v) and abs(v) < 1e7 for v in values):
        raise RecordingError(f"{shown(path)}:{number}: a number that is not finite or of no ordinary size")
    return values


def _recording(path: Path, format: str, rate: float, ids: np.ndarray, frames: np.ndarray, xs: np.ndarray,
               ys: np.ndarray, velocity: np.ndarray | None, seed: int) -> Recording:
    order = np.lexsort((frames, ids))  # stable: of a person's two points in one frame, the file's first
    repeated = np.r_[False, (np.diff(ids[order]) == 0) & (np.diff(frames[order]) == 0)]
    order = order[~repeated]  # a tracker's glitch (the Forum has 92 in 111 230 points): the first kept
    ids, frames, xs, ys = ids[order], frames[order], xs[order], ys[order]
    time_s = (frames - frames.min()) / rate
    if velocity is not None:
        vx, vy = velocity[order, 0], velocity[order, 1]
    else:
        vx, vy = np.zeros_like(xs), np.zeros_like(ys)
        for person in np.unique(ids):
            rows = ids == person
            if rows.sum() > 1:
                vx[rows], vy[rows] = np.gradient(xs[rows], time_s[rows]), np.gradient(ys[rows], time_s[rows])
    facing = np.zeros_like(xs)
    for person in np.unique(ids):
        rows = np.flatnonzero(ids == person)
        facing[rows] = _facing(vx[rows], vy[rows])
    rng = np.random.default_rng(seed)
    stature = {int(p): float(rng.uniform(*ADULT_STATURE_M)) for p in np.unique(ids)}
    return Recording(path, format, rate, {"id": ids, "frame": frames, "time_s": time_s, "x": xs, "y": ys,
                                          "vx": vx, "vy": vy, "facing_rad": facing}, stature,
                     int(repeated.sum()))


def _facing(vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
    """The walking direction, held while standing; before the first step, that step's direction
    (nobody who never walks faces anywhere in particular: 0)."""
    walking = np.hypot(vx, vy) >= STANDING_MPS
    if not walking.any():
        return np.zeros_like(vx)
    heading = np.arctan2(vy, vx)
    last = np.where(walking, np.arange(walking.size), -1)
    np.maximum.accumulate(last, out=last)
    first = int(np.flatnonzero(walking)[0])
    last[last < 0] = first
    return heading[last]
