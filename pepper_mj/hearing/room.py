"""The room around the robot: a shoebox with a reverberation time and a background noise, or the free field.

The early sound (the direct path and the six first-order reflections) comes
from pyroomacoustics' image-source model, exact for every microphone at every
buffer. The later reverberation is the diffuse tail of statistical room
acoustics (Kuttruff, *Room Acoustics*, ch. 5): after the mean free path its
energy decays at the rate the RT60 gives, with Sabine's room constant setting
how much of it there is. A full image-source model at the order an RT60 of 1 s
needs (about 80) takes half a second per response; the tests check the tail's
energy against it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from pepper_mj import settings

SPEED_OF_SOUND_M_S = 343.0
WALL_CLEARANCE_M = 0.3
"""How far from a wall the robot and every source must stay (a person is not inside a wall)."""


@dataclass(frozen=True)
class Room:
    """A shoebox room in the robot's start frame (walls along x and y), or the free field (no ``size_m``).

    ``robot_m`` is where the robot stands, from the room's corner (default: its centre); ``noise_db``
    is the background's level (dB(A), diffuse).
    """

    size_m: tuple[float, float, float] | None = settings.knob(None, low=1.5, high=100.0)
    rt60_s: float = settings.knob(0.0, low=0.0, high=3.0)
    noise_db: float = settings.knob(35.0, low=0.0, high=90.0)
    robot_m: tuple[float, float] | None = settings.knob(None, low=0.0, high=100.0)

    def __post_init__(self) -> None:
        settings.check(self)
        if self.size_m is None:
            if self.rt60_s:
                raise ValueError("Room.rt60_s: the free field does not reverberate; give size_m for a room")
            if self.robot_m is not None:
                raise ValueError("Room.robot_m places the robot in a room: give size_m too")
            return
        if self.rt60_s <= 0.0:
            raise ValueError("Room.rt60_s must be above 0 in a room (walls that absorb everything are the free field)")
        x, y = self.origin[:2]
        if not (WALL_CLEARANCE_M <= x <= self.size_m[0] - WALL_CLEARANCE_M
                and WALL_CLEARANCE_M <= y <= self.size_m[1] - WALL_CLEARANCE_M):
            raise ValueError(f"Room.robot_m {self.robot_m} puts the robot within {WALL_CLEARANCE_M} m of a wall of a "
                             f"{self.size_m[0]:g} x {self.size_m[1]:g} m room")
        if self.absorption >= 1.0:
            raise ValueError(f"Room.rt60_s {self.rt60_s:g} s is shorter than a {self._size_text} room can reverberate "
                             "(its walls would absorb more than everything)")

    @property
    def free_field(self) -> bool:
        return self.size_m is None

    @property
    def _size_text(self) -> str:
        return " x ".join(f"{v:g}" for v in self.size_m or ())

    @property
    def origin(self) -> np.ndarray:
        """The robot's start frame origin in room coordinates (the floor at the robot's axis)."""
        if self.size_m is None:
            return np.zeros(3)
        if self.robot_m is None:
            return np.array([self.size_m[0] / 2, self.size_m[1] / 2, 0.0])
        return np.array([self.robot_m[0], self.robot_m[1], 0.0])

    def holds(self, azimuth_deg: float, distance_m: float) -> bool:
        """Whether the room holds, clear of its walls, what stands ``distance_m`` away at ``azimuth_deg``
        from the robot's start heading (left +)."""
        if self.size_m is None:
            return True
        angle = math.radians(azimuth_deg)
        x, y = self.origin[:2] + distance_m * np.array([math.cos(angle), math.sin(angle)])
        return (WALL_CLEARANCE_M <= x <= self.size_m[0] - WALL_CLEARANCE_M
                and WALL_CLEARANCE_M <= y <= self.size_m[1] - WALL_CLEARANCE_M)

    # -- statistical acoustics ------------------------------------------------------------
    @cached_property
    def absorption(self) -> float:
        """The walls' mean energy absorption, by Sabine's formula from the RT60 (pyroomacoustics'
        ``inverse_sabine``)."""
        if self.size_m is None:
            return 1.0
        volume, surface = self.volume_m3, self.surface_m2
        return 24.0 * math.log(10.0) * volume / (SPEED_OF_SOUND_M_S * surface * self.rt60_s)

    @property
    def volume_m3(self) -> float:
        return float(np.prod(self.size_m)) if self.size_m else math.inf

    @property
    def surface_m2(self) -> float:
        if self.size_m is None:
            return math.inf
        x, y, z = self.size_m
        return 2.0 * (x * y + y * z + x * z)

    @property
    def mean_free_path_s(self) -> float:
        """The mean time between reflections, 4V / (S c): when the diffuse tail takes over."""
        return 4.0 * self.volume_m3 / (self.surface_m2 * SPEED_OF_SOUND_M_S)

    @property
    def tail_energy(self) -> float:
        """Energy of the diffuse tail after the first reflections, in impulse-response units where
        the direct sound at r metres is 1/(4 pi r): 1/(pi R) for Sabine's room constant
        R = S a / (1 - a), less what decays within the mean free path (the first reflections)."""
        if self.size_m is None:
            return 0.0
        a = self.absorption
        room_constant = self.surface_m2 * a / (1.0 - a)
        return math.exp(-13.8155 * self.mean_free_path_s / self.rt60_s) / (math.pi * room_constant)

    # -- the image sources of pyroomacoustics -------------------------------------------
    def images(self, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The direct source and its first-order images (robot start frame, one per row) with their
        amplitude factors (the walls' reflection); the free field has the source alone."""
        source = np.asarray(source, dtype=float)
        if self.size_m is None:
            return source[None, :], np.ones(1)
        import pyroomacoustics as pra

        room = pra.ShoeBox(list(self.size_m), fs=16000, materials=pra.Material(self.absorption), max_order=1)
        room.add_source(source + self.origin)
        room.add_microphone(np.asarray(self.origin + [0.0, 0.0, 1.0])[:, None])
        room.image_source_model()
        images = room.sources[0]
        return images.images.T - self.origin, images.damping[0].copy()
