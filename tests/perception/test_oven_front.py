"""The oven's pose refined from its front face (sim.perception.oven): the control panel's face
is found even when the pose from the top's back edge puts it 5-12 cm off. With the oven pushed
back against the wall (closing the door pushed it there), the wall's points joined the top's
back edge, the pose fell 9 cm behind the oven, the front was not found, and no oven was seen
from then on: wait saw no display and the popcorn task gave up (kitchen seed 6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.env.oven import OvenGeometry
from sim.env.params import OvenSpec
from sim.perception.oven import _face_offset, _refine_with_front

GEOM = OvenGeometry(OvenSpec())
S = GEOM.s
BASE = 0.80  # the counter's height


def front_points(noise: float = 0.002, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 1, 3) and normals on the oven's front (closed door and panel) and on its right
    side wall, the oven at the origin facing +x; the normals of vertical faces."""
    ys = np.linspace(GEOM.y0 + 0.01, GEOM.y1 - 0.01, 50)
    zs = np.linspace(BASE + S.feet + 0.05, BASE + S.feet + S.height - 0.05, 15)
    front = np.array([[GEOM.face_x, y, z] for y in ys for z in zs])
    xs = np.linspace(GEOM.x0 + 0.02, GEOM.x1 - 0.02, 20)
    side = np.array([[x, GEOM.y1, z] for x in xs for z in zs])
    pts = np.vstack([front, side])
    pts = pts + np.random.default_rng(seed).normal(0.0, noise, pts.shape)
    normals = np.vstack([np.tile([1.0, 0.0, 0.0], (len(front), 1)), np.tile([0.0, 1.0, 0.0], (len(side), 1))])
    return pts[:, None, :], normals[:, None, :]


@pytest.mark.parametrize("off", [-0.12, -0.09, -0.05, 0.06, 0.10])
def test_a_pose_off_along_the_front_is_brought_onto_the_face(off):
    pts, normals = front_points()
    centre, yaw, found = _refine_with_front(pts, np.array([off, 0.0]), 0.0, GEOM, BASE, normals=normals)
    assert found
    assert centre == pytest.approx([0.0, 0.0], abs=0.01) and abs(yaw) < math.radians(2)


def test_a_face_where_the_pose_puts_it_is_not_moved():
    pts, normals = front_points()
    local = pts[:, 0, :2]
    assert _face_offset(local, GEOM) == 0.0
    centre, _, found = _refine_with_front(pts, np.array([0.01, 0.0]), 0.0, GEOM, BASE, normals=normals)
    assert found and centre == pytest.approx([0.0, 0.0], abs=0.01)


def test_no_face_within_reach_is_no_face():
    pts, normals = front_points()
    _, _, found = _refine_with_front(pts, np.array([-0.40, 0.0]), 0.0, GEOM, BASE, normals=normals)
    assert not found
    few = pts[::40]
    assert _face_offset(few[:, 0, :2] - [0.09, 0.0], GEOM) == 0.0  # too few points to tell
