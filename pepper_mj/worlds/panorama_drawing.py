"""The paper's Fig. 2 drawn with matplotlib: panorama, view rectangle, head limits, dots."""

from __future__ import annotations

from typing import Any

import numpy as np

from pepper_mj import pepper

FACE_COLOUR = "#7f7f7f"
BODY_COLOUR = "#2ca02c"
SOUND_COLOUR = "#e6b800"
VIEW_COLOUR = "#1f5fbf"


class PanoramaFigure:
    """One reusable figure; ``draw(snapshot)`` returns an RGB ``uint8`` frame."""

    def __init__(self, interactive: bool = False, size_in: tuple[float, float] = (8.0, 3.8), dpi: int = 100) -> None:
        if interactive:
            import matplotlib.pyplot as plt

            self.figure = plt.figure(figsize=size_in, dpi=dpi)
            plt.ion()
            plt.show(block=False)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.figure = Figure(figsize=size_in, dpi=dpi)
            FigureCanvasAgg(self.figure)
        self.interactive = interactive
        self.fontsize = 9 if size_in[0] >= 7.5 else 7
        self.axes = self.figure.add_axes((0.09, 0.2, 0.88, 0.68))

    def draw(self, snap: dict[str, Any]) -> np.ndarray:
        from matplotlib.patches import Rectangle

        ax = self.axes
        ax.clear()
        ax.set_xlim(180, -180)  # positive bearing = left, drawn on the left
        ax.set_ylim(0, pepper.PANORAMA_HEIGHT_DEG)
        ax.set_xticks(np.arange(-180, 181, 45))
        ax.set_yticks(np.arange(0, 136, 45))
        ax.set_xlabel("bearing from the body's front (deg, left +)", fontsize=self.fontsize)
        ax.set_ylabel("elevation (deg)", fontsize=self.fontsize)
        ax.tick_params(labelsize=self.fontsize)
        ax.grid(alpha=0.25)
        ax.set_facecolor("#f7f7f2")
        width, height = snap["view"]
        limit = snap["head_limit"] + width / 2
        for x in (-limit, limit):
            ax.axvline(x, color=VIEW_COLOUR, lw=1.0, ls="--", alpha=0.7)
        pose = snap["pose"]
        ax.add_patch(
            Rectangle(
                (pose.head_yaw - width / 2, pose.view_y - height / 2),
                width,
                height,
                fill=True,
                facecolor=VIEW_COLOUR,
                alpha=0.25,
                edgecolor=VIEW_COLOUR,
                lw=2,
            )
        )
        ax.plot([pose.head_yaw], [pose.view_y], "+", color=VIEW_COLOUR, ms=12, mew=2)
        for x, y in snap["bodies"]:
            ax.plot([x], [y], "o", color=BODY_COLOUR, ms=9)
        for x, y in snap["faces"]:
            ax.plot([x], [y], "o", color=FACE_COLOUR, ms=11)
        if snap["sound"] is not None:  # a sound has a bearing only: a line with a star on top
            ax.axvline(snap["sound"], color=SOUND_COLOUR, lw=2.0, alpha=0.8, zorder=1)
            ax.plot([snap["sound"]], [pepper.PANORAMA_HEIGHT_DEG - 6], "*", color=SOUND_COLOUR, ms=16, mec="k", mew=0.6)
        action = snap["action"] or "-"
        ax.set_title(
            f"scenario {snap['scenario']}: {snap['scenario_name']}   step {snap['step']}   action {action}",
            fontsize=self.fontsize + 1,
        )
        obs = snap["obs"]
        self.figure.texts.clear()
        self.figure.text(
            0.07,
            0.03,
            f"state  fx={obs.fx:+.2f} fy={obs.fy:+.2f}  bx={obs.bx:+.2f} by={obs.by:+.2f}  "
            f"theta={obs.theta:+.3f}  d={obs.d:.2f}   body yaw {pose.body_yaw:+.0f} deg",
            fontsize=self.fontsize,
            family="monospace",
        )
        self.figure.canvas.draw()
        if self.interactive:
            import matplotlib.pyplot as plt

            plt.pause(0.001)
        return np.asarray(self.figure.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        if self.interactive:
            import matplotlib.pyplot as plt

            plt.close(self.figure)
        self.figure = None  # type: ignore[assignment]
