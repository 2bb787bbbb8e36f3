"""What the navigation stack reads and drives: a laser scan, odometry, a base that takes velocities.

The 2D world (:class:`kejia_bt.navigation.world2d.World2D`) implements these protocols by ray
casting against a floor plan; the SAPIEN world implements the same ones from PhysX raycasts and
the Fetch base's joint readings. Frames: ``base`` is the robot's base frame (x forward, y left);
``odom`` is where the base's odometry integrates from (it drifts); ``map`` is the frame of the
occupancy map (and of the places). The navigation stack estimates ``map -> base`` itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from kejia_bt.navigation.geometry import Pose2D


@dataclass(frozen=True)
class LaserScan:
    """One planar laser sweep, as ROS's ``sensor_msgs/LaserScan``.

    Attributes:
        angles: beam angles in the laser frame, radians, shape ``(B,)``.
        ranges: metres, shape ``(B,)``; ``inf`` (or anything above ``range_max`` or below
            ``range_min``) means no return.
        range_max, range_min: the sensor's limits in metres.
        mount: the laser frame in the base frame (Fetch's sits 0.235 m ahead of the centre).
        time: world time of the sweep, seconds.
    """

    angles: np.ndarray
    ranges: np.ndarray
    range_max: float
    range_min: float = 0.05
    mount: Pose2D = field(default_factory=Pose2D)
    time: float = 0.0

    @property
    def valid(self) -> np.ndarray:
        """Mask of beams that returned."""
        r = self.ranges
        return np.isfinite(r) & (r >= self.range_min) & (r <= self.range_max)

    def points(self, only_valid: bool = True) -> np.ndarray:
        """Beam end points in the base frame, ``(K, 2)`` (returned beams only by default)."""
        keep = self.valid if only_valid else np.ones(len(self.ranges), bool)
        r, a = self.ranges[keep], self.angles[keep] + self.mount.theta
        return np.column_stack((self.mount.x + r * np.cos(a), self.mount.y + r * np.sin(a)))


@dataclass(frozen=True)
class Odometry:
    """The base's own estimate of its pose in the ``odom`` frame (wheel encoders, IMU).

    Only differences between two readings carry information; the navigation stack never trusts
    the absolute value.
    """

    pose: Pose2D
    time: float = 0.0


@runtime_checkable
class ScanOdometrySource(Protocol):
    """A laser scan and odometry, read once per control step."""

    def laser_scan(self) -> LaserScan:
        """The latest full sweep."""
        ...

    def odometry(self) -> Odometry:
        """The latest odometry reading."""
        ...


@runtime_checkable
class BaseController(ScanOdometrySource, Protocol):
    """A mobile base: sensors plus a velocity command that holds until the next one.

    ``set_velocity(linear, angular)`` sets forward speed (m/s) and yaw rate (rad/s) in the base
    frame; a holonomic base may take ``lateral`` too (a differential drive ignores it). The
    command is applied over the world's next step and kept until replaced; ``stop()`` is
    ``set_velocity(0, 0)``.
    """

    def set_velocity(self, linear: float, angular: float, lateral: float = 0.0) -> None: ...

    def stop(self) -> None: ...
