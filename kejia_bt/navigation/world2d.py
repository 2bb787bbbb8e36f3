"""The 2D world: a floor plan, people and moved chairs, a differential-drive base, a laser, odometry.

It is the physics the navigation stack is tested against. It implements
:class:`~kejia_bt.navigation.interfaces.BaseController`; its true pose is for scoring only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.navigation.floorplan import FloorPlan
from kejia_bt.navigation.geometry import Circle, Pose2D, Rect, Shape, wrap
from kejia_bt.navigation.interfaces import LaserScan, Odometry
from kejia_bt.navigation.laser import LaserSpec, simulate_scan


@dataclass(frozen=True)
class OdometryNoise:
    """Wheel odometry error: a random walk whose variance grows with the motion, plus a bias.

    Over a straight metre the position error has a standard deviation of ``sqrt(trans)`` metres
    and the heading ``sqrt(trans_rot)`` radians; over a turn of one radian the heading
    ``sqrt(rot)`` radians. ``scale`` and ``rot_scale`` are systematic (wheel radius, track width).
    """

    trans: float = 0.0004  # m^2 per m  (2 cm after 1 m)
    rot: float = 0.0006  # rad^2 per rad (1.4 deg after a turn of 1 rad)
    trans_rot: float = 0.0002  # rad^2 per m (0.8 deg after 1 m)
    scale: float = 0.005  # odometry reads 0.5 % long
    rot_scale: float = -0.01  # and turns read 1 % short


@dataclass(frozen=True)
class BaseLimits:
    """Speed and acceleration limits of the base (Fetch: 1 m/s, about 1.7 rad/s)."""

    linear: float = 1.0
    angular: float = 1.7
    linear_accel: float = 1.0
    angular_accel: float = 3.0


@dataclass
class Obstacle:
    """Something that is not on the map: a chair moved into the way, a person.

    It exists from ``appear`` to ``vanish`` (world time); from ``start`` on it walks along
    ``route`` at ``speed`` m/s, waits there, and stops while its next step would bring it
    within ``berth`` metres of the robot (people do not walk into robots).
    """

    shape: Shape
    appear: float = 0.0
    vanish: float = math.inf
    route: Sequence[tuple[float, float]] = ()
    speed: float = 0.0
    start: float = 0.0
    berth: float = 0.2
    _walked: float = field(default=0.0, repr=False)

    def active(self, t: float) -> bool:
        return self.appear <= t < self.vanish

    def shape_at(self, walked: float | None = None) -> Shape:
        s = self._walked if walked is None else walked
        if not self.route:
            return self.shape
        cx, cy = self.shape.center
        pts = [(cx, cy), *self.route]
        for (x0, y0), (x1, y1) in zip(pts, pts[1:], strict=False):
            seg = math.hypot(x1 - x0, y1 - y0)
            if s <= seg:
                f = s / seg if seg > 0 else 0.0
                return self.shape.moved(x0 + f * (x1 - x0) - cx, y0 + f * (y1 - y0) - cy)
            s -= seg
        return self.shape.moved(pts[-1][0] - cx, pts[-1][1] - cy)


def _penetrates(shape: Shape, x: float, y: float, radius: float) -> bool:
    return float(shape.distance(x, y)) < radius


class World2D:
    """A flat, a robot and its sensors, stepped at ``dt``.

    Args:
        plan: the static floor plan (what the map shows).
        start: the robot's true start pose.
        obstacles: things that are not on the map (they may move).
        laser: the scanner.
        odometry_noise: how odometry drifts from the true motion.
        dt: seconds per step.
        radius: the robot's footprint radius (Fetch: 0.28 m).
        holonomic: whether ``lateral`` velocities are obeyed.
    """

    def __init__(self, plan: FloorPlan, start: Pose2D, *, obstacles: Sequence[Obstacle] = (), laser: LaserSpec | None = None,
                 odometry_noise: OdometryNoise | None = None, limits: BaseLimits | None = None, dt: float = 0.1,
                 radius: float = 0.28, holonomic: bool = False, seed: int = 0) -> None:
        self.plan = plan
        self.pose = start
        self.obstacles = list(obstacles)
        self.laser = laser or LaserSpec()
        self.noise = odometry_noise if odometry_noise is not None else OdometryNoise()
        self.limits = limits or BaseLimits()
        self.dt = dt
        self.radius = radius
        self.holonomic = holonomic
        self.rng = np.random.default_rng(seed)
        self.tick = 0
        self.command = (0.0, 0.0, 0.0)
        self.velocity = (0.0, 0.0, 0.0)
        self.odom_pose = Pose2D()
        self.collisions = 0  # steps on which the base's own motion was stopped by contact
        self.travelled = 0.0
        self._scan: LaserScan | None = None

    # -- BaseController --------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.tick * self.dt

    def set_velocity(self, linear: float, angular: float, lateral: float = 0.0) -> None:
        self.command = (float(linear), float(lateral) if self.holonomic else 0.0, float(angular))

    def stop(self) -> None:
        self.command = (0.0, 0.0, 0.0)

    def laser_scan(self) -> LaserScan:
        if self._scan is None:
            self._scan = simulate_scan(self.laser, self.pose, self.shapes(), self.rng, self.time)
        return self._scan

    def odometry(self) -> Odometry:
        return Odometry(self.odom_pose, self.time)

    # -- the world --------------------------------------------------------------------------
    def shapes(self) -> list[Shape]:
        """Everything a laser sees now: the plan and the active obstacles."""
        t = self.time
        return [*self.plan.obstacles, *(o.shape_at() for o in self.obstacles if o.active(t))]

    def collides(self, pose: Pose2D, margin: float = 0.0) -> bool:
        return any(_penetrates(s, pose.x, pose.y, self.radius + margin) for s in self.shapes())

    def teleport(self, pose: Pose2D) -> None:
        """Carry the robot away (the kidnapped robot): odometry notices nothing."""
        self.pose = pose
        self._scan = None

    def step(self) -> None:
        """Advance one step: accelerate towards the command, move unless that touches something,
        integrate noisy odometry, move the people."""
        dt, lim = self.dt, self.limits
        v, vy, w = self.velocity
        cv, cvy, cw = self.command
        cv = float(np.clip(cv, -lim.linear, lim.linear))
        cvy = float(np.clip(cvy, -lim.linear, lim.linear))
        cw = float(np.clip(cw, -lim.angular, lim.angular))
        v += float(np.clip(cv - v, -lim.linear_accel * dt, lim.linear_accel * dt))
        vy += float(np.clip(cvy - vy, -lim.linear_accel * dt, lim.linear_accel * dt))
        w += float(np.clip(cw - w, -lim.angular_accel * dt, lim.angular_accel * dt))
        # exact arc for a differential drive (and a straight lateral part for a holonomic one)
        dth = w * dt
        if abs(dth) > 1e-9:
            fx, fy = math.sin(dth) / dth, (1 - math.cos(dth)) / dth
        else:
            fx, fy = 1.0, dth / 2
        local = Pose2D(v * dt * fx - vy * dt * fy, v * dt * fy + vy * dt * fx, dth)
        moved = self.pose.compose(local)
        t = self.time
        if any(_penetrates(s, moved.x, moved.y, self.radius) for s in self.shapes()) and not self.collides(self.pose):
            self.collisions += 1
            v = vy = 0.0
            # turning in place stays allowed (a disc turning touches nothing new)
            local = Pose2D(0.0, 0.0, dth)
            moved = self.pose.compose(local)
        self.velocity = (v, vy, w)
        self.travelled += math.hypot(local.x, local.y)
        self.pose = moved
        self.odom_pose = self.odom_pose.compose(self._odometry_increment(local))
        for o in self.obstacles:
            if o.route and o.active(t) and t >= o.start:
                nxt = o._walked + o.speed * dt
                if not _penetrates(o.shape_at(nxt), self.pose.x, self.pose.y, self.radius + o.berth):
                    o._walked = nxt
        self.tick += 1
        self._scan = None

    def _odometry_increment(self, true: Pose2D) -> Pose2D:
        return odometry_increment(true, self.noise, self.rng)


def odometry_increment(true: Pose2D, n: OdometryNoise, rng: np.random.Generator) -> Pose2D:
    """What wheel odometry reports for a true motion ``true`` (in the base frame at its start):
    the distance and the turn scaled by the systematic errors, plus random walks whose variance
    grows with them (see :class:`OdometryNoise`)."""
    trans = math.hypot(true.x, true.y)
    rot = abs(true.theta)
    dtrans = trans * (1 + n.scale)
    if trans > 0:
        dtrans += rng.normal(0.0, math.sqrt(n.trans * trans))
    drot = true.theta * (1 + n.rot_scale)
    var = n.rot * rot + n.trans_rot * trans
    if var > 0:
        drot += rng.normal(0.0, math.sqrt(var))
    if trans > 1e-12:
        ux, uy = true.x / trans, true.y / trans
    else:
        ux, uy = 1.0, 0.0
    return Pose2D(dtrans * ux, dtrans * uy, wrap(drot))


def circle(x: float, y: float, r: float = 0.22, name: str = "person") -> Circle:
    return Circle(x, y, r, name)


def box(x: float, y: float, w: float = 0.45, h: float = 0.45, name: str = "chair") -> Rect:
    return Rect.around(x, y, w, h, name)
