"""Where a map's grid lies, and the packed mean-hit-point offsets of its cells.

The shared ground of :mod:`.occupancy` (the maps) and :mod:`.likelihood` (their likelihood
fields): both read cells through :class:`MapGeometry` and hit points through
:func:`unpack_offsets`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kejia_bt.navigation.floorplan import FloorPlan


@dataclass(frozen=True)
class MapGeometry:
    """Where the grid lies: cell (row, col) has its centre at ``origin + ((col, row) + 0.5) * resolution``."""

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]  # rows (y), cols (x)

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integer (rows, cols) of points ``(..., 2)`` (may lie outside)."""
        c = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        r = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return r, c

    def inside(self, rows, cols) -> np.ndarray:
        return (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])

    def centre(self, rows, cols) -> np.ndarray:
        rows, cols = np.asarray(rows), np.asarray(cols)
        return np.stack((self.origin[0] + (cols + 0.5) * self.resolution, self.origin[1] + (rows + 0.5) * self.resolution), axis=-1)

    @classmethod
    def around(cls, plan: FloorPlan, resolution: float, margin: float = 0.4) -> MapGeometry:
        b = plan.bounds
        cols = int(math.ceil((b.x1 - b.x0 + 2 * margin) / resolution))
        rows = int(math.ceil((b.y1 - b.y0 + 2 * margin) / resolution))
        return cls((b.x0 - margin, b.y0 - margin), resolution, (rows, cols))


HIT_SCALE = 254  # a cell's mean hit point is stored as offsets from its centre in 1/254 of a cell


def pack_offsets(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Offsets in cells (-0.5..0.5) to int16 words: x in the high byte, y in the low byte."""
    qx = np.clip(np.rint(dx * HIT_SCALE), -127, 127).astype(np.int16)
    qy = np.clip(np.rint(dy * HIT_SCALE), -127, 127).astype(np.int16)
    return ((qx << 8) | (qy & 0xFF)).astype(np.int16)


def unpack_offsets(words: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """int16 words to offsets in cells."""
    w = np.asarray(words, np.int16)
    qx = w >> 8
    qy = ((w & 0xFF) + 128) % 256 - 128  # the low byte as a signed one
    return qx / HIT_SCALE, qy / HIT_SCALE
