"""A recording placed on a hall's floor: every recorded person's track, where and how they walked at any time.

A hall file's ``[recording]`` table (docs/hall-files.md) names a recording
(:mod:`pepper_mj.hall.recordings`) and where it lies on the hall's floor: a
recorded point p lands at ``origin`` + p turned by ``rotation_deg``. The
tracks are kept as the recording's points and interpolated linearly between
them (position, walking speed, and facing through its unit vector), so a
recorded person moves exactly as recorded, at the hall's own ticks. With
``loop`` the recording starts again when it ends; without it, nobody recorded
is in the hall after its last frame.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pepper_mj.hall.recordings import Recording
from pepper_mj.hall.visitors import Point


@dataclass(frozen=True)
class Passing:
    """Everyone recorded at one instant, on the hall's floor: one entry each, in the recording's order."""

    track: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    """Radians on the floor (0 = +x): their walking direction, held while they stand."""
    speed_mps: np.ndarray
    stature_m: np.ndarray
    before: np.ndarray
    after: np.ndarray
    """The recording's points each lies between (:class:`Replay`'s arrays)."""

    def __len__(self) -> int:
        return len(self.track)


@dataclass(frozen=True, eq=False)
class Replay:
    """A recording's tracks on a hall's floor (points in floor metres, times in the recording's seconds)."""

    file: Path
    format: str
    frames_per_s: float
    origin: Point
    rotation_deg: float
    loop: bool
    tracks: np.ndarray
    """Each track's id in the recording, in order of its first frame."""
    bounds: np.ndarray
    """Each track's rows of the point arrays: ``bounds[i]`` to ``bounds[i + 1]``."""
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    cos: np.ndarray
    sin: np.ndarray
    speed: np.ndarray
    stature_m: np.ndarray
    """Each track's person's stature (drawn by the recording's reader)."""

    def track_of(self, rows: np.ndarray) -> np.ndarray:
        """Which track (an index into ``tracks``) each of the points ``rows`` belongs to."""
        return np.searchsorted(self.bounds, rows, side="right") - 1

    @classmethod
    def place(cls, recording: Recording, origin: Point, rotation_deg: float, loop: bool) -> Replay:
        rows = recording.rows  # by person, then frame (the reader's order)
        a = math.radians(rotation_deg)
        c, s = math.cos(a), math.sin(a)
        _, starts, counts = np.unique(rows["id"], return_index=True, return_counts=True)
        by_start = np.argsort(rows["time_s"][starts], kind="stable")  # tracks in order of their first frame
        starts, counts = starts[by_start], counts[by_start]
        order = np.concatenate([np.arange(b, b + n) for b, n in zip(starts, counts, strict=True)])
        x, y, facing = rows["x"][order], rows["y"][order], rows["facing_rad"][order] + a
        tracks = rows["id"][starts].astype(np.int64)
        return cls(recording.source, recording.format, recording.frames_per_s, origin, rotation_deg, loop, tracks,
                   np.r_[0, np.cumsum(counts)], rows["time_s"][order], origin[0] + c * x - s * y,
                   origin[1] + s * x + c * y, np.cos(facing), np.sin(facing),
                   np.hypot(rows["vx"][order], rows["vy"][order]),
                   np.array([recording.stature_m[int(p)] for p in tracks]))

    @property
    def period_s(self) -> float:
        """How long the recording lasts (its last frame, and one frame more)."""
        return float(self.t.max()) + 1.0 / self.frames_per_s

    def time_in_recording(self, time_s: float) -> float | None:
        """The recording's time at the hall's ``time_s`` (looped, or None past its end)."""
        if self.loop:
            return time_s % self.period_s
        return time_s if time_s < self.period_s else None

    def at(self, time_s: float) -> Passing:
        """Everyone recorded whose track spans the recording's ``time_s``."""
        lo, hi = self.bounds[:-1], self.bounds[1:]
        present = np.flatnonzero((self.t[lo] <= time_s) & (self.t[hi - 1] >= time_s))
        lo, hi = lo[present], hi[present]
        # one search for all: each track's times shifted by its index times the whole recording's span
        k = np.minimum(np.searchsorted(self._key, present * self._span + time_s, side="right"), hi - 1)
        j = np.maximum(k - 1, lo)
        span = self.t[k] - self.t[j]
        w = np.clip(np.divide(time_s - self.t[j], span, out=np.zeros(len(k)), where=span > 0), 0.0, 1.0)

        def lerp(values: np.ndarray) -> np.ndarray:
            return values[j] + w * (values[k] - values[j])

        return Passing(self.tracks[present], lerp(self.x), lerp(self.y), np.arctan2(lerp(self.sin), lerp(self.cos)),
                       lerp(self.speed), self.stature_m[present], j, k)

    @property
    def _span(self) -> float:
        return float(self.t.max() - self.t.min()) + 1.0

    @functools.cached_property
    def _key(self) -> np.ndarray:
        """Every point's time, shifted by its track's index times :attr:`_span`: sorted, track after track."""
        return self.t + self.track_of(np.arange(len(self.t))) * self._span
