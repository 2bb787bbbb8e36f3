"""The prior exploration: an operator's route driven through the flat while GMapping builds the map.

The paper's map comes from "a prior exploration by professional operators". Here the operator
is a route of way points; the robot follows it with the same VFH* follower the navigator uses,
steering by the mapper's own pose estimate (the best particle), never by the true pose, which
the 2D world keeps for scoring only.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.navigation.follower import FollowConfig, LocalObstacles, PathFollower
from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.occupancy import OccupancyMap
from kejia_bt.navigation.slam import GMapping, trail_error
from kejia_bt.navigation.world2d import World2D


@dataclass
class Exploration:
    """What an exploration produced.

    Attributes:
        map: the best particle's map.
        reached: whether the whole route was driven.
        time: world seconds driven.
        updates: filter updates; resamples: how many of them resampled.
        trail: true poses at each filter update; estimate: the best particle's trajectory.
        trajectory_error: RMS position (m) and heading (deg) error of ``estimate``.
        compute_s: wall seconds spent in the mapper.
    """

    map: OccupancyMap
    reached: bool
    time: float
    updates: int
    resamples: int
    trail: list[Pose2D] = field(default_factory=list)
    estimate: list[tuple[float, float, float]] = field(default_factory=list)
    trajectory_error: dict[str, float] = field(default_factory=dict)
    compute_s: float = 0.0
    memory: dict[str, int] = field(default_factory=dict)


def explore(world: World2D, slam: GMapping, route: Sequence[tuple[float, float]], *, speed: float = 0.4, turn: float = 0.6,
            reach: float = 0.15, time_limit: float = 600.0) -> Exploration:
    """Drive ``route`` (map-frame way points, visited in turn) while ``slam`` maps."""
    follower = PathFollower(FollowConfig(max_speed=speed, max_turn=turn, lookahead=0.6))
    obstacles = LocalObstacles()
    truth: list[Pose2D] = []
    spent = 0.0
    points = np.array(route, float)
    t0 = world.time
    pose = slam.estimate()
    follower.set_path(np.vstack(([[pose.x, pose.y]], points)))
    reached = False
    while world.time - t0 < time_limit:
        odom, scan = world.odometry(), world.laser_scan()
        t = _time.perf_counter()
        if slam.update(odom, scan):
            truth.append(world.pose)
        spent += _time.perf_counter() - t
        pose = slam.estimate(odom)
        obstacles.add(pose, scan)
        cmd = follower.step(pose, obstacles.points())
        end = points[-1]
        if cmd.remaining < reach and math.hypot(end[0] - pose.x, end[1] - pose.y) < reach:
            reached = True
            break
        world.set_velocity(cmd.linear, cmd.angular)
        world.step()
    world.stop()
    best = slam.best
    return Exploration(slam.best_map(), reached, world.time - t0, slam.updates, slam.resamples, truth, list(best.trail),
                       trail_error(best.trail, truth), spent, slam.memory())


def two_room_route() -> list[tuple[float, float]]:
    """An operator's tour of :func:`~kejia_bt.navigation.floorplan.two_room_flat` from its
    kitchen place: round the kitchen, through the door, round the bedroom, back."""
    return [(3.6, 4.4), (1.0, 4.4), (0.9, 1.5), (3.4, 1.2), (4.1, 2.45), (5.9, 2.45), (6.2, 1.0), (7.6, 2.2), (6.3, 3.2),
            (6.0, 4.7), (6.6, 2.6), (5.9, 2.45), (4.1, 2.45), (3.4, 3.6)]
