"""Training curves like the paper's Fig. 10: reward, steps and loss, every 100 episodes."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from pepper_mj.files import atomic_write_bytes

WINDOW = 100


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    with Path(path).open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    columns = ("episode", "return", "steps", "success", "loss")
    return {c: np.array([float(r[c]) if r[c] != "" else np.nan for r in rows]) for c in columns}


def window_means(values: np.ndarray, window: int = WINDOW) -> np.ndarray:
    """Mean of each consecutive block of ``window`` episodes (NaNs ignored)."""
    blocks = len(values) // window
    if blocks == 0:
        return np.array([])
    chunk = values[: blocks * window].reshape(blocks, window)
    means = np.full(blocks, np.nan)
    has = ~np.all(np.isnan(chunk), axis=1)
    means[has] = np.nanmean(chunk[has], axis=1)
    return means


def plot_curves(metrics_csv: Path, out_png: Path, title: str = "") -> None:
    """Four panels: cumulative reward, steps, loss and success per 100-episode block."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    m = read_metrics(metrics_csv)
    x = (np.arange(len(m["episode"]) // WINDOW) + 1) * WINDOW
    fig = Figure(figsize=(10, 6.5), dpi=100)
    FigureCanvasAgg(fig)
    panels = [
        ("return", "cumulative reward per episode"),
        ("steps", "steps per episode"),
        ("loss", "TD loss (mean over the episode)"),
        ("success", "success rate"),
    ]
    for i, (key, label) in enumerate(panels):
        ax = fig.add_subplot(2, 2, i + 1)
        ax.plot(x, window_means(m[key]), lw=1.5)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("episode")
        ax.grid(alpha=0.3)
        if key == "loss":
            ax.set_yscale("log")
        if key == "success":
            ax.set_ylim(-0.02, 1.02)
    fig.suptitle(f"{title}: means over blocks of {WINDOW} episodes", fontsize=11)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    atomic_write_bytes(out_png, buffer.getvalue())
