"""Floor plans of flats for the 2D world: walls and furniture as rectangles, rooms, named places."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.navigation.geometry import Pose2D, Rect, Shape


@dataclass(frozen=True)
class FloorPlan:
    """The static obstacles of a flat and its names.

    Attributes:
        bounds: the rectangle the flat lies in (its outer walls on or inside it).
        obstacles: walls and furniture, each an axis-aligned rectangle (or a disc).
        regions: named areas ("kitchen", "bedroom"): targets of "don't enter" constraints.
        places: named poses the robot drives to ("table": in front of the table, facing it).
    """

    bounds: Rect
    obstacles: tuple[Shape, ...]
    regions: Mapping[str, Rect] = field(default_factory=dict)
    places: Mapping[str, Pose2D] = field(default_factory=dict)

    def with_obstacles(self, extra: Iterable[Shape]) -> FloorPlan:
        return FloorPlan(self.bounds, (*self.obstacles, *extra), self.regions, self.places)

    def clearance(self, x, y) -> np.ndarray:
        """Distance from points to the nearest obstacle (0 inside one), vectorised."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        d = np.full(np.broadcast(x, y).shape, np.inf)
        for shape in self.obstacles:
            d = np.minimum(d, shape.distance(x, y))
        return d

    def rasterise(self, resolution: float, origin: tuple[float, float], shape: tuple[int, int]) -> np.ndarray:
        """Occupancy at cell centres: ``grid[row, col]`` is True where an obstacle covers the centre
        of the cell ``origin + (col + 0.5, row + 0.5) * resolution`` (row = y, col = x)."""
        rows, cols = shape
        xs = origin[0] + (np.arange(cols) + 0.5) * resolution
        ys = origin[1] + (np.arange(rows) + 0.5) * resolution
        grid = np.zeros(shape, bool)
        for s in self.obstacles:
            if isinstance(s, Rect):
                c0, c1 = np.searchsorted(xs, s.x0), np.searchsorted(xs, s.x1, side="right")
                r0, r1 = np.searchsorted(ys, s.y0), np.searchsorted(ys, s.y1, side="right")
                grid[r0:r1, c0:c1] = True
            else:
                grid |= s.contains(xs[None, :], ys[:, None])
        return grid

    def inside(self, x, y):
        """Whether points lie inside the flat's bounds."""
        return self.bounds.contains(x, y)

    def region_of(self, x: float, y: float) -> str | None:
        for name, r in self.regions.items():
            if r.contains(x, y):
                return name
        return None


def two_room_flat(door_width: float = 0.9) -> FloorPlan:
    """A 9 m x 6 m flat: a kitchen (table, counter, fridge, shelf) and a bedroom (bed, wardrobe,
    desk), joined by one door in the wall at x = 5 m. Asymmetric on purpose: global localisation
    must be able to tell the rooms apart."""
    t = 0.1  # wall thickness
    W, H, xw = 9.0, 6.0, 5.0
    d0 = 2.0
    d1 = d0 + door_width
    walls = (
        Rect(-t, -t, W + t, 0, "south wall"),
        Rect(-t, H, W + t, H + t, "north wall"),
        Rect(-t, 0, 0, H, "west wall"),
        Rect(W, 0, W + t, H, "east wall"),
        Rect(xw - t / 2, 0, xw + t / 2, d0, "middle wall south"),
        Rect(xw - t / 2, d1, xw + t / 2, H, "middle wall north"),
    )
    furniture = (
        Rect(0.6, 5.4, 3.2, 6.0, "counter"),
        Rect(1.5, 2.0, 2.7, 2.8, "table"),
        Rect(0.0, 0.0, 0.7, 0.7, "fridge"),
        Rect(4.0, 0.0, 4.95, 0.4, "shelf"),
        Rect(7.0, 3.6, 9.0, 5.6, "bed"),
        Rect(5.05, 5.4, 6.3, 6.0, "wardrobe"),
        Rect(8.4, 0.4, 9.0, 1.6, "desk"),
    )
    half = math.pi / 2
    places = {
        "table": Pose2D(2.1, 1.45, half),
        "counter": Pose2D(1.9, 4.85, half),
        "fridge": Pose2D(1.3, 0.9, math.pi),
        "shelf": Pose2D(4.45, 0.95, -half),
        "door": Pose2D(xw, d0 + door_width / 2, 0.0),
        "bed": Pose2D(6.45, 4.6, 0.0),
        "desk": Pose2D(7.85, 1.0, 0.0),
        "kitchen": Pose2D(3.4, 3.6, 0.0),
        "bedroom": Pose2D(6.6, 2.4, 0.0),
    }
    regions = {"kitchen": Rect(0, 0, xw, H, "kitchen"), "bedroom": Rect(xw, 0, W, H, "bedroom")}
    return FloorPlan(Rect(-t, -t, W + t, H + t, "flat"), walls + furniture, regions, places)
