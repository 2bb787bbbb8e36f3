"""A planar laser scanner by PhysX raycasts, in the frame of Fetch's ``laser_link``.

Returns :class:`kejia_bt.navigation.interfaces.LaserScan`, the type the navigation stack reads
from its 2D world too. Rays that hit the robot itself are continued past it (PhysX returns only
the closest hit). Gaussian range noise is drawn from the scanner's own seeded RNG.
"""

from __future__ import annotations

import math

import numpy as np

from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.interfaces import LaserScan

#: Fetch's laser_link in base_link: 0.235 m ahead of the centre, 0.288 m above the floor
LASER_MOUNT = (0.235, 0.0, 0.288)


class PhysxLaser:
    """``beams`` rays spread over ``fov`` (centred ahead), up to ``range_max`` metres.

    Rays start where they leave a ``BASE_RADIUS`` circle around the base's centre: nothing the
    scanner could see lies inside the robot's own footprint."""

    BASE_RADIUS = 0.32

    def __init__(self, env, fov: float = math.radians(220), beams: int = 221, range_max: float = 8.0,
                 range_min: float = 0.05, sigma: float = 0.0, seed: int = 0) -> None:
        self.env = env
        self.fov, self.beams, self.range_max, self.range_min, self.sigma = fov, beams, range_max, range_min, sigma
        self.angles = np.linspace(-fov / 2, fov / 2, beams) if fov < 2 * math.pi else \
            np.linspace(-math.pi, math.pi, beams, endpoint=False)
        self.rng = np.random.default_rng(seed)
        self.robot_bodies = {link._objs[0] for link in env.agent.robot.get_links()}

    def _base(self) -> tuple[float, float, float]:
        q = self.env.agent.robot.get_qpos()[0].cpu().numpy()
        return float(q[0]), float(q[1]), float(q[2])

    def scan(self, time: float = 0.0) -> LaserScan:
        px = self.env.scene.px
        x, y, yaw = self._base()
        mx, my, mz = LASER_MOUNT
        origin = np.array([x + math.cos(yaw) * mx - math.sin(yaw) * my, y + math.sin(yaw) * mx + math.cos(yaw) * my, mz],
                          dtype=np.float32)
        ranges = np.full(self.beams, np.inf)
        centre = np.array([x, y, mz], dtype=np.float32)
        for i, a in enumerate(self.angles):
            d = np.array([math.cos(yaw + a), math.sin(yaw + a), 0.0], dtype=np.float32)
            # start where the ray leaves the base's footprint: a ray that starts inside a shape
            # "hits" it at distance 0 (PhysX), and the laser sits inside the base's hull
            oc = origin - centre
            b = float(np.dot(oc, d))
            travelled = -b + math.sqrt(max(0.0, b * b - (float(np.dot(oc, oc)) - self.BASE_RADIUS ** 2)))
            for _ in range(8):  # step past the robot's own links (the arm, the torso)
                hit = px.raycast(origin + d * travelled, d, self.range_max - travelled)
                if hit is None:
                    break
                if hit.component in self.robot_bodies:
                    travelled += max(hit.distance, 0.0) + 0.02
                    continue
                ranges[i] = travelled + hit.distance
                break
        if self.sigma > 0:
            finite = np.isfinite(ranges)
            ranges[finite] += self.rng.normal(0.0, self.sigma, int(finite.sum()))
        return LaserScan(angles=self.angles.copy(), ranges=ranges, range_max=self.range_max, range_min=self.range_min,
                         mount=Pose2D(mx, my, 0.0), time=time)


