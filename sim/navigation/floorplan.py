"""The flat's geometry for navigation: the true floor plan, its regions and places, keep-out zones.

The true floor plan is for scoring, random starts and tests (the robot never reads it: it navigates
on the map its prior exploration built, :mod:`sim.navigation.mapping`). Regions ``kitchen`` and
``bedroom`` (the room behind the doorway; ``second_room`` is the same) are what "don't enter"
constraints name; :func:`forbidden_from_constraints` reads them off the planner's constraints.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence

import numpy as np

from kejia_bt.navigation.floorplan import FloorPlan
from kejia_bt.navigation.geometry import Pose2D, Rect

#: the regions of the flat, and other names for them
REGION_ALIASES = {"second_room": "bedroom", "living_room": "bedroom"}


def kitchen_plan(layout) -> FloorPlan:
    """The kitchen's obstacles at the laser's height (0.29 m) as a 2D floor plan: the walls with
    the doorway, the counter's cabinet, the table's legs (the top is above the laser), the
    second room's cabinet; regions ``kitchen`` and ``bedroom``; places from ``layout.places``."""
    (x0, x1), (y0, y1), x2 = layout.room_x, layout.room_y, layout.second_room_x
    t = layout.wall_thickness
    d0, d1 = layout.doorway_y
    walls = (
        Rect(x0 - t, y0 - t, x2 + t, y0, "south wall"),
        Rect(x0 - t, y1, x2 + t, y1 + t, "north wall"),
        Rect(x0 - t, y0, x0, y1, "west wall"),
        Rect(x2, y0, x2 + t, y1, "east wall"),
        Rect(x1, y0, x1 + t, d0, "partition south"),
        Rect(x1, d1, x1 + t, y1, "partition north"),
    )
    (tx, ty), (sx, sy, _) = layout.table_center, layout.table_size
    legs = tuple(Rect.around(lx, ly, 0.05, 0.05, "table leg")
                 for lx in (tx - sx / 2 + 0.05, tx + sx / 2 - 0.05) for ly in (ty - sy / 2 + 0.05, ty + sy / 2 - 0.05))
    (cx, cy), (csx, csy, _) = layout.counter_center, layout.counter_size
    counter = Rect(cx - csx / 2, cy - csy / 2 + 0.02, cx + csx / 2, cy + csy / 2 - 0.02, "counter")
    cabinet = Rect(x2 - 0.5, y1 - 1.4, x2, y1 - 0.4, "cabinet")
    return FloorPlan(Rect(x0 - t, y0 - t, x2 + t, y1 + t), (*walls, *legs, counter, cabinet), regions(layout), places(layout))


def keepout(layout) -> list[Rect]:
    """What the operator marks on the map after the exploration because the laser (0.29 m above
    the floor) cannot see it: the table's top, over its legs (Fetch would drive its torso into
    it). The navigator keeps the robot's body out of these as out of a forbidden region."""
    (tx, ty), (sx, sy, _) = layout.table_center, layout.table_size
    return [Rect.around(tx, ty, sx, sy, "table top")]


def footprint_plan(layout) -> FloorPlan:
    """The floor plan with what is above the laser too (the table's top): where the robot can stand."""
    return kitchen_plan(layout).with_obstacles(keepout(layout))


def regions(layout) -> dict[str, Rect]:
    """``kitchen`` and ``bedroom`` (the room behind the doorway; also ``second_room``)."""
    (x0, x1), (y0, y1), x2 = layout.room_x, layout.room_y, layout.second_room_x
    bedroom = Rect(x1 + layout.wall_thickness, y0, x2, y1, "bedroom")
    out = {"kitchen": Rect(x0, y0, x1, y1, "kitchen"), "bedroom": bedroom}
    out.update({alias: out[name] for alias, name in REGION_ALIASES.items()})
    return out


def places(layout) -> dict[str, Pose2D]:
    return {name: Pose2D(*map(float, xyt)) for name, xyt in layout.places.items()}


def doorway(layout) -> tuple[float, float]:
    """The doorway's centre."""
    return layout.room_x[1] + layout.wall_thickness / 2, sum(layout.doorway_y) / 2


def forbidden_from_constraints(constraints: Iterable, region_names: Iterable[str]) -> list[str]:
    """Regions that constraints keep the robot out of: a constraint that forbids the robot being
    at, or navigating to, a region (``:- h(robot_at(bedroom),t).``, ``:- occurs(navigate(bedroom),t).``,
    ``:- h(in_region(bedroom),t).``) keeps the path planner out of it on the way anywhere."""
    names = set(region_names)
    out: list[str] = []
    for c in constraints:
        text = str(getattr(c, "rule", getattr(c, "text", c)))
        for m in re.finditer(r"(?:robot_at|in_region|enter|navigate)\((\w+)\)", text):
            name = m.group(1)
            if name in names and name not in out:
                out.append(name)
    return out


def free_pose(layout, rng: np.random.Generator, room: str, clearance: float = 0.5, away: Sequence[tuple[float, float]] = (),
              keep: float = 0.0) -> Pose2D:
    """A random pose in ``room`` at least ``clearance`` from the true obstacles and ``keep`` from
    the points ``away`` (for random starts and goals)."""
    plan = footprint_plan(layout)
    r = regions(layout)[room]
    dx, dy = doorway(layout)
    for _ in range(10_000):
        x, y = rng.uniform(r.x0 + 0.3, r.x1 - 0.3), rng.uniform(r.y0 + 0.3, r.y1 - 0.3)
        if plan.clearance(x, y) < clearance or math.hypot(x - dx, y - dy) < 0.9:
            continue
        if any(math.hypot(x - ax, y - ay) < keep for ax, ay in away):
            continue
        return Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
    raise RuntimeError(f"no free pose in {room}")
