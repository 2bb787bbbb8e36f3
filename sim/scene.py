"""What the robot knows of the kitchen's fixed structure: its places, the surfaces objects stand on,
the oven's model; and the geometry that follows (where on a surface there is room, a point of the
oven's model in the world by a percept of the oven).

The robot knows these as a real one would from its map and its object models (the layout's
furniture and the oven's drawings), not from the simulator's state.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from kejia_bt.navigation.geometry import Pose2D
from sim.env.oven import OvenGeometry
from sim.perception import OvenPercept, PlaceRegion


@dataclass
class KitchenModel:
    """The kitchen as the robot's software models it.

    Attributes:
        places: where the robot stands to work at each place (map frame).
        surfaces: the places where objects stand, with their outlines and heights.
        oven: the oven's model (:class:`sim.env.oven.OvenGeometry`).
        oven_home: where the oven stands by the map (x, y), before the robot has seen it.
        counter_height: the height of the surface the oven stands on.
    """

    places: dict[str, Pose2D]
    surfaces: list[PlaceRegion]
    oven: OvenGeometry
    oven_home: tuple[float, float]
    counter_height: float

    @classmethod
    def of(cls, layout, oven_geom: OvenGeometry, place_names: Iterable[str] | None = None) -> KitchenModel:
        """The model of a :class:`sim.env.params.Layout` (its places, or those named)."""
        names = set(place_names) if place_names is not None else None
        places = {n: Pose2D(*map(float, p)) for n, p in layout.places.items() if names is None or n in names}
        return cls(places, surfaces(layout), oven_geom, tuple(layout.oven_xy), float(layout.counter_size[2]))

    def surface(self, place: str) -> PlaceRegion | None:
        return next((r for r in self.surfaces if r.name == place), None)

    def oven_look_point(self, oven: OvenPercept | None) -> np.ndarray:
        """Where to point the head to see the oven: a little below its top (by the percept, or
        by the map before it was seen)."""
        if oven is not None:
            return np.array([oven.position[0], oven.position[1], oven.top - 0.1])
        return np.array([*self.oven_home, self.counter_height + 0.15])

    def free_spot(self, place: str, robot_at: Pose2D, others: Iterable, oven_xy) -> tuple[float, float]:
        """Where an object can be set down on ``place``: the spot of a fixed sweep over the surface
        nearest to where the robot stands (``robot_at``), at least 14 cm from the ``others``'
        positions and clear of the oven's door swing (so the robot can reach it back).

        Raises:
            LookupError: the place has no surface, or no spot on it is free.
        """
        region = self.surface(place)
        if region is None:
            raise LookupError(f"no place {place} where objects can stand")
        (x0, x1), (y0, y1) = region.x, region.y
        others = [np.asarray(o, float)[:2] for o in others]
        oven = np.asarray(oven_xy, float)[:2]
        margin = 0.10
        xs = np.linspace(x0 + margin, x1 - margin, 15)
        ys = np.linspace(y0 + margin, y1 - margin, 5)
        candidates = sorted(((x, y) for x in xs for y in ys), key=lambda c: math.hypot(c[0] - robot_at.x, c[1] - robot_at.y))
        for x, y in candidates:
            c = np.array([x, y])
            if all(np.linalg.norm(c - o) >= 0.14 for o in others) and np.linalg.norm(c - oven) >= 0.42:
                return float(x), float(y)
        raise LookupError(f"no free spot on the {place}")


def surfaces(layout) -> list[PlaceRegion]:
    """The table's and the counter's tops as places where objects stand."""
    def span(centre: float, size: float) -> tuple[float, float]:
        return centre - size / 2, centre + size / 2

    return [PlaceRegion(name, span(c[0], s[0]), span(c[1], s[1]), s[2])
            for name, c, s in (("table", layout.table_center, layout.table_size),
                               ("counter", layout.counter_center, layout.counter_size))]


def oven_to_world(oven: OvenPercept, geom, local) -> np.ndarray:
    """A point of the oven's model (its local frame, door closed) in the world, by a percept of
    the oven (its pose and top). The simulator's own version (``env.oven_world_point``) uses the
    true pose and serves the scripted people only."""
    c, s = math.cos(oven.yaw), math.sin(oven.yaw)
    base = oven.top - (geom.s.feet + geom.s.height)
    return np.array([oven.position[0] + local[0] * c - local[1] * s, oven.position[1] + local[0] * s + local[1] * c,
                     base + local[2]])


def oven_front(oven: OvenPercept) -> np.ndarray:
    """The oven's front direction (its local +x) in the world, horizontal."""
    return np.array([math.cos(oven.yaw), math.sin(oven.yaw), 0.0])


def positions_of(objects: Mapping[str, np.ndarray], but: str) -> list[np.ndarray]:
    """The positions of all objects but one."""
    return [np.asarray(p) for n, p in objects.items() if n != but]
