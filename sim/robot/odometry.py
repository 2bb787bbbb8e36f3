"""Wheel odometry of the simulated base: the true base motion with a seeded drift."""

from __future__ import annotations

import numpy as np

from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.world2d import OdometryNoise, odometry_increment


class NoisyOdometry:
    """Wheel odometry from the true base motion: each reading adds the true motion since the last
    one, distorted by ``noise`` (seeded), to the odometry pose. The odom frame is where the
    world frame is at the first reading (the pose starts at the true one) and drifts from it;
    the navigation stack reads only differences."""

    def __init__(self, noise: OdometryNoise | None = None, seed: int = 0) -> None:
        self.noise = noise if noise is not None else OdometryNoise()
        self.rng = np.random.default_rng(seed)
        self.pose = Pose2D()
        self.origin: Pose2D | None = None  # the true pose at the first reading
        self._last_true: Pose2D | None = None

    def read(self, true: Pose2D) -> Pose2D:
        if self._last_true is None:
            self.pose = self.origin = true
        else:
            delta = self._last_true.between(true)
            if abs(delta.x) + abs(delta.y) + abs(delta.theta) > 1e-9:
                self.pose = self.pose.compose(odometry_increment(delta, self.noise, self.rng))
        self._last_true = true
        return self.pose

    def carried(self, true: Pose2D) -> None:
        """The base was put somewhere else without its wheels turning (a teleport, a kidnapping)."""
        self._last_true = true
