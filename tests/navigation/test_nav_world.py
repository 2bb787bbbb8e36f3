"""The 2D world: exact laser ranges, noisy odometry, contacts, people that move and wait."""

from __future__ import annotations

import math

import numpy as np

from kejia_bt.navigation.floorplan import two_room_flat
from kejia_bt.navigation.geometry import Pose2D, Rect
from kejia_bt.navigation.interfaces import BaseController
from kejia_bt.navigation.laser import LaserSpec
from kejia_bt.navigation.world2d import Obstacle, OdometryNoise, World2D, box, circle


def test_laser_ranges_are_exact_without_noise():
    plan = two_room_flat()
    w = World2D(plan, Pose2D(2.0, 4.0, 0.0), laser=LaserSpec(fov=2 * math.pi, beams=4, sigma=0.0))
    scan = w.laser_scan()
    # beams at -180, -90, 0, 90 deg: the west wall, the table, the middle wall, the counter
    assert np.allclose(scan.ranges, [2.0, 4.0 - 2.8, 4.95 - 2.0, 5.4 - 4.0])
    assert np.allclose(scan.points()[2], [2.95, 0.0])
    assert isinstance(w, BaseController)


def test_a_disc_and_a_box_show_in_the_scan_and_block_the_base():
    plan = two_room_flat()
    w = World2D(plan, Pose2D(2.0, 4.0, 0.0), obstacles=[Obstacle(circle(3.0, 4.0, 0.2)), Obstacle(box(2.0, 3.2, 0.2, 0.2))],
                laser=LaserSpec(fov=2 * math.pi, beams=4, sigma=0.0))
    assert np.allclose(w.laser_scan().ranges[[2, 1]], [0.8, 0.7])
    w.set_velocity(1.0, 0.0)
    for _ in range(40):
        w.step()
    assert w.pose.x < 3.0 - 0.2 - w.radius + 1e-9 and w.collisions > 0


def test_odometry_drifts_but_follows_the_motion():
    plan = two_room_flat()
    w = World2D(plan, Pose2D(1.0, 3.5, 0.0), odometry_noise=OdometryNoise(), seed=3)
    w.set_velocity(0.5, 0.0)
    for _ in range(50):
        w.step()
    true = Pose2D(1.0, 3.5, 0.0).between(w.pose)
    odom = w.odometry().pose
    assert abs(true.x - 2.4) < 1e-9  # steps at 0.1, 0.2 .. 0.5 m/s (1 m/s^2), then 45 at 0.5 m/s
    assert 0.001 < abs(odom.x - true.x) < 0.1


def test_a_person_walks_their_route_and_waits_for_the_robot():
    plan = two_room_flat()
    person = Obstacle(circle(3.0, 3.5), route=[(3.0, 1.0)], speed=0.5)
    w = World2D(plan, Pose2D(3.0, 2.6, math.pi / 2), obstacles=[person])
    for _ in range(30):
        w.step()
    cx, cy = person.shape_at().center
    assert cx == 3.0 and cy > 2.6 + w.radius + 0.2  # stopped in front of the robot
    w.teleport(Pose2D(1.0, 1.0, 0.0))
    for _ in range(60):
        w.step()
    assert person.shape_at().center == (3.0, 1.0)
    gone = Obstacle(Rect(0, 0, 1, 1), vanish=1.0)
    assert gone.active(0.5) and not gone.active(1.0)
