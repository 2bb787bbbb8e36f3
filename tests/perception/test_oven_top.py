"""An oven percept must explain the picture: its model's top lies where the picture shows the
top's plane (sim.perception.oven._top_explained; no simulator: a pinhole camera placed by hand
and a drawn mask). Looking down at a door opened wide, its top edge taken for the top's front
edge put an oven 35 cm in front of the real one, its door read 5 degrees open (the real one
89), and put_in refused the door as in the way (popcorn seed 45)."""

from __future__ import annotations

import math

import cv2
import numpy as np
from pinhole import aim, camera  # (tests/perception/pinhole.py)

from sim.env.oven import OvenGeometry
from sim.env.params import OvenSpec
from sim.perception.oven import _end_cut, _top_explained

GEOM = OvenGeometry(OvenSpec())
TOP = 0.80 + GEOM.s.feet + GEOM.s.height
OVEN, YAW = np.array([0.35, -2.12]), math.pi / 2


def _top_mask(frame, centre, yaw) -> np.ndarray:
    """The top's plane as the picture shows it: the model's top at the true pose, filled."""
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(GEOM.x0, GEOM.y0), (GEOM.x1, GEOM.y0), (GEOM.x1, GEOM.y1), (GEOM.x0, GEOM.y1)]
    px = [frame.project([centre[0] + x * c - y * s, centre[1] + x * s + y * c, TOP])[:2] for x, y in corners]
    mask = np.zeros(frame.depth.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(px).astype(np.int32)], 1)
    return mask > 0


def _looking(at_xy, from_xy=(0.32, -1.1), z=1.1):
    yaw, pitch = aim((*from_xy, z), (*at_xy, TOP))
    return camera(*from_xy, z, yaw, pitch)


def test_the_true_pose_explains_the_top_it_shows():
    frame = _looking(OVEN)
    assert _top_explained(frame, _top_mask(frame, OVEN, YAW), OVEN, YAW, TOP, GEOM)


def test_a_pose_35_cm_in_front_of_the_oven_does_not():
    frame = _looking(OVEN + [0.0, 0.2])
    wrong = OVEN + np.array([0.18, 0.34])
    assert not _top_explained(frame, _top_mask(frame, OVEN, YAW), wrong, math.radians(70), TOP, GEOM)


def test_a_top_out_of_the_picture_cannot_tell():
    frame = _looking(OVEN + [1.5, 0.0])  # the oven out of the picture to the left
    empty = np.zeros(frame.depth.shape, bool)
    assert _top_explained(frame, empty, OVEN, YAW, TOP, GEOM)


def _top_seen(cols, depth_beside=None):
    """A frame whose depth shows the oven's top as a band of rows 40-73 over ``cols`` (1.2 m
    off), the counter beyond it (2 m) or ``depth_beside`` (col, depth) just past one end; the
    top's pixels and how far along the top each lies (m, growing to the picture's left, as
    from the oven's panel towards its hinge seen from in front)."""
    frame = camera(0.0, 0.0, 1.1, 90.0, depth=2.0)
    frame.depth[40:74, cols[0]:cols[1] + 1] = 1.2
    if depth_beside is not None:
        col, depth = depth_beside
        frame.depth[30:80, col:col + 20] = depth
    mask = np.zeros(frame.depth.shape, bool)
    mask[40:74, cols[0]:cols[1] + 1] = True
    pix = np.argwhere(mask)
    return frame, pix, (cols[1] - pix[:, 1]) * 0.0025


def test_the_top_s_end_at_the_picture_s_border_is_cut_the_other_is_the_body_s():
    """Kitchen 94: the oven at the picture's left edge (its top's pixels from column 2) was put
    30 cm off along its front, by the end the border cut, and its door (87 degrees) read shut."""
    frame, pix, along = _top_seen((2, 80))
    assert _end_cut(frame, pix, along, float(along.max()))  # by the border
    assert not _end_cut(frame, pix, along, float(along.min()))  # the counter beyond: the body's end


def test_a_top_s_end_hidden_by_something_nearer_is_cut():
    frame, pix, along = _top_seen((100, 200), depth_beside=(201, 0.6))  # the hand just right of it
    assert _end_cut(frame, pix, along, float(along.min()))
    assert not _end_cut(frame, pix, along, float(along.max()))
