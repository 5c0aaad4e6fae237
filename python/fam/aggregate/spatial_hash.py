"""Uniform-grid spatial hash for overlap queries while an aggregate grows (O(1) per query)."""

from __future__ import annotations

import math

import numpy as np


class SpatialHash:
    """Sphere centres binned in cubic cells of edge ``cell`` (nm).

    Queries return the centres within ``cell`` of a point, which is all that overlap checks
    for spheres of diameter ``d_p <= cell`` need.
    """

    def __init__(self, cell: float):
        self.cell = float(cell)
        self.cells: dict[tuple[int, int, int], list[int]] = {}
        self.points: list[np.ndarray] = []

    def _key(self, p) -> tuple[int, int, int]:
        c = self.cell
        return (math.floor(p[0] / c), math.floor(p[1] / c), math.floor(p[2] / c))

    def add(self, p: np.ndarray) -> int:
        """Insert a centre; returns its index."""
        k = len(self.points)
        self.points.append(np.asarray(p, dtype=float))
        self.cells.setdefault(self._key(p), []).append(k)
        return k

    def neighbours(self, p) -> list[int]:
        """Indices of centres in the 27 cells around ``p`` (superset of those within ``cell``)."""
        i, j, k = self._key(p)
        out: list[int] = []
        cells = self.cells
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                for dk in (-1, 0, 1):
                    lst = cells.get((i + di, j + dj, k + dk))
                    if lst:
                        out.extend(lst)
        return out

    def min_distance(self, p, exclude: int = -1) -> float:
        """Distance from ``p`` to the nearest stored centre within one cell (inf if none)."""
        best = math.inf
        pts = self.points
        for m in self.neighbours(p):
            if m == exclude:
                continue
            q = pts[m]
            d = math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2)
            if d < best:
                best = d
        return best
