"""Rejection sampling of object placements with oriented-box and circle overlap tests."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Footprint:
    """A 2-D footprint on the table: an oriented box (half extents, yaw) or a circle (radius)."""

    xy: np.ndarray
    half: tuple[float, float] | None = None
    yaw: float = 0.0
    radius: float | None = None

    def corners(self) -> np.ndarray:
        hx, hy = self.half
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        R = np.array([[c, -s], [s, c]])
        return (R @ np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]]).T).T + self.xy


def _box_box_gap(a: Footprint, b: Footprint) -> float:
    """Largest separation along the boxes' axes (negative when they overlap)."""
    ca, cb = a.corners(), b.corners()
    best = -np.inf
    for f in (a, b):
        for ang in (f.yaw, f.yaw + np.pi / 2):
            axis = np.array([np.cos(ang), np.sin(ang)])
            pa, pb = ca @ axis, cb @ axis
            best = max(best, pb.min() - pa.max(), pa.min() - pb.max())
    return best


def gap(a: Footprint, b: Footprint) -> float:
    if a.radius is not None and b.radius is not None:
        return float(np.linalg.norm(a.xy - b.xy) - a.radius - b.radius)
    if a.radius is not None or b.radius is not None:
        circ, box = (a, b) if a.radius is not None else (b, a)
        c, s = np.cos(-box.yaw), np.sin(-box.yaw)
        local = np.array([[c, -s], [s, c]]) @ (circ.xy - box.xy)
        q = np.abs(local) - np.asarray(box.half)
        outside = np.linalg.norm(np.maximum(q, 0)) + min(max(q[0], q[1]), 0)
        return float(outside - circ.radius)
    return float(_box_box_gap(a, b))


def sample_placements(
    rng: np.random.Generator, proposals, placed: list[Footprint] | None = None, min_gap: float = 0.02, tries: int = 2000
) -> list[Footprint]:
    """Draw each footprint from its proposal function until it keeps ``min_gap`` from the others.

    ``proposals`` is a list of callables ``rng -> Footprint``.  Raises RuntimeError when one cannot
    be placed (the caller may redraw the whole layout).
    """
    placed = list(placed or [])
    out = []
    for propose in proposals:
        for _ in range(tries):
            fp = propose(rng)
            if all(gap(fp, other) >= min_gap for other in placed):
                placed.append(fp)
                out.append(fp)
                break
        else:
            raise RuntimeError("could not place an object without overlap")
    return out
