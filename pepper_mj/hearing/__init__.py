"""Acoustic hearing: Pepper's four head microphones in a room, and a localiser that works on their signals.

:class:`~pepper_mj.hearing.room.Room` is the shoebox (or free field) a scene
stands in; :class:`~pepper_mj.hearing.localizer.AcousticLocalizer` simulates
each audio buffer and locates it with SRP-PHAT
(:mod:`pepper_mj.hearing.srp`). The MuJoCo world and the virtual Pepper use it
when their hearing is ``"acoustic"``; ``"model"`` keeps
:class:`pepper_mj.sensors.SoundLocalizer`'s drawn errors.
"""

from pepper_mj.hearing.localizer import AcousticLocalizer, AcousticModel
from pepper_mj.hearing.room import Room

HEARINGS = ("model", "acoustic")

__all__ = ["HEARINGS", "AcousticLocalizer", "AcousticModel", "Room"]
