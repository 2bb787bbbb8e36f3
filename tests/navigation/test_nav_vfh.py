"""VFH*: the histogram, the candidate directions, and steering round an obstacle the map lacks."""

from __future__ import annotations

import math

import numpy as np

from kejia_bt.navigation.floorplan import two_room_flat
from kejia_bt.navigation.follower import FollowConfig, LocalObstacles, PathFollower
from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.vfh import VFHStar
from kejia_bt.navigation.world2d import Obstacle, World2D, box, circle


def test_histogram_blocks_the_obstacle_and_a_narrow_gap_gives_its_middle():
    v = VFHStar()
    wall = np.column_stack((np.full(21, 0.6), np.linspace(-0.5, 0.5, 21)))
    blocked = v.binary(v.polar(0.0, 0.0, wall), None)
    assert blocked[0] and not blocked[36]  # ahead blocked, behind free
    assert v.steer(0.0, 0.0, 0.0, np.zeros((0, 2)), (3.0, 0.0)).direction == 0.0
    # a door: jambs 0.9 m apart, 0.6 m ahead; the only candidate is straight through
    jambs = np.array([[0.6, y] for y in np.linspace(0.45, 1.5, 15)] + [[0.6, -y] for y in np.linspace(0.45, 1.5, 15)])
    st = v.steer(0.0, 0.0, 0.0, jambs, (3.0, 0.0))
    assert st.direction is not None and abs(math.remainder(st.direction, 2 * math.pi)) < math.radians(6)


def drive(world: World2D, goal: tuple[float, float], steps: int = 300) -> tuple[bool, float]:
    """Follow a straight path with VFH* on the true pose; return (reached, nearest approach to
    anything)."""
    follower = PathFollower(FollowConfig(max_speed=0.5))
    follower.set_path(np.array([[world.pose.x, world.pose.y], goal]))
    memory = LocalObstacles()
    nearest = math.inf
    for _ in range(steps):
        memory.add(world.pose, world.laser_scan())
        cmd = follower.step(world.pose, memory.points())
        if cmd.remaining < 0.1:
            return True, nearest
        world.set_velocity(cmd.linear, cmd.angular)
        world.step()
        nearest = min(nearest, min(float(s.distance(world.pose.x, world.pose.y)) for s in world.shapes()) - world.radius)
    return False, nearest


def test_vfh_star_steers_round_a_chair_that_is_not_on_the_map():
    plan = two_room_flat()
    world = World2D(plan, Pose2D(0.9, 3.8, 0.0), obstacles=[Obstacle(box(2.3, 3.8, 0.5, 0.5))], seed=1)
    reached, nearest = drive(world, (4.2, 3.8))
    assert reached and world.collisions == 0 and nearest > 0.02


def test_vfh_star_passes_a_person_walking_across():
    plan = two_room_flat()
    person = Obstacle(circle(2.6, 1.2), route=[(2.6, 4.8)], speed=0.4, start=1.0)
    world = World2D(plan, Pose2D(0.9, 3.8, 0.0), obstacles=[person], seed=2)
    reached, _ = drive(world, (4.2, 3.8), steps=400)
    assert reached and world.collisions == 0
