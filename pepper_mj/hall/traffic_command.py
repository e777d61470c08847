"""``pepper-mj traffic``: a hall's traffic measured with PedPy, recorded and simulated people apart, beside
other halls (the recording nearest a hall, to calibrate its invented traffic on)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from tqdm import tqdm

from pepper_mj.arguments import hours, seed
from pepper_mj.checks import shown
from pepper_mj.files import FolderLock, atomic_write_text, check_output, check_unlocked, staged_folder
from pepper_mj.hall.hall_files import bundled_halls
from pepper_mj.hall.halls import load_hall


def add_traffic_command(sub) -> None:
    names = ", ".join(bundled_halls())
    command = sub.add_parser(
        "traffic",
        help="a hall's pedestrians measured as recorded ones are: speeds, who stands, arrivals, time near Pepper",
        description="Walk a hall's crowd for H simulated hours with the robot still at its station (nobody "
        "greeted), each hour seeded as `pepper-mj hall` seeds it, and measure it with PedPy, recorded and "
        "simulated people apart: walking speed p10/p50/p90, the share who stand 2 s or more, arrivals an "
        "hour, time within 1.5 m and 3.5 m of the station, closest approach. Writes DIR/traffic.json and "
        "DIR/traffic.png; --beside measures other halls the same way beside it (docs/hall-files.md).",
    )
    command.add_argument("--hall", required=True, metavar="FILE", help=f"a hall file or one of {names}")
    command.add_argument("--beside", nargs="+", default=[], metavar="FILE",
                         help="halls to measure beside it (e.g. halls/recorded/zara02.toml beside the shop)")
    command.add_argument("--hours", type=hours, default=1.0, metavar="H", help="simulated hours (default 1)")
    command.add_argument("--seed", type=seed, default=0, help="default 0")
    command.add_argument("--out", type=Path, default=Path("out/traffic"), help="folder (default out/traffic)")
    command.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    command.set_defaults(func=traffic_command)


def traffic_command(args: argparse.Namespace) -> int:
    from pepper_mj.hall.traffic import traffic  # JuPedSim and PedPy (the hall extra)

    check_output(args.out, "--out", folder=True)
    check_unlocked(args.out)
    halls = [(name, load_hall(name)) for name in [args.hall, *args.beside]]  # every file checked before work
    measured = []
    with tqdm(total=args.hours * len(halls), desc="simulated hours", unit="h", disable=args.no_progress) as bar:
        for name, hall in halls:
            measured.append({"hall": hall.name, "hall_file": str(name),
                             **traffic(hall, args.hours, args.seed, progress=bar.update)})
    result = {**measured[0], "hours": args.hours, "seed": args.seed, "beside": measured[1:]}
    with FolderLock(args.out), staged_folder(args.out, last=["traffic.json"]) as folder:
        traffic_png(measured, folder / "traffic.png")
        atomic_write_text(folder / "traffic.json", json.dumps(result, indent=1) + "\n")
    print(f"{result['hall']}, {args.hours:g} h: {_line(measured[0])}; wrote {shown(args.out / 'traffic.json')}")
    return 0


def _line(hall: dict[str, Any]) -> str:
    parts = []
    for source, figures in hall["sources"].items():
        if figures["people"]:
            speed = figures["speed_mps"]["p50"] if figures["speed_mps"] else float("nan")
            parts.append(f"{source.replace('_', '-')} {figures['people']} people, median {speed:.2f} m/s, "
                         f"{100 * figures['stood_share']:.0f} % stood")
    return "; ".join(parts) or "nobody came"


def traffic_png(measured: list[dict[str, Any]], out: Path) -> None:
    """Each hall's sources side by side: walking speed, who stood, time near the station, closest approach."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [(f"{hall['hall']}\n{source.replace('_', '-')}", source, figures) for hall in measured
            for source, figures in hall["sources"].items() if figures["people"]]
    fig, axes = plt.subplots(1, 4, figsize=(15, 1.2 + 0.55 * len(rows)), sharey=True)
    colours = {"recorded": "tab:purple", "simulated": "tab:green", "passers_by": "tab:olive"}
    for y, (_, source, figures) in enumerate(rows):
        colour = colours[source]
        for ax, key in ((axes[0], "speed_mps"), (axes[3], "closest_m")):
            spread = figures[key]
            if spread:
                ax.plot([spread["p10"], spread["p90"]], [y, y], color=colour, lw=2)
                ax.plot(spread["p50"], y, "o", color=colour)
        axes[1].barh(y, 100 * figures["stood_share"], color=colour)
        near = list(figures["near_s_per_hour"].values())
        axes[2].barh(y - 0.15, near[1] / 60, height=0.3, color=colour, alpha=0.45)
        axes[2].barh(y + 0.15, near[0] / 60, height=0.3, color=colour)
    axes[0].set_yticks(range(len(rows)), [label for label, _, _ in rows], fontsize=8)
    axes[0].invert_yaxis()
    axes[0].set_xlabel("walking speed (m/s): p10, p50, p90")
    axes[1].set_xlabel("stood 2 s or more (% of people)")
    axes[2].set_xlabel("person-minutes an hour within 1.5 m (dark), 3.5 m (light)")
    axes[3].set_xlabel("closest approach to the station (m)")
    for ax in axes:
        ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
