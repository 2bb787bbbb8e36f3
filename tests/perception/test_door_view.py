"""When a look may change what the robot believes of the oven's door: only when the picture holds
the oven's front from corner to corner and the door by its hinge (no simulator: a pinhole camera
placed by hand). From a base turned away, the oven at the picture's left edge, the door wide
open out of the picture and only the panel in it, the door was read shut (seed 3 of the popcorn
task) and the plan was thrown away."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("cv2", reason="the perception extra (opencv) is not installed")

from pinhole import W, aim, camera  # noqa: E402  (tests/perception/pinhole.py)

from sim.belief import Belief  # noqa: E402
from sim.perception import OvenPercept  # noqa: E402

OVEN = OvenPercept(position=np.array([0.35, -2.09]), yaw=math.radians(93.7), top=1.14,
                   door_angle=0.0, display="idle")


class _OvenModel:
    """The oven's model as perception and the belief use it (sim.env.oven.OvenGeometry's numbers)."""

    class s:
        height = 0.32

    face_x = 0.18 + 0.025
    y0, y1 = -0.25, 0.25
    door_len = 0.368


def _belief() -> Belief:
    b = Belief.__new__(Belief)  # (what the check reads: the oven's model and where the hand is)
    b.oven_model = _OvenModel()
    b._hand = np.full(3, np.inf)
    b._arm = np.empty((0, 3))
    b.oven = None
    return b


def _aim(x, y, z=1.1):
    """The yaw and pitch (degrees) that look from (x, y, z) at the oven's front middle."""
    return aim((x, y, z), (OVEN.position[0], OVEN.position[1] + 0.2, 0.98))


@pytest.mark.parametrize("x, y", [(0.32, -1.10), (0.32, -0.80), (0.35, -0.65), (0.10, -0.90), (0.50, -0.80)])
def test_the_oven_in_the_middle_of_the_picture_is_read(x, y):
    yaw, pitch = _aim(x, y)
    assert _belief()._door_in_view(camera(x, y, 1.1, yaw, pitch), OVEN)


@pytest.mark.parametrize("turn", [-22.0, 22.0])
def test_the_oven_at_the_picture_s_edge_is_not_read(turn):
    # the base turned 22 degrees from the oven: one front corner out of the picture
    yaw, pitch = _aim(0.32, -0.72)
    assert not _belief()._door_in_view(camera(0.32, -0.72, 1.1, yaw + turn, pitch), OVEN)


def test_the_hinge_side_cut_off_is_not_read_although_the_oven_s_middle_is_in_view():
    # the oven's centre well inside the picture (the old test's condition), its hinge corner not
    x, y = 0.32, -0.72
    yaw, pitch = _aim(x, y)
    b = _belief()
    for turn in [*np.linspace(0.0, 30.0, 61), *np.linspace(0.0, -30.0, 61)]:
        frame = camera(x, y, 1.1, yaw + turn, pitch)
        hinge_u = frame.project(b._door_extent(OVEN)[0])[0]
        if not 0 <= hinge_u < W:
            centre_u = frame.project([*OVEN.position, OVEN.top - 0.16])[0]
            assert 0.15 * W <= centre_u < 0.85 * W  # the old check let this picture through
            assert not b._door_in_view(frame, OVEN)
            return
    pytest.fail("no turn put the hinge out of the picture")


def test_a_hand_in_front_of_the_oven_stops_the_reading():
    x, y = 0.32, -1.10
    yaw, pitch = _aim(x, y)
    b = _belief()
    b._hand = np.array([0.35, -1.6, 1.0])  # between the camera and the oven's front
    assert not b._door_in_view(camera(x, y, 1.1, yaw, pitch), OVEN)


def _open_door_scene():
    """The oven's door at 80 degrees, the camera where the robot stands to put a cup in."""
    oven = OvenPercept(position=OVEN.position, yaw=OVEN.yaw, top=OVEN.top, door_angle=math.radians(80), display="idle")
    x, y = 0.32, -1.10
    yaw, pitch = _aim(x, y)
    b = _belief()
    b.oven = oven
    b._hand = np.array([0.35, -3.0, 0.2])  # (the hand itself out of the way)
    return b, camera(x, y, 1.1, yaw, pitch), oven


def test_the_forearm_before_the_open_door_stops_the_reading():
    # put_in: the hand in the oven, the forearm before the door that stands out beside it (the
    # door at 80 degrees was read at 55, and the tuck planned round a door where there was none)
    b, frame, oven = _open_door_scene()
    g = b.oven_model
    from sim.perception.oven import local_to_world

    theta = oven.door_angle
    mid = local_to_world(np.array([(g.face_x + 0.5 * g.door_len * math.sin(theta),
                                    g.y0 + 0.5 * g.door_len * math.cos(theta))]), oven)[0]
    camera_xy = np.array([0.32, -1.10])
    before = camera_xy + 0.6 * (mid - camera_xy)  # on the line of sight to the door's middle, nearer
    b._arm = np.array([[before[0], before[1], OVEN.top - 0.12]])
    assert b._arm_before_door(frame, oven)
    assert not b._door_in_view(frame, oven)


def test_an_arm_tucked_below_the_picture_leaves_the_door_read():
    b, frame, oven = _open_door_scene()
    b._arm = np.array([[0.32, -1.0, 0.6], [0.30, -1.05, 0.75]])  # by the robot's body, low
    assert not b._arm_before_door(frame, oven)
    assert b._door_in_view(frame, oven)
