"""Where the robot (or a person) sets an object down on the counter: off the oven and out of its
door's swing, whichever way the oven faces (no simulator: the kitchen's model only)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("sapien", reason="the sim extra (sapien) is not installed")

from kejia_bt.navigation.geometry import Pose2D  # noqa: E402
from sim.env.params import Layout  # noqa: E402


@pytest.fixture(scope="module")
def kitchen():
    from sim.env.oven import OvenGeometry
    from sim.env.params import OvenSpec
    from sim.scene import KitchenModel

    return KitchenModel.of(Layout(), OvenGeometry(OvenSpec()))


def _in_door_reach(kitchen, spot, oven_xy, yaw) -> bool:
    """Whether ``spot`` is within the door's length of its hinge (where the door, opened to its
    limit, and the hand going round its edge to sweep it open, pass)."""
    return bool(np.linalg.norm(np.asarray(spot) - kitchen.door_hinge(oven_xy, yaw)) < kitchen.oven.door_len)


def test_the_hinge_is_on_the_oven_front_left_edge(kitchen):
    # the oven faces +y: its local -y (the hinge's side) is the world's +x
    hinge = kitchen.door_hinge((0.35, -2.12), math.pi / 2)
    g = kitchen.oven
    assert hinge == pytest.approx([0.35 - g.y0, -2.12 + g.face_x])


@pytest.mark.parametrize("yaw", [math.pi / 2 - 0.08, math.pi / 2, math.pi / 2 + 0.08])
@pytest.mark.parametrize("stand_x", [0.35, 0.7, 0.9])
def test_a_spot_set_down_near_the_robot_is_never_in_the_door_swing(kitchen, yaw, stand_x):
    oven = (0.35, -2.12)
    robot = Pose2D(stand_x, -1.4, -math.pi / 2)
    spot = kitchen.free_spot("counter", robot, [], oven, yaw)
    assert not _in_door_reach(kitchen, spot, oven, yaw), spot
    assert np.linalg.norm(np.asarray(spot) - oven) >= 0.42
    counter = kitchen.surface("counter")
    assert counter.x[0] <= spot[0] <= counter.x[1] and counter.y[0] <= spot[1] <= counter.y[1]


def test_the_spot_nearest_the_robot_by_the_oven_is_on_the_side_away_from_the_hinge(kitchen):
    # (on the hinge's side, the nearest free spots beside the oven are within the door's reach)
    spot = kitchen.free_spot("counter", Pose2D(0.35, -1.4, -math.pi / 2), [], (0.35, -2.12), math.pi / 2)
    assert spot[0] < 0.35


def test_without_a_percept_of_the_oven_its_pose_by_the_map_is_used(kitchen):
    robot = Pose2D(0.35, -1.4, -math.pi / 2)
    assert kitchen.free_spot("counter", robot, [], kitchen.oven_home) == \
        kitchen.free_spot("counter", robot, [], kitchen.oven_home, kitchen.oven_home_yaw)


def test_others_are_kept_clear_of_and_a_full_surface_is_refused(kitchen):
    robot = Pose2D(0.35, -1.4, -math.pi / 2)
    first = kitchen.free_spot("counter", robot, [], (0.35, -2.12), math.pi / 2)
    second = kitchen.free_spot("counter", robot, [first], (0.35, -2.12), math.pi / 2)
    assert np.linalg.norm(np.asarray(second) - first) >= 0.14
    counter = kitchen.surface("counter")
    crowd = [(x, y) for x in np.linspace(*counter.x, 40) for y in np.linspace(*counter.y, 12)]
    with pytest.raises(LookupError, match="no free spot on the counter"):
        kitchen.free_spot("counter", robot, crowd, (0.35, -2.12), math.pi / 2)
