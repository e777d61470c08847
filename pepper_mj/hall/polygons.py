"""Plane geometry of a hall's floor polygon: which points are inside it and how far one is from its edge."""

from __future__ import annotations

import math

import numpy as np

from pepper_mj.hall.visitors import Point


def inside(polygon: tuple[Point, ...], point: Point) -> bool:
    """Whether ``point`` is inside a closed polygon (even-odd rule)."""
    return bool(inside_all(polygon, np.array([point[0]]), np.array([point[1]]))[0])


def inside_all(polygon: tuple[Point, ...], x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Which of the points (``x``, ``y``) are inside a closed polygon (even-odd rule)."""
    hit = np.zeros(x.shape, dtype=bool)
    for (x0, y0), (x1, y1) in zip(polygon, polygon[1:], strict=False):
        if y0 == y1:
            continue
        crosses = (y0 > y) != (y1 > y)
        hit ^= crosses & (x < x0 + (y - y0) * (x1 - x0) / (y1 - y0))
    return hit


def edge_distance(polygon: tuple[Point, ...], point: Point) -> float:
    """The distance from ``point`` to the nearest edge of a closed polygon."""
    return min(_segment_distance(a, b, point) for a, b in zip(polygon, polygon[1:], strict=False))


def _segment_distance(a: Point, b: Point, p: Point) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else min(max(((p[0] - ax) * dx + (p[1] - ay) * dy) / length2, 0.0), 1.0)
    return math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy)
