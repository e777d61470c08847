"""The hall's report: the owner's figures per run and per hour, the policies side by side, and a
timeline of the busiest ten minutes (who was how far from Pepper, what the robot did)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from pepper_mj.hall.hall_files import Hall
from pepper_mj.hall.timeline import busiest_window
from pepper_mj.hall.visitors import WANTING, Kind

VIDEO_S = 120.0
"""The video shows the busiest two minutes, four times faster than they were."""
VIDEO_SPEEDUP = 4.0
KIND_COLOURS = {Kind.PASSER_BY: "0.6", Kind.VISITOR: "tab:blue", Kind.CHILD: "tab:cyan", Kind.CALLER: "tab:red",
                Kind.SEATED: "tab:green", Kind.RECORDED: "tab:purple"}
ROWS = (
    ("wanted", "wanted the robot", "{:d}"),
    ("greeted_wanted", "of them greeted", "{:.1%}"),
    ("wait_p50_s", "wait to greeting, median (s)", "{:.1f}"),
    ("wait_p90_s", "wait to greeting, p90 (s)", "{:.1f}"),
    ("response_p50_s", "of it the robot free, median (s)", "{:.1f}"),
    ("response_p90_s", "of it the robot free, p90 (s)", "{:.1f}"),
    ("stood_in_line", "stood in line first", "{:d}"),
    ("wait_with_line_p50_s", "wait with the line, median (s)", "{:.1f}"),
    ("wait_with_line_p90_s", "wait with the line, p90 (s)", "{:.1f}"),
    ("left_the_line", "left the line", "{:d}"),
    ("left_ungreeted", "left ungreeted", "{:d}"),
    ("passers_by", "passers-by", "{:d}"),
    ("passers_by_greeted", "passers-by greeted", "{:.1%}"),
    ("recorded", "recorded people within 3.5 m", "{:d}"),
    ("recorded_greeted", "of them greeted, not wanting it", "{:.1%}"),
    ("wrong_person", "wrong-person greetings", "{:.1%}"),
    ("greetings_of_nobody", "greetings of nobody", "{:d}"),
    ("greeted_twice", "greeted twice", "{:d}"),
    ("greeted_twice_in_a_row", "greeted twice in a row", "{:d}"),
    ("pool_overflow", "ticks with > 4 people in camera range", "{:.2%}"),
)


def _cell(value: Any, form: str) -> str:
    return "-" if value is None else form.format(value)


def timeline_png(timeline: dict[str, Any], out: Path) -> tuple[float, float]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples, actions = timeline["samples"], timeline["actions"]
    start, end = busiest_window(samples)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(11, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    tracks: dict[int, list] = {}
    for t, _, people in samples:
        if start <= t <= end:
            for vid, kind, _state, _, distance in people:
                tracks.setdefault(vid, [kind, [], []])
                tracks[vid][1].append((t - start) / 60.0)
                tracks[vid][2].append(distance)
    for kind, xs, ys in tracks.values():
        top.plot(xs, ys, color=KIND_COLOURS.get(kind, "k"), lw=1.2)
    for kind, colour in KIND_COLOURS.items():
        top.plot([], [], color=colour, label=kind.replace("_", "-"))
    top.axhline(1.5, color="k", ls=":", lw=0.8)
    top.set_ylim(0, 8)
    top.set_ylabel("distance from Pepper (m)")
    top.legend(loc="upper right", ncol=5, fontsize=8)
    names = ["WAIT", "BODY_LEFT", "BODY_RIGHT", "HEAD_LEFT", "HEAD_RIGHT", "LOOK_UP", "LOOK_DOWN", "RESET", "RETURN",
             "NOT_AGAIN", "INTERACT"]
    for t, name in actions:
        if start <= t <= end and name != "WAIT":
            bottom.plot((t - start) / 60.0, names.index(name) if name in names else 0, "|",
                        color="tab:red" if name == "INTERACT" else "k", ms=8)
    bottom.set_yticks(range(len(names)), names, fontsize=7)
    bottom.set_xlabel(f"minutes from {start / 60.0:.0f} min into the run")
    fig.suptitle("the busiest ten minutes: people around Pepper (dotted: the interaction range) and its actions")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return start, end


def report_md(result: dict[str, Any], picture: str | None, film: str | None = None) -> str:
    policies = [result["policy"], *result["compared"]]
    figures = [result["summary"], *result["compared"].values()]
    lines = [f"# {result['hall']}: {result['summary']['hours']:g} simulated hours",
             "",
             f"Hall file `{result['hall_file']}`, seed {result['seed']}, {result['hearing']} hearing; every policy "
             "meets the same arrivals. Who wanted the robot: who stopped facing it in its interaction range, "
             "or called it; who came while it talked stood in line first, outside its interaction range "
             "(docs/hall-files.md).",
             "",
             "| | " + " | ".join(f"`{p}`" for p in policies) + " |",
             "|---|" + "---|" * len(policies)]
    for key, label, form in ROWS:
        lines.append(f"| {label} | " + " | ".join(_cell(f.get(key), form) for f in figures) + " |")
    lines += ["", f"## `{result['policy']}` hour by hour", "",
              "| hour | wanted | greeted | wait p90 (s) | robot free p90 (s) | passers-by greeted | wrong person "
              "| twice in a row |",
              "|---|---|---|---|---|---|---|---|"]
    for h in result["per_hour"]:
        lines.append(f"| {h['hour']} | {h['wanted']} | {_cell(h['greeted_wanted'], '{:.1%}')} | "
                     f"{_cell(h['wait_p90_s'], '{:.1f}')} | {_cell(h['response_p90_s'], '{:.1f}')} | "
                     f"{_cell(h['passers_by_greeted'], '{:.1%}')} | "
                     f"{_cell(h['wrong_person'], '{:.1%}')} | {h['greeted_twice_in_a_row']} |")
    if picture:
        lines += ["", f"![the busiest ten minutes]({picture})"]
    if film:
        lines += ["", f"[The busiest two minutes, from above, four times faster]({film}): rings wait or call for "
                  "the robot, filled dots walk, stand in line, sit or talk; the arrow is Pepper's gaze."]
    return "\n".join(lines) + "\n"


def video(timeline: dict[str, Any], hall: Hall, out: Path) -> tuple[float, float]:
    """A top-down video of the busiest two minutes: the floor, the furniture, Pepper and its gaze,
    everyone coloured by kind (a ring: waiting or calling for the robot; filled: anything else)."""
    import imageio.v2 as imageio
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = timeline["samples"]
    start, end = busiest_window(samples, VIDEO_S)
    frames = [s for s in samples if start <= s[0] <= end]
    xs, ys = [p[0] for p in hall.floor], [p[1] for p in hall.floor]
    height_px = 16 * max(15, round(512 * (max(ys) - min(ys) + 1) / (max(xs) - min(xs) + 1) / 16))
    fig, ax = plt.subplots(figsize=(6.4, height_px / 80), dpi=80)  # frames in whole 16-px blocks, as H.264 wants
    fps = max(1, round(VIDEO_SPEEDUP / (frames[1][0] - frames[0][0]))) if len(frames) > 1 else 1
    with imageio.get_writer(out, fps=fps, codec="libx264", macro_block_size=16) as writer:
        for t, gaze, people in frames:
            ax.clear()
            ax.fill(xs, ys, color="0.95", ec="k")
            for item in hall.furniture:
                ax.add_patch(plt.Rectangle(item.low, item.high[0] - item.low[0], item.high[1] - item.low[1],
                                           color="tab:brown", alpha=0.5))
            for doors, colour in ((hall.entrances, "tab:green"), (hall.exits, "tab:red")):
                for door in doors:
                    ax.plot([door.start[0], door.end[0]], [door.start[1], door.end[1]], color=colour, lw=4, alpha=0.6)
            heading = math.radians(hall.facing_deg + gaze)
            px, py = hall.pepper
            ax.plot(px, py, "ks", ms=9)
            ax.arrow(px, py, 0.8 * math.cos(heading), 0.8 * math.sin(heading), width=0.04, color="k")
            for _, kind, state, azimuth, distance in people:
                a = math.radians(azimuth)
                fx, fy = hall.to_floor((distance * math.cos(a), distance * math.sin(a)))
                colour = KIND_COLOURS.get(kind, "k")
                wanting = state in WANTING
                ax.plot(fx, fy, "o", ms=9, mfc="none" if wanting else colour, mec=colour, mew=2)
            ax.set_aspect("equal")
            ax.set_xlim(min(xs) - 0.5, max(xs) + 0.5)
            ax.set_ylim(min(ys) - 0.5, max(ys) + 0.5)
            ax.set_title(f"{hall.name}, {t / 60:.1f} min", fontsize=9)
            fig.tight_layout()
            fig.canvas.draw()
            writer.append_data(np.asarray(fig.canvas.buffer_rgba())[..., :3])
    plt.close(fig)
    return start, end
