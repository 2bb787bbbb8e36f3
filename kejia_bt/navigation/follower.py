"""Following way points with VFH*: a carrot on the path, the live obstacles, a velocity command."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from kejia_bt.navigation.geometry import Pose2D, wrap
from kejia_bt.navigation.interfaces import LaserScan
from kejia_bt.navigation.vfh import VfhConfig, VFHStar


class LocalObstacles:
    """The scan points of the last ``keep`` scans in the map frame: what VFH* steers around
    (a short memory covers the laser's blind sector while the base turns)."""

    def __init__(self, keep: int = 6, every: int = 2) -> None:
        self.scans: deque[np.ndarray] = deque(maxlen=keep)
        self.every = every

    def add(self, pose: Pose2D, scan: LaserScan) -> np.ndarray:
        pts = pose.transform(scan.points()[:: self.every])
        self.scans.append(pts)
        return pts

    def points(self) -> np.ndarray:
        return np.vstack(self.scans) if self.scans else np.zeros((0, 2))

    def clear(self) -> None:
        self.scans.clear()


@dataclass(frozen=True)
class FollowConfig:
    """How the path is followed.

    Attributes:
        lookahead, min_lookahead: distance along the path to the carrot VFH* steers to (m); it
            shrinks to twice the robot's clearance in narrow places (doors), down to the minimum.
        max_speed, max_turn: limits of the command (m/s, rad/s).
        accel: braking deceleration assumed when limiting speed by the free distance (m/s^2).
        stop_distance: stop when the free distance ahead falls below this (m).
        turn_gain: yaw rate per radian of heading error.
        turn_in_place: above this heading error (rad) the base only turns.
        creep_speed, creep_angle: where VFH* finds no opening, or steers more than
            ``creep_angle`` off the path, but an opening without the safety distance lies within
            ``creep_angle`` of the path (a narrow gap), the base creeps through it at
            ``creep_speed``; only on paths planned with the live obstacles (:attr:`PathFollower.creep`).
        escape_turn: with no way ahead, the base turns towards the path at up to this rate.
        near_speed, near_gain: speed limit ``near_speed + near_gain * gap`` where ``gap`` is the
            distance from the robot's safety circle to the nearest scan point.
    """

    lookahead: float = 0.8
    min_lookahead: float = 0.3
    max_speed: float = 0.7
    max_turn: float = 1.2
    accel: float = 0.6
    stop_distance: float = 0.06
    turn_gain: float = 1.8
    turn_in_place: float = math.radians(50)
    creep_speed: float = 0.15
    creep_angle: float = math.radians(45)
    escape_turn: float = 0.5
    near_speed: float = 0.15
    near_gain: float = 1.5


class PolylinePath:
    """A path of way points: arc length, projection, points ahead."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.asarray(points, float)
        seg = np.diff(self.points, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate(([0.0], np.cumsum(self.seg_len)))
        self.length = float(self.cum[-1])

    def project(self, x: float, y: float, after: float = 0.0, ahead: float = 1.5) -> float:
        """Arc length of the nearest point of the path within ``[after - 0.5, after + ahead]``
        metres (a path that passes the same place twice is followed in order)."""
        if len(self.seg_len) == 0:
            return 0.0
        a = self.points[:-1]
        d = np.diff(self.points, axis=0)
        L = np.maximum(self.seg_len, 1e-12)
        # each segment's part inside the window, and the nearest point of that part
        t_lo = np.clip((after - 0.5 - self.cum[:-1]) / L, 0.0, 1.0)
        t_hi = np.clip((after + ahead - self.cum[:-1]) / L, 0.0, 1.0)
        t = np.clip(((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / (L * L), t_lo, t_hi)
        px, py = a[:, 0] + t * d[:, 0], a[:, 1] + t * d[:, 1]
        dist = np.where(t_lo < t_hi, (px - x) ** 2 + (py - y) ** 2, np.inf)
        k = int(np.argmin(dist))
        if not np.isfinite(dist[k]):
            return float(min(after, self.length))
        return float(max(self.cum[k] + t[k] * self.seg_len[k], min(after, self.length)))

    def at(self, s: float) -> tuple[float, float]:
        s = float(np.clip(s, 0.0, self.length))
        k = int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, max(len(self.seg_len) - 1, 0)))
        if len(self.seg_len) == 0:
            return float(self.points[0, 0]), float(self.points[0, 1])
        f = (s - self.cum[k]) / max(self.seg_len[k], 1e-12)
        p = self.points[k] + f * (self.points[k + 1] - self.points[k])
        return float(p[0]), float(p[1])


@dataclass
class FollowCommand:
    linear: float
    angular: float
    direction: float | None
    clearance: float
    remaining: float
    blocked: bool


class PathFollower:
    """Drives along a :class:`PolylinePath` with VFH* picking the heading."""

    def __init__(self, config: FollowConfig | None = None, vfh: VfhConfig | None = None) -> None:
        self.config = config or FollowConfig()
        self.vfh = VFHStar(vfh)
        v = self.vfh.config
        self.tight = VFHStar(VfhConfig(**{**v.__dict__, "safety": v.margin}))
        self.path: PolylinePath | None = None
        self.creep = False  # set by the navigator: only on paths planned around what the laser sees
        self.s = 0.0
        self.previous: float | None = None

    @property
    def length(self) -> float:
        return self.path.length if self.path is not None else 0.0

    def set_path(self, points: np.ndarray) -> None:
        self.path = PolylinePath(points)
        self.s = 0.0
        self.previous = None
        self.vfh.reset()
        self.tight.reset()

    def step(self, pose: Pose2D, obstacles: np.ndarray, speed_cap: float | None = None) -> FollowCommand:
        c = self.config
        assert self.path is not None, "PathFollower.step before set_path"
        self.s = self.path.project(pose.x, pose.y, self.s)
        remaining = self.path.length - self.s
        # in narrow places the carrot comes closer, so the robot keeps to the planned line
        lookahead = c.lookahead
        nearest = math.inf
        if len(obstacles):
            ox, oy = obstacles[:, 0] - pose.x, obstacles[:, 1] - pose.y
            nearest = math.sqrt(float(np.min(ox * ox + oy * oy)))
            lookahead = float(np.clip(2.0 * (nearest - self.vfh.config.robot_radius), c.min_lookahead, c.lookahead))
        carrot = self.path.at(self.s + lookahead)
        # the carrot is the goal: only obstacles before it count
        vc = self.vfh.config
        horizon = remaining + vc.robot_radius + vc.safety if remaining <= lookahead else None
        st = self.vfh.steer(pose.x, pose.y, pose.theta, obstacles, carrot, self.previous, horizon)
        direction, clearance, creep = st.direction, st.clearance, False
        # VFH* keeps a safety distance that a narrow gap (one the planner found) does not have:
        # when it blocks, or steers far off the path, ask again with no safety distance beyond
        # the margin, and creep through if that opening lies along the path
        near = self.path.at(self.s + c.min_lookahead)
        toward = math.atan2(near[1] - pose.y, near[0] - pose.x)
        stuck = direction is None or clearance - c.stop_distance <= 0.0
        if self.creep and (direction is None or stuck or abs(wrap(direction - toward)) > c.creep_angle):
            tight = self.tight.steer(pose.x, pose.y, pose.theta, obstacles, near, self.previous, horizon)
            if (tight.direction is not None and tight.clearance - c.stop_distance > 0.0
                    and abs(wrap(tight.direction - toward)) <= c.creep_angle):
                direction, clearance, creep, stuck = tight.direction, tight.clearance, True, False
        if stuck or direction is None:
            # no way ahead: turn on the spot towards the path (a disc turning touches nothing),
            # so that the laser sees round the corner and the planner gets a fresh view
            err = wrap(toward - pose.theta)
            w = float(np.clip(c.turn_gain * err, -c.escape_turn, c.escape_turn)) if abs(err) > 0.1 else 0.0
            return FollowCommand(0.0, w, None, 0.0, remaining, True)
        self.previous = direction
        err = wrap(direction - pose.theta)
        w = float(np.clip(c.turn_gain * err, -c.max_turn, c.max_turn))
        if abs(err) > c.turn_in_place:
            return FollowCommand(0.0, w, direction, clearance, remaining, False)
        free = clearance - c.stop_distance
        v = c.max_speed * math.cos(err) ** 2
        # slow down near anything, whatever the direction: turning at speed cuts corners
        v = min(v, c.near_speed + c.near_gain * max(0.0, nearest - vc.robot_radius - vc.safety))
        v = min(v, math.sqrt(max(0.0, 2 * c.accel * free)))
        v = min(v, math.sqrt(2 * c.accel * max(remaining, 0.0)) + 0.05)
        if creep:
            v = min(v, c.creep_speed)
        if speed_cap is not None:
            v = min(v, speed_cap)
        return FollowCommand(v, w, direction, clearance, remaining, False)
