"""What the robot knows of the kitchen's fixed structure: its places, the surfaces objects stand on,
the oven's model; and the geometry that follows (where on a surface there is room, a point of the
oven's model in the world by a percept of the oven).

The robot knows these as a real one would from its map and its object models (the layout's
furniture and the oven's drawings), not from the simulator's state.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.navigation.geometry import Pose2D
from sim.env.oven import OvenGeometry
from sim.perception import OvenPercept, PlaceRegion
from sim.perception.oven import local_to_world
from sim.robot.collision_model import Box, SceneModel


@dataclass
class KitchenModel:
    """The kitchen as the robot's software models it.

    Attributes:
        places: where the robot stands to work at each place (map frame).
        surfaces: the places where objects stand, with their outlines and heights.
        oven: the oven's model (:class:`sim.env.oven.OvenGeometry`).
        oven_home: where the oven stands by the map (x, y), before the robot has seen it.
        counter_height: the height of the surface the oven stands on.
        furniture: the fixed furniture as boxes (world frame), for the arm's collision scene.
        oven_home_yaw: which way the oven faces by the map (rad), before the robot has seen it.
    """

    places: dict[str, Pose2D]
    surfaces: list[PlaceRegion]
    oven: OvenGeometry
    oven_home: tuple[float, float]
    counter_height: float
    furniture: list[Box] = field(default_factory=list)
    oven_home_yaw: float = math.pi / 2

    #: m an object's centre keeps beyond the reach of the oven's door round its hinge: the
    #: object's radius and the hand's way round the door's edge when it sweeps the door open
    door_swing_margin = 0.12

    @classmethod
    def of(cls, layout, oven_geom: OvenGeometry, place_names: Iterable[str] | None = None) -> KitchenModel:
        """The model of a :class:`sim.env.params.Layout` (its places, or those named)."""
        names = set(place_names) if place_names is not None else None
        places = {n: Pose2D(*map(float, p)) for n, p in layout.places.items() if names is None or n in names}
        return cls(places, surfaces(layout), oven_geom, tuple(layout.oven_xy), float(layout.counter_size[2]),
                   furniture(layout), float(layout.oven_yaw))

    def surface(self, place: str) -> PlaceRegion | None:
        return next((r for r in self.surfaces if r.name == place), None)

    def oven_look_point(self, oven: OvenPercept | None) -> np.ndarray:
        """Where to point the head to see the oven: a little below its top (by the percept, or
        by the map before it was seen)."""
        if oven is not None:
            return np.array([oven.position[0], oven.position[1], oven.top - 0.1])
        return np.array([*self.oven_home, self.counter_height + 0.15])

    def free_spot(self, place: str, robot_at: Pose2D, others: Iterable, oven_xy,
                  oven_yaw: float | None = None) -> tuple[float, float]:
        """Where an object can be set down on ``place``: the spot of a fixed sweep over the surface
        nearest to where the robot stands (``robot_at``), at least 14 cm from the ``others``'
        positions, off the oven (at ``oven_xy``, facing ``oven_yaw``: by the map when None) and
        out of its door's swing (so that the door can be opened, and the robot reach the object back).

        Raises:
            LookupError: the place has no surface, or no spot on it is free.
        """
        region = self.surface(place)
        if region is None:
            raise LookupError(f"no place {place} where objects can stand")
        (x0, x1), (y0, y1) = region.x, region.y
        others = [np.asarray(o, float)[:2] for o in others]
        oven = np.asarray(oven_xy, float)[:2]
        hinge = self.door_hinge(oven, self.oven_home_yaw if oven_yaw is None else oven_yaw)
        reach = self.oven.door_len + self.door_swing_margin
        margin = 0.10
        xs = np.linspace(x0 + margin, x1 - margin, 15)
        ys = np.linspace(y0 + margin, y1 - margin, 5)
        candidates = sorted(((x, y) for x in xs for y in ys), key=lambda c: math.hypot(c[0] - robot_at.x, c[1] - robot_at.y))
        for x, y in candidates:
            c = np.array([x, y])
            if (all(np.linalg.norm(c - o) >= 0.14 for o in others) and np.linalg.norm(c - oven) >= 0.42
                    and np.linalg.norm(c - hinge) >= reach):
                return float(x), float(y)
        raise LookupError(f"no free spot on the {place}")

    def door_hinge(self, oven_xy, oven_yaw: float) -> np.ndarray:
        """The oven door's hinge (x, y) in the world, for the oven at ``oven_xy`` facing ``oven_yaw``."""
        pose = OvenPercept(position=np.asarray(oven_xy, float)[:2], yaw=oven_yaw, top=0.0, door_angle=None, display=None)
        return local_to_world([(self.oven.face_x, self.oven.y0)], pose)[0]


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
    x, y = local_to_world([local[:2]], oven)[0]
    return np.array([x, y, oven.top - (geom.s.feet + geom.s.height) + local[2]])


def oven_front(oven: OvenPercept) -> np.ndarray:
    """The oven's front direction (its local +x) in the world, horizontal."""
    return np.array([math.cos(oven.yaw), math.sin(oven.yaw), 0.0])


def positions_of(objects: Mapping[str, np.ndarray], but: str) -> list[np.ndarray]:
    """The positions of all objects but one."""
    return [np.asarray(p) for n, p in objects.items() if n != but]


