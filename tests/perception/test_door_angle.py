"""The oven door's angle from the points a depth camera sees on it (sim.perception.oven): the
outer face (the door ajar, seen from in front) stands the door's thickness off the hinge's line;
the inner face (a door wide open, seen from in front of the cavity) lies on it. Reading a wide
open door as if its outer face were seen put it 7-10 degrees short, and the arm's model of the
door into the hand's way."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.env.oven import OvenGeometry
from sim.env.params import OvenSpec
from sim.perception.frame import OvenPercept
from sim.perception.oven import _door_angle

GEOM = OvenGeometry(OvenSpec())
OVEN = OvenPercept(position=np.array([0.0, 0.0]), yaw=0.0, top=0.0, door_angle=None, display=None)


def face_points(angle: float, outer: bool, noise: float = 0.002, seed: int = 0) -> np.ndarray:
    """A grid of points on the door's outer face (with its handle bar) or inner face at
    ``angle`` (oven frame = world), with depth noise."""
    s = GEOM.s
    hinge = np.array([GEOM.x1, GEOM.y0])
    along = np.array([math.sin(angle), math.cos(angle)])
    out = np.array([math.cos(angle), -math.sin(angle)])
    r = np.linspace(0.11, GEOM.door_len - 0.01, 40)
    z = np.linspace(s.feet + 0.07, s.feet + s.height - 0.07, 12)
    xy = hinge + r[:, None] * along + (s.door_thickness if outer else 0.0) * out
    if outer:  # the bar, 3-4 cm proud of the face, 3 cm from the free edge
        bar = hinge + (GEOM.door_len - 0.03) * along + (s.door_thickness + 0.043) * out
        xy = np.vstack([xy, bar + np.linspace(-0.01, 0.01, 4)[:, None] * along])
    pts = np.array([[x, y, h] for x, y in xy for h in z])
    rng = np.random.default_rng(seed)
    return pts + rng.normal(0.0, noise, pts.shape)


@pytest.mark.parametrize("degrees", [60, 75, 80, 90, 100])
def test_the_inner_face_gives_the_angle(degrees):
    a = math.radians(degrees)
    assert _door_angle(face_points(a, outer=False), OVEN, GEOM, 0.0) == pytest.approx(a, abs=math.radians(1.5))


@pytest.mark.parametrize("degrees", [8, 20, 35, 70, 80])
def test_the_outer_face_gives_the_angle_despite_the_handle(degrees):
    a = math.radians(degrees)
    assert _door_angle(face_points(a, outer=True), OVEN, GEOM, 0.0) == pytest.approx(a, abs=math.radians(1.5))


def test_the_panel_s_side_across_the_gap_is_no_door():
    """Kitchen 94: with the door opened wide out of the picture, the panel's side (the strip
    facing the door's free end, between the body's front and the panel's face) read as a door
    shut: 0 degrees for 87. A strip is no reading: the door is not seen."""
    s = GEOM.s
    ys = np.linspace(GEOM.y0 + GEOM.door_len - 0.008, GEOM.y0 + GEOM.door_len, 4)
    xs = np.linspace(GEOM.x1 + 0.013, GEOM.x1 + s.door_thickness, 6)
    zs = np.linspace(s.feet + 0.07, s.feet + s.height - 0.07, 30)
    pts = np.array([[x, y, z] for x in xs for y in ys for z in zs])
    assert _door_angle(pts, OVEN, GEOM, 0.0) is None


def test_a_door_seen_over_a_few_centimetres_only_is_not_read():
    pts = face_points(math.radians(30), outer=True)
    r = np.linalg.norm(pts[:, :2] - [GEOM.x1, GEOM.y0], axis=1)
    assert _door_angle(pts[(r > 0.20) & (r < 0.23)], OVEN, GEOM, 0.0) is None
    assert _door_angle(pts[r > 0.15], OVEN, GEOM, 0.0) == pytest.approx(math.radians(30), abs=math.radians(1.5))
