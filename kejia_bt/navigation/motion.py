"""The odometry motion model, sampled for many particles at once (Thrun et al., Table 5.6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kejia_bt.navigation.geometry import Pose2D, wrap


@dataclass(frozen=True)
class MotionNoise:
    """How far the true motion may stray from odometry: variances that grow with the motion.

    The motion between two odometry readings is a turn ``rot1``, a straight ``trans`` and a turn
    ``rot2``; each gets Gaussian noise whose variance is linear in the motion (a random walk, as
    wheel slip accumulates), plus a floor.
    """

    trans_per_m: float = 0.001  # m^2 of translation variance per metre
    trans_per_rad: float = 0.0001  # m^2 per radian turned
    rot_per_rad: float = 0.002  # rad^2 per radian turned
    rot_per_m: float = 0.0008  # rad^2 per metre driven
    floor_xy: float = 0.002  # m, standard deviation added to every sample
    floor_theta: float = 0.002  # rad

    def scaled(self, k: float) -> MotionNoise:
        return MotionNoise(self.trans_per_m * k, self.trans_per_rad * k, self.rot_per_rad * k, self.rot_per_m * k,
                           self.floor_xy * math.sqrt(k), self.floor_theta * math.sqrt(k))


def decompose(before: Pose2D, after: Pose2D) -> tuple[float, float, float]:
    """``(rot1, trans, rot2)`` between two odometry poses; ``trans < 0`` for backward motion."""
    dx, dy = after.x - before.x, after.y - before.y
    trans = math.hypot(dx, dy)
    rot1 = wrap(math.atan2(dy, dx) - before.theta) if trans > 1e-6 else 0.0
    if abs(rot1) > math.pi / 2:  # driving backwards
        rot1, trans = wrap(rot1 - math.pi), -trans
    rot2 = wrap(after.theta - before.theta - rot1)
    return rot1, trans, rot2


def sample(poses: np.ndarray, before: Pose2D, after: Pose2D, noise: MotionNoise, rng: np.random.Generator) -> np.ndarray:
    """Move particles ``(N, 3)`` by the odometry motion ``before -> after``, with noise (new array)."""
    rot1, trans, rot2 = decompose(before, after)
    n = len(poses)
    at, a1, a2 = abs(trans), abs(rot1), abs(rot2)
    s1 = math.sqrt(noise.rot_per_rad * a1 + noise.rot_per_m * at / 2)
    st = math.sqrt(noise.trans_per_m * at + noise.trans_per_rad * (a1 + a2))
    s2 = math.sqrt(noise.rot_per_rad * a2 + noise.rot_per_m * at / 2)
    r1 = rot1 + rng.normal(0.0, 1.0, n) * s1
    tr = trans + rng.normal(0.0, 1.0, n) * st
    r2 = rot2 + rng.normal(0.0, 1.0, n) * s2
    out = np.empty_like(poses)
    heading = poses[:, 2] + r1
    out[:, 0] = poses[:, 0] + tr * np.cos(heading) + rng.normal(0.0, noise.floor_xy, n)
    out[:, 1] = poses[:, 1] + tr * np.sin(heading) + rng.normal(0.0, noise.floor_xy, n)
    out[:, 2] = wrap(heading + r2 + rng.normal(0.0, noise.floor_theta, n))
    return out


def moved(before: Pose2D, after: Pose2D) -> tuple[float, float]:
    """Distance and absolute turn between two poses."""
    return before.distance(after), abs(wrap(after.theta - before.theta))
