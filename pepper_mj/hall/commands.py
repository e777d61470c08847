"""``pepper-mj hall``: a hall served for hours by a policy, measured as its owner would."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pepper_mj.arguments import engine, engine_arguments, hearing_arguments, hearing_world, hours, seed
from pepper_mj.checks import shown
from pepper_mj.files import FolderLock, atomic_write_text, check_output, check_unlocked, staged_folder
from pepper_mj.hall.hall_files import bundled_halls
from pepper_mj.hall.halls import load_hall
from pepper_mj.hall.report import report_md, timeline_png, video
from pepper_mj.policy import load
from pepper_mj.work import WORKER


def add_hall_command(sub) -> None:
    names = ", ".join(bundled_halls()) or "shop, corridor, museum"
    hall = sub.add_parser(
        "hall",
        help="continuous service: a hall's passers-by, visitors and callers for hours, the owner's figures",
        description="Run SPEC in a hall (a hall file, docs/hall-files.md, or a bundled one: "
        f"{names}) for H simulated hours of JuPedSim pedestrians in the MuJoCo world, each hour an independent "
        "seeded shard, and write DIR/hall.json (the summary, each hour's, every visitor's record and every "
        "greeting), DIR/report.md, DIR/timeline.png and DIR/busiest.mp4 (a top-down video of the busiest two "
        "minutes). --compare runs other policies on the same arrivals "
        "into the same report.",
    )
    hall.add_argument("--hall", required=True, metavar="FILE", help=f"a hall file or one of {names}")
    hall.add_argument("--policy", required=True, metavar="SPEC", help="checkpoint path or builtin:NAME")
    hall.add_argument("--compare", nargs="+", default=[], metavar="SPEC",
                      help="policies to run on the same arrivals, side by side (e.g. builtin:basic-awareness)")
    hall.add_argument("--hours", type=hours, default=1.0, metavar="H", help="simulated hours (default 1)")
    hall.add_argument("--seed", type=seed, default=0, help="default 0")
    hearing_arguments(hall, "the hall's own (its rt60_s, noise_db and extent)")
    hall.add_argument("--out", type=Path, default=Path("out/hall"), help="report folder (default out/hall)")
    hall.add_argument("--json", type=Path, metavar="FILE", help="write the hall JSON (DIR/hall.json) here too")
    engine_arguments(hall, "serial")
    hall.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    hall.set_defaults(func=hall_command)


def hall_command(args: argparse.Namespace) -> int:
    from pepper_mj.hall.run import run_hall  # JuPedSim (the hall extra) and mujoco
    from pepper_mj.hall.world import hall_world

    check_output(args.out, "--out", folder=True)
    check_output(args.json, "--json")
    check_unlocked(args.out)
    hall = load_hall(args.hall)  # a bad hall file fails here, in one line, before any work; read once
    world = hearing_world(args, hall_world(hall).config)
    policies = [args.policy, *args.compare]
    twice = next((spec for i, spec in enumerate(policies) if spec in policies[:i]), None)
    if twice is not None:
        raise ValueError(f"{twice} is named twice by --policy and --compare: each policy runs once")
    for spec in policies:
        WORKER.keep(load(spec))  # read once here; the serial engine's shards use these
    with engine(args) as pool:
        result, timeline = run_hall(hall, args.hall, world, policies, args.hours, args.seed, pool,
                                    not args.no_progress)
    text = json.dumps(result, indent=1) + "\n"
    if args.json is not None:
        atomic_write_text(args.json, text)
    with FolderLock(args.out), staged_folder(args.out, last=["report.md"]) as folder:
        atomic_write_text(folder / "hall.json", text)
        timeline_png(timeline, folder / "timeline.png")
        video(timeline, hall, folder / "busiest.mp4")
        atomic_write_text(folder / "report.md", report_md(result, "timeline.png", "busiest.mp4"))
    s = result["summary"]
    greeted = "-" if s["greeted_wanted"] is None else f"{100 * s['greeted_wanted']:.1f} %"
    print(f"{result['hall']}, {s['hours']:g} h: {s['wanted']} wanted the robot, {greeted} greeted; "
          f"wrote {shown(args.out / 'report.md')}")
    return 0
