"""The flags several ``pepper-mj`` commands share, and what they turn into: numbers checked as
they are parsed, the engine, the rows of an evaluation (``--scenes``, ``--family``) and the world
options (``--sampler``, ``--literal-d``, ``--keep-waiting``, ``--hearing``, ``--room``)."""

from __future__ import annotations

import argparse
import os
import tomllib
from dataclasses import replace
from pathlib import Path
from typing import Any

from pepper_mj.checks import MAX_DEPTH, check_magnitudes, number
from pepper_mj.engines import ENGINES, Engine, make_engine
from pepper_mj.hearing import HEARINGS, Room
from pepper_mj.scenes.cases import Case, family_cases
from pepper_mj.scenes.scene_files import check_world_room, load_scene_file
from pepper_mj.settings import from_table
from pepper_mj.worlds import WorldSpec, world_classes
from pepper_mj.worlds.options import SAMPLERS, WorldOptions

MAX_SEED = 2**63 - 1  # what torch and numpy take as a seed
MAX_EPISODES = 10_000_000
SCENES_HELP = ("a scene file (docs/scene-files.md) or the name of a bundled one: lobby, harder, "
               "sensor-sweeps, close-range, paper")


def _parsed(text: str, kind: type, expected: str, **bounds: float) -> Any:
    """``text`` read as a ``kind`` that passes the one number check (:func:`pepper_mj.checks.number`)
    within ``bounds``, or an argparse error saying what was expected (nan is outside every range)."""
    try:
        return number(kind(text), "", integer=kind is int, **bounds)
    except ValueError:  # not a number, or outside the bounds
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None


def positive_int(text: str) -> int:
    return _parsed(text, int, "a positive integer", low=1)


def seed(text: str) -> int:
    return _parsed(text, int, "a seed in 0..2**63-1", low=0, high=MAX_SEED)


MAX_SECONDS = 1e8  # three years: any longer run is a typing mistake (and past what a timer can hold)
MAX_HOURS = 1000.0
MIN_HOURS = 0.001
"""3.6 simulated seconds: a hall run shorter than that holds no arrival and no figure."""


def seconds(text: str) -> float:
    """A duration in seconds: above 0 (a run without an end leaves the flag out), at most ``MAX_SECONDS``."""
    return _parsed(text, float, f"seconds above 0 and at most {MAX_SECONDS:g} (leave the flag out for no end)",
                   above=0.0, high=MAX_SECONDS)


def hours(text: str) -> float:
    """Simulated hours of a hall: at least ``MIN_HOURS``, at most ``MAX_HOURS``."""
    return _parsed(text, float, f"hours within {MIN_HOURS:g}..{MAX_HOURS:g}", low=MIN_HOURS, high=MAX_HOURS)


def rate(text: str) -> float:
    """A positive, finite rate (per second)."""
    return _parsed(text, float, "a rate above 0 and at most 1000", above=0.0, high=1000.0)


def episodes(text: str) -> int:
    return _parsed(text, int, f"a positive integer of at most {MAX_EPISODES:,} episodes", low=1, high=MAX_EPISODES)


def engine_arguments(parser: argparse.ArgumentParser, default: str) -> None:
    parser.add_argument("--engine", choices=ENGINES, default=default,
                        help=f"where the work runs: here (serial), a process pool (local) or Ray (ray); "
                        f"default {default} (docs/cluster.md)")
    parser.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1, metavar="N",
                        help="processes or Ray CPUs (default: this machine's cores)")
    parser.add_argument("--address", metavar="ADDR",
                        help="with --engine ray: join the cluster at HOST:PORT (default: start a local Ray)")


def engine(args: argparse.Namespace) -> Engine:
    """The engine the flags ask for; checked (Ray installed, the cluster reachable) before any work."""
    return make_engine(args.engine, args.workers, args.address)


def scene_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=Path, metavar="FILE",
                        help=SCENES_HELP + ": its families instead of the paper's five scenarios")
    parser.add_argument("--family", action="append", metavar="NAME",
                        help="only this family of --scenes (repeat for more; default all)")


def cases(args: argparse.Namespace) -> list[Case] | None:
    """The rows ``--scenes`` and ``--family`` ask for (None: the paper's scenarios); the file is
    read once, and refused as a whole if anything in it is wrong (a ``--room`` that does not hold
    its people too)."""
    if args.scenes is None:
        if args.family:
            raise ValueError("--family picks families of a scene file: give --scenes too")
        return None
    families = load_scene_file(args.scenes, args.family)
    if getattr(args, "room", None) is not None:
        check_world_room(families, args.room)
    return family_cases(families)