# ---- the collision scene: what the arm's motion planner avoids ----------------------------------------
def furniture(layout) -> list[Box]:
    """The kitchen's fixed furniture as the robot's map has it (world frame): the walls near the
    work places, the table's top and legs, the counter's block."""
    (tx, ty), (sx, sy, th) = layout.table_center, layout.table_size
    (cx, cy), (csx, csy, ch) = layout.counter_center, layout.counter_size
    (x0, x1), (y0, y1) = layout.room_x, layout.room_y
    t, h = layout.wall_thickness, layout.wall_height
    boxes = [Box.axis_aligned([tx - sx / 2, ty - sy / 2, th - 0.04], [tx + sx / 2, ty + sy / 2, th], "table top")]
    for lx in (tx - sx / 2 + 0.05, tx + sx / 2 - 0.05):
        for ly in (ty - sy / 2 + 0.05, ty + sy / 2 - 0.05):
            boxes.append(Box.axis_aligned([lx - 0.025, ly - 0.025, 0.0], [lx + 0.025, ly + 0.025, th - 0.04], "table leg"))
    boxes.append(Box.axis_aligned([cx - csx / 2 - 0.01, cy - csy / 2, 0.0], [cx + csx / 2 + 0.01, cy + csy / 2, ch],
                                  "counter"))
    boxes += [Box.axis_aligned([x0 - t, y0 - t, 0.0], [x1, y0, h], "south wall"),
              Box.axis_aligned([x0 - t, y1, 0.0], [x1, y1 + t, h], "north wall"),
              Box.axis_aligned([x0 - t, y0, 0.0], [x0, y1, h], "west wall")]
    return boxes


def oven_boxes(oven: OvenPercept, geom: OvenGeometry) -> list[Box]:
    """The oven by its model at its perceived pose (world frame): its body's walls round the
    cavity, the control panel, the door at its perceived angle (shut when not seen) with its handle."""
    s, g = geom.s, geom
    t = s.wall
    yp = g.y1 - s.panel
    local = [
        Box.axis_aligned([g.x0, g.y0, 0.0], [g.x1, yp, g.z0 + t], "oven bottom"),  # (the feet below it too)
        Box.axis_aligned([g.x0, g.y0, g.z1 - t], [g.x1, yp, g.z1], "oven top"),
        Box.axis_aligned([g.x0, g.y0 + t, g.z0 + t], [g.x0 + t, yp, g.z1 - t], "oven back"),
        Box.axis_aligned([g.x0, g.y0, g.z0 + t], [g.x1, g.y0 + t, g.z1 - t], "oven side"),
        Box.axis_aligned([g.x0, yp, 0.0], [g.face_x, g.y1, g.z1], "oven panel"),
    ]
    theta = oven.door_angle if oven.door_angle is not None else 0.0
    hinge = np.array([g.x1, g.y0, (g.z0 + g.z1) / 2])
    turn = _rot_z(-theta)  # the door swings out about its hinge (the -z axis of the oven)
    dt, length, height = s.door_thickness, g.door_len, s.height
    hy = length - 0.03
    for lo, hi, name in (([0.0, 0.0, -height / 2], [dt, length, height / 2], "oven door"),
                         ([dt, hy - 0.01, -0.09], [dt + 0.043, hy + 0.01, 0.09], "oven handle")):
        lo, hi = np.array(lo), np.array(hi)
        local.append(Box(hinge + turn @ ((lo + hi) / 2), turn, (hi - lo) / 2, name))
    base = oven.top - (s.feet + s.height)
    T = np.eye(4)
    T[:3, :3] = _rot_z(oven.yaw)
    T[:3, 3] = [oven.position[0], oven.position[1], base]
    return [b.moved(T) for b in local]


def object_boxes(positions: Mapping[str, np.ndarray], skip: Iterable[str] = ()) -> list[Box]:
    """Each object where it was last seen, as a box of its template's size (world frame)."""
    from sim.perception import TEMPLATES

    out = []
    for name, p in positions.items():
        t = TEMPLATES.get(name)
        if name in set(skip) or t is None:
            continue
        half = np.array([t.length / 2, t.length / 2, t.height / 2])  # (its yaw unknown: the longer side both ways)
        out.append(Box(np.asarray(p, float), np.eye(3), half, name))
    return out


def collision_scene(kitchen: KitchenModel, oven: OvenPercept | None, positions: Mapping[str, np.ndarray],
                    base_pose: tuple[float, float, float], skip: Iterable[str] = ()) -> SceneModel:
    """What the arm must keep clear of, as the robot knows it, in its base frame: the furniture of
    its map, the oven by its percept and model, the objects where they were seen (but ``skip``:
    the one held, the one to be grasped)."""
    x, y, yaw = base_pose
    to_base = np.eye(4)
    to_base[:3, :3] = _rot_z(-yaw)
    to_base[:3, 3] = -to_base[:3, :3] @ np.array([x, y, 0.0])
    boxes = [*kitchen.furniture, *object_boxes(positions, skip)]
    if oven is not None:
        boxes += oven_boxes(oven, kitchen.oven)
    near = [b for b in boxes if np.hypot(*(b.centre[:2] - [x, y])) - np.linalg.norm(b.half[:2]) < 1.6]  # the arm's reach
    return SceneModel([b.moved(to_base) for b in near])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
