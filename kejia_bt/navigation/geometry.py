"""Planar geometry: poses in SE(2), axis-aligned rectangles and circles, angle wrapping."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap(angle):
    """Wrap an angle (or an array of angles) to [-pi, pi)."""
    if isinstance(angle, np.ndarray):
        return (angle + np.pi) % (2 * np.pi) - np.pi
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A pose in the plane: position in metres, heading in radians (counter-clockwise from +x)."""

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0

    def compose(self, other: Pose2D) -> Pose2D:
        """``self (+) other``: ``other`` is expressed in this pose's frame."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(self.x + c * other.x - s * other.y, self.y + s * other.x + c * other.y, wrap(self.theta + other.theta))

    def inverse(self) -> Pose2D:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap(-self.theta))

    def between(self, other: Pose2D) -> Pose2D:
        """``other`` expressed in this pose's frame (``self^-1 (+) other``)."""
        return self.inverse().compose(other)

    def distance(self, other: Pose2D) -> float:
        return math.hypot(other.x - self.x, other.y - self.y)

    def heading_error(self, other: Pose2D) -> float:
        """Absolute difference of headings, in radians (0..pi)."""
        return abs(wrap(other.theta - self.theta))

    def transform(self, points: np.ndarray) -> np.ndarray:
        """Points ``(N, 2)`` from this pose's frame to the parent frame."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        pts = np.asarray(points, dtype=float)
        return np.column_stack((self.x + c * pts[:, 0] - s * pts[:, 1], self.y + s * pts[:, 0] + c * pts[:, 1]))

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.theta])

    @classmethod
    def of(cls, xyt) -> Pose2D:
        return cls(float(xyt[0]), float(xyt[1]), float(wrap(float(xyt[2]))))

    def __str__(self) -> str:
        return f"({self.x:.2f}, {self.y:.2f}, {math.degrees(self.theta):.0f} deg)"


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle ``[x0, x1] x [y0, y1]`` (a wall, a piece of furniture, a room)."""

    x0: float
    y0: float
    x1: float
    y1: float
    name: str = ""

    def __post_init__(self) -> None:
        if self.x1 < self.x0 or self.y1 < self.y0:
            raise ValueError(f"rectangle {self.name or ''} has negative size: {self}")

    @classmethod
    def around(cls, cx: float, cy: float, w: float, h: float, name: str = "") -> Rect:
        return cls(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2, name)

    @property
    def center(self) -> tuple[float, float]:
        return (self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2

    def moved(self, dx: float, dy: float) -> Rect:
        return Rect(self.x0 + dx, self.y0 + dy, self.x1 + dx, self.y1 + dy, self.name)

    def contains(self, x, y):
        """Whether points lie inside (vectorised over arrays)."""
        return (x >= self.x0) & (x <= self.x1) & (y >= self.y0) & (y <= self.y1)

    def distance(self, x, y):
        """Euclidean distance from points to the rectangle (0 inside), vectorised."""
        dx = np.maximum(np.maximum(self.x0 - x, x - self.x1), 0.0)
        dy = np.maximum(np.maximum(self.y0 - y, y - self.y1), 0.0)
        return np.sqrt(dx * dx + dy * dy)


@dataclass(frozen=True)
class Circle:
    """A disc: a person's footprint, a round table."""

    cx: float
    cy: float
    r: float
    name: str = ""

    @property
    def center(self) -> tuple[float, float]:
        return self.cx, self.cy

    def moved(self, dx: float, dy: float) -> Circle:
        return Circle(self.cx + dx, self.cy + dy, self.r, self.name)

    def contains(self, x, y):
        return (x - self.cx) ** 2 + (y - self.cy) ** 2 <= self.r**2

    def distance(self, x, y):
        return np.maximum(np.sqrt((x - self.cx) ** 2 + (y - self.cy) ** 2) - self.r, 0.0)


Shape = Rect | Circle
