"""What stands in the oven is not the oven's own walls (sim.perception.oven.cavity_contents; no
simulator: the points of a picture laid out by hand). With the oven's pose a centimetre off, the
control panel's green inner wall lay inside the cavity's box and was taken for the bottle in the
oven: the plan was thrown away for a take_out of a bottle standing on the counter (popcorn seed 37)."""

from __future__ import annotations

import math

import numpy as np
from pinhole import camera  # (tests/perception/pinhole.py)

from sim.env.oven import OvenGeometry
from sim.env.params import OvenSpec
from sim.perception import OvenPercept
from sim.perception.oven import cavity_contents, local_to_world

GEOM = OvenGeometry(OvenSpec())
OVEN = OvenPercept(position=np.array([0.0, 0.0]), yaw=0.0, top=0.80 + GEOM.s.feet + GEOM.s.height,
                   door_angle=math.pi / 2, display=None)
FLOOR = OVEN.top - (GEOM.s.feet + GEOM.s.height) + GEOM.cavity_lo[2]
GREEN = (40, 200, 40)  # RGB: the bottle's hue (60 in OpenCV's 0..180), and the panel's


def _world(local_xy: np.ndarray, z: np.ndarray) -> np.ndarray:
    xy = local_to_world(local_xy.reshape(-1, 2), OVEN)
    return np.column_stack([xy, z.reshape(-1)])


def _picture(*, wall: float | None = None, bottle: tuple[float, float] | None = None, pen: bool = False):
    """The cavity's floor in rows 0-19, then blocks of 20 x 20 pixels: a sheet at local y =
    ``wall`` from the floor up, a bottle's front half standing at ``bottle``, a pen lying along
    the back wall."""
    frame = camera(0.9, 0.0, 1.3, 180.0, 35.0)
    w = 60
    pts = np.full(frame.depth.shape + (3,), np.nan, np.float32)  # (no return beyond the blocks)
    rgb = frame.rgb
    rgb[:] = 230
    lo, hi = GEOM.cavity_lo, GEOM.cavity_hi
    gx, gy = np.meshgrid(np.linspace(lo[0] + 0.02, hi[0] - 0.02, w), np.linspace(lo[1] + 0.02, hi[1] - 0.02, 20))
    pts[:20, :w] = _world(np.stack([gx, gy], -1), np.full(gx.shape, FLOOR)).reshape(20, w, 3)
    s = np.linspace(0.0, 1.0, 20)
    a, b = np.meshgrid(s, s)
    if wall is not None:  # the panel block's inner face: along the cavity, floor to ceiling
        x = lo[0] + 0.02 + a * (hi[0] - lo[0] - 0.04)
        pts[20:40, :20] = _world(np.stack([x, np.full(x.shape, wall)], -1), FLOOR + 0.01 + b * 0.19).reshape(20, 20, 3)
        rgb[20:40, :20] = GREEN
    if bottle is not None:  # an upright cylinder's half facing the door (+x)
        t = (a - 0.5) * math.pi
        r = 0.032
        xy = np.stack([bottle[0] + r * np.cos(t), bottle[1] + r * np.sin(t)], -1)
        pts[20:40, 30:50] = _world(xy, FLOOR + 0.01 + b * 0.19).reshape(20, 20, 3)
        rgb[20:40, 30:50] = GREEN
    if pen:  # a pen of 1.2 cm lying along y against the back wall
        t = b * math.pi
        xy = np.stack([lo[0] + 0.006 + 0.006 * np.cos(t), -0.05 + a * 0.14], -1)
        pts[40:60, :20] = _world(xy, FLOOR + 0.006 + 0.006 * np.sin(t)).reshape(20, 20, 3)
        rgb[40:60, :20] = (200, 40, 160)
    return frame, pts


def _found(frame, pts):
    contents, seen = cavity_contents(frame, pts, OVEN, GEOM)
    assert seen > 0
    return sorted(d.category or "?" for d in contents)


def test_the_panel_wall_seen_a_centimetre_inside_is_not_the_bottle():
    frame, pts = _picture(wall=GEOM.cavity_hi[1] - 0.011)
    assert _found(frame, pts) == []


def test_the_side_wall_and_a_bottle_standing_inside():
    frame, pts = _picture(wall=GEOM.cavity_lo[1] + 0.012, bottle=(0.0, -0.05))
    assert _found(frame, pts) == ["bottle"]


def test_a_pen_lying_against_the_back_wall_is_still_found():
    frame, pts = _picture(pen=True)
    assert _found(frame, pts) == ["pen"]
