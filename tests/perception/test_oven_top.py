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
from sim.perception.oven import _top_explained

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
