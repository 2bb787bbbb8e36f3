"""A simulated planar laser scanner: exact ray casting against rectangles and discs, plus noise."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.navigation.geometry import Circle, Pose2D, Rect, Shape
from kejia_bt.navigation.interfaces import LaserScan


@dataclass(frozen=True)
class LaserSpec:
    """The scanner: field of view, beams, range, noise, mount.

    Defaults are close to Fetch's SICK TiM571 (220 deg, 25 m) but with a wider view and fewer
    beams, which the two lasers and the depth camera of KeJia give together.

    Attributes:
        fov: field of view, radians, centred on the laser's x axis.
        beams: number of beams, evenly spread over ``fov`` (both ends included unless 360 deg).
        range_max, range_min: metres.
        sigma: standard deviation of the Gaussian range noise, metres.
        dropout: probability that a beam returns nothing.
        spurious: probability that a beam returns a uniformly random short range.
        mount: laser pose in the base frame.
    """

    fov: float = math.radians(270)
    beams: int = 271
    range_max: float = 8.0
    range_min: float = 0.05
    sigma: float = 0.01
    dropout: float = 0.0
    spurious: float = 0.0
    mount: Pose2D = field(default_factory=Pose2D)

    @property
    def angles(self) -> np.ndarray:
        full = self.fov >= 2 * math.pi - 1e-9
        return np.linspace(-self.fov / 2, self.fov / 2, self.beams, endpoint=not full)


def cast(origin: tuple[float, float], directions: np.ndarray, shapes: Sequence[Shape], range_max: float) -> np.ndarray:
    """Distance along each unit direction ``(B, 2)`` from ``origin`` to the first shape hit
    (``inf`` beyond ``range_max``). Rectangles by the slab test, discs by the quadratic;
    vectorised over beams x shapes."""
    ox, oy = origin
    dx, dy = directions[:, 0], directions[:, 1]
    best = np.full(len(directions), np.inf)
    rects = [s for s in shapes if isinstance(s, Rect)]
    circles = [s for s in shapes if isinstance(s, Circle)]
    if rects:
        r = np.array([[s.x0, s.y0, s.x1, s.y1] for s in rects])
        with np.errstate(divide="ignore", invalid="ignore"):
            ix = np.where(np.abs(dx) > 1e-12, 1.0 / dx, 1e12)[:, None]
            iy = np.where(np.abs(dy) > 1e-12, 1.0 / dy, 1e12)[:, None]
            tx0, tx1 = (r[None, :, 0] - ox) * ix, (r[None, :, 2] - ox) * ix
            ty0, ty1 = (r[None, :, 1] - oy) * iy, (r[None, :, 3] - oy) * iy
        tmin = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
        tmax = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
        hit = (tmax >= np.maximum(tmin, 0.0))
        t = np.where(hit, np.maximum(tmin, 0.0), np.inf)
        best = np.minimum(best, t.min(axis=1))
    if circles:
        c = np.array([[s.cx, s.cy, s.r] for s in circles])
        fx, fy = ox - c[None, :, 0], oy - c[None, :, 1]
        b = dx[:, None] * fx + dy[:, None] * fy
        cc = fx**2 + fy**2 - c[None, :, 2] ** 2
        disc = b * b - cc
        with np.errstate(invalid="ignore"):
            root = np.sqrt(disc)
        t = np.where(disc >= 0, -b - root, np.inf)
        t = np.where(cc <= 0, 0.0, np.where(t >= 0, t, np.inf))  # origin inside a disc: 0
        best = np.minimum(best, t.min(axis=1))
    best[best > range_max] = np.inf
    return best


def simulate_scan(spec: LaserSpec, pose: Pose2D, shapes: Sequence[Shape], rng: np.random.Generator, time: float = 0.0) -> LaserScan:
    """One sweep from the base pose ``pose`` against ``shapes``."""
    laser = pose.compose(spec.mount)
    angles = spec.angles
    world = angles + laser.theta
    ranges = cast((laser.x, laser.y), np.column_stack((np.cos(world), np.sin(world))), shapes, spec.range_max)
    hit = np.isfinite(ranges)
    if spec.sigma > 0:
        ranges[hit] += rng.normal(0.0, spec.sigma, int(hit.sum()))
    if spec.dropout > 0:
        ranges[rng.random(len(ranges)) < spec.dropout] = np.inf
    if spec.spurious > 0:
        bad = rng.random(len(ranges)) < spec.spurious
        ranges[bad] = rng.uniform(spec.range_min, spec.range_max, int(bad.sum()))
    ranges[ranges > spec.range_max] = np.inf
    return LaserScan(angles, ranges, spec.range_max, spec.range_min, spec.mount, time)