def world_arguments(parser: argparse.ArgumentParser) -> None:
    """The world options (:class:`~pepper_mj.worlds.options.WorldOptions`) as flags."""
    parser.add_argument("--sampler", choices=SAMPLERS, default="project",
                        help="how the panorama draws the paper's scenarios: the project's figures (default), or the "
                        "paper's rules of Section III.C taken literally and independently "
                        "(docs/paper-interpretation.md)")
    parser.add_argument("--literal-d", type=float, nargs=2, metavar=("LOW", "HIGH"),
                        help="with --sampler paper-literal: its range of the sonar state d (default 0 1)")
    parser.add_argument("--keep-waiting", action="store_true",
                        help="judge waiting as the robot does: a rightful WAIT (watching a far face, or nothing there) "
                        "never ends the episode, which succeeds if the robot is still rightly waiting when time runs "
                        "out. The paper ends the episode at that WAIT; a policy with memory can pass there and still "
                        "drift off a person it was watching")
    hearing_arguments(parser)


def hearing_arguments(parser: argparse.ArgumentParser, room_default: str = "the free field") -> None:
    """``--hearing`` and ``--room``: how the MuJoCo world (and the virtual Pepper) localises sound."""
    parser.add_argument("--hearing", choices=HEARINGS, default="model",
                        help="how the MuJoCo world localises sound: each reading's error drawn from a model (default), "
                        "or acoustic: Pepper's four microphones simulated in a room and located by SRP-PHAT "
                        "(docs/hearing.md)")
    parser.add_argument("--room", type=room, metavar="KEYS",
                        help="with --hearing acoustic: the room of scenes that name none, as a scene file's "
                        "[scene.room] keys, e.g. 'size_m = [10, 8, 3], rt60_s = 0.6, noise_db = 45' (default: "
                        f"{room_default})")


def room(text: str) -> Room:
    """A room from ``[scene.room]`` keys written inline (``size_m = [8, 6, 3], rt60_s = 0.6``)."""
    try:
        table = tomllib.loads(f"room = {{{text}}}")["room"]
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        reason = exc if isinstance(exc, tomllib.TOMLDecodeError) else f"nests deeper than {MAX_DEPTH} levels"
        raise argparse.ArgumentTypeError(f"expected keys like 'size_m = [8, 6, 3], rt60_s = 0.6', got {text!r} "
                                         f"({reason})") from None
    try:
        check_magnitudes(table, "")
        return from_table(Room, table)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--room: {exc}") from None


def world(args: argparse.Namespace, name: str, base: Any = None) -> WorldSpec:
    """The world called ``name`` as the flags ask for it: their options, ``--literal-d`` in its
    sampler's config and ``--room`` in its robot's, on ``base`` (a config of that world; None: the
    defaults)."""
    options = WorldOptions(keep_waiting=args.keep_waiting, sampler=args.sampler, hearing=args.hearing)
    config = base if base is not None else world_classes(name)[1]()
    if args.literal_d is not None:
        low, high = args.literal_d
        if args.sampler != "paper-literal":
            raise ValueError("--literal-d is the paper-literal sampler's range of d: give --sampler paper-literal too")
        if not 0.0 <= low <= high <= 1.0:
            raise ValueError(f"--literal-d needs 0 <= LOW <= HIGH <= 1, got {low:g} {high:g}")
        config = replace(config, sampler=replace(config.sampler, literal_d=(low, high)))
    if args.room is not None:
        if args.hearing != "acoustic":
            raise ValueError("--room is where acoustic hearing listens: give --hearing acoustic too")
        if not hasattr(config, "sim"):
            raise ValueError(f"--room is where Pepper's simulated microphones listen, in the MuJoCo world; the "
                             f"{name} world hears the paper's exact bearings")
        config = replace(config, sim=replace(config.sim, room=args.room))
    return WorldSpec(name, config, options)


def hearing_world(args: argparse.Namespace, base: Any = None) -> WorldSpec:
    """The MuJoCo world as ``--hearing`` and ``--room`` ask for it (``robot serve``, ``hall``), on
    ``base`` (a MuJoCo config: a hall's world)."""
    args.keep_waiting, args.sampler, args.literal_d = False, "project", None
    return world(args, "mujoco", base)
