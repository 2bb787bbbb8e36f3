"""VFH* local steering (Ulrich and Borenstein 1998, 2000): the direction to drive in, from the live scan.

At the robot's position a polar histogram gathers the obstacle points of the active window, each
enlarged by the robot's radius plus a safety distance; thresholds with hysteresis make it a
binary histogram; its free runs (openings, "valleys") give candidate directions: for a wide
opening its two sides (``s_max / 2`` in from the borders) and the target direction if it lies
inside, for a narrow one its middle. VFH* then looks ahead: it projects the robot ``step``
metres along each candidate, builds the histogram again there, and searches that tree with A*
to depth ``depth``; the first direction of the cheapest branch wins. The cost of a direction is
``mu1 * |c - target| + mu2 * |c - heading| + mu3 * |c - previous|`` (in sectors), discounted by
``discount`` per level.

Two adaptations for a laser on a base that turns in place: a sector's value is the distance of
the nearest point enlarged into it (VFH+'s magnitude ``a - b d^2`` of a certain laser point is
a falling function of the distance, and with one point per sector counted, not summed, the two
thresholds read as distances); and VFH+'s trajectory mask (directions a car cannot turn to) is
omitted, as a differential drive reaches every direction.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VfhConfig:
    """VFH* parameters.

    Attributes:
        sectors: histogram resolution (72: 5 degrees).
        window: radius of the active window, metres.
        robot_radius, safety: enlargement radius is their sum.
        margin: what :meth:`VFHStar.clearance` keeps free around the robot's radius (the
            safety distance is wanted, this margin is needed).
        blocked_within, free_beyond: hysteresis thresholds as distances: a sector becomes
            blocked when an enlarged obstacle in it is nearer than ``blocked_within`` and free
            again when none is nearer than ``free_beyond``.
        s_max: sectors of a wide opening's candidate from its border (VFH+'s ``s_max / 2``).
        step, depth: look-ahead step (m) and depth of VFH*'s tree.
        mu1, mu2, mu3, discount: the cost function.
    """

    sectors: int = 72
    window: float = 2.0
    robot_radius: float = 0.28
    safety: float = 0.05
    margin: float = 0.02
    blocked_within: float = 0.9
    free_beyond: float = 1.1
    s_max: int = 16
    step: float = 0.35
    depth: int = 3
    mu1: float = 5.0
    mu2: float = 2.0
    mu3: float = 2.0
    discount: float = 0.8


@dataclass
class Steering:
    """VFH*'s answer.

    Attributes:
        direction: the heading to drive in (radians, in the frame of the inputs), or None when
            every direction is blocked.
        clearance: free distance along ``direction`` before the enlarged robot meets a point
            (metres, capped at the window).
        blocked: the binary histogram at the robot (True: blocked), sector k centred at
            ``k * 2 pi / sectors``.
        nodes: look-ahead nodes expanded.
    """

    direction: float | None
    clearance: float
    blocked: np.ndarray
    nodes: int = 0


class VFHStar:
    """The local planner; keeps the binary histogram's hysteresis state between calls."""

    def __init__(self, config: VfhConfig | None = None) -> None:
        self.config = c = config or VfhConfig()
        self.width = 2 * math.pi / c.sectors
        self.centres = np.arange(c.sectors) * self.width
        self._previous_binary: np.ndarray | None = None

    def reset(self) -> None:
        self._previous_binary = None

    # -- histograms ---------------------------------------------------------------------------
    def polar(self, x: float, y: float, points: np.ndarray) -> np.ndarray:
        """Per sector, the distance of the nearest obstacle point that, enlarged by the robot's
        radius and the safety distance, covers the sector (``inf`` where none within
        ``free_beyond``). The polar histogram's magnitude is a falling function of it."""
        c = self.config
        out = np.full(c.sectors, np.inf)
        if len(points) == 0:
            return out
        dx, dy = points[:, 0] - x, points[:, 1] - y
        d = np.sqrt(dx * dx + dy * dy)
        near = d < c.free_beyond
        if not near.any():
            return out
        dx, dy, d = dx[near], dy[near], d[near]
        beta = np.arctan2(dy, dx)
        gamma = np.arcsin(np.minimum(1.0, (c.robot_radius + c.safety) / np.maximum(d, 1e-6)))
        diff = np.abs((self.centres[None, :] - beta[:, None] + math.pi) % (2 * math.pi) - math.pi)
        cover = diff <= (gamma + self.width / 2)[:, None]
        return np.where(cover, d[:, None], np.inf).min(axis=0)

    def clearance(self, x: float, y: float, direction: float, points: np.ndarray) -> float:
        """Free distance driving from ``(x, y)`` along ``direction`` before the enlarged robot
        meets a point (capped at the window)."""
        c = self.config
        if len(points) == 0:
            return c.window
        ux, uy = math.cos(direction), math.sin(direction)
        dx, dy = points[:, 0] - x, points[:, 1] - y
        along = dx * ux + dy * uy
        across = np.abs(dy * ux - dx * uy)
        rs = c.robot_radius + c.margin
        hit = (across < rs) & (along > -rs)
        if not hit.any():
            return c.window
        meet = along[hit] - np.sqrt(rs * rs - across[hit] ** 2)
        return float(np.clip(meet.min(), 0.0, c.window))

    def binary(self, nearest: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
        """Blocked sectors, with hysteresis: blocked below ``blocked_within``, free beyond
        ``free_beyond``, as before in between."""
        c = self.config
        b = nearest < c.blocked_within
        if previous is not None:
            between = (nearest >= c.blocked_within) & (nearest <= c.free_beyond)
            b = np.where(between, previous, b)
        return b

    def candidates(self, blocked: np.ndarray, target: float) -> list[float]:
        """Candidate directions (radians) from the openings of a binary histogram."""
        c = self.config
        k = c.sectors
        if blocked.all():
            return []
        if not blocked.any():
            return [target]
        tsec = int(round(target / self.width)) % k
        out: list[float] = []
        start = int(np.flatnonzero(blocked)[0])  # walk the circle from a blocked sector
        run: list[int] = []
        for i in range(1, k + 1):
            s = (start + i) % k
            if not blocked[s]:
                run.append(s)
                continue
            if run:
                out.extend(self._opening(run, tsec, target))
                run = []
        return out

    def _opening(self, run: list[int], tsec: int, target: float) -> list[float]:
        c = self.config
        w = self.width
        kr, n = run[0], len(run)  # right border (clockwise end) and width in sectors
        if n <= c.s_max:
            return [(kr + (n - 1) / 2) * w]
        cr = (kr + c.s_max / 2) * w
        cl = (kr + n - 1 - c.s_max / 2) * w
        out = [cr, cl]
        offset = (tsec - kr) % c.sectors
        if c.s_max / 2 <= offset <= n - 1 - c.s_max / 2:
            out.append(target)
        return out

    # -- VFH* -----------------------------------------------------------------------------------
    def steer(self, x: float, y: float, heading: float, points: np.ndarray, target: tuple[float, float],
              previous: float | None = None, horizon: float | None = None) -> Steering:
        """Pick the direction to drive in from ``(x, y)`` facing ``heading`` towards ``target``,
        around the obstacle ``points`` ``(K, 2)`` (all in one frame). With a ``horizon``, points
        farther than it are left out (the target is the goal, beside a table: what lies beyond it
        must not block the way to it)."""
        c = self.config
        points = _thin(points, 0.04)
        if horizon is not None and len(points):
            points = points[(points[:, 0] - x) ** 2 + (points[:, 1] - y) ** 2 <= horizon * horizon]
        blocked = self.binary(self.polar(x, y, points), self._previous_binary)
        self._previous_binary = blocked
        tdir = math.atan2(target[1] - y, target[0] - x)
        roots = self.candidates(blocked, tdir % (2 * math.pi))
        if not roots:
            return Steering(None, 0.0, blocked)
        prev = heading if previous is None else previous
        # A* over projected positions: (f, g, depth, first direction, x, y, direction)
        heap: list[tuple[float, float, int, float, float, float, float]] = []
        for cand in roots:
            g = c.mu1 * self._delta(cand, tdir) + c.mu2 * self._delta(cand, heading) + c.mu3 * self._delta(cand, prev)
            nx, ny = x + c.step * math.cos(cand), y + c.step * math.sin(cand)
            heapq.heappush(heap, (g + self._h(nx, ny, cand, target, 1), g, 1, cand, nx, ny, cand))
        nodes = 0
        best_first = roots[0]
        while heap:
            f, g, depth, first, nx, ny, direction = heapq.heappop(heap)
            nodes += 1
            reached = math.hypot(target[0] - nx, target[1] - ny) < c.step
            if depth >= c.depth or reached or nodes > 60:
                best_first = first
                break
            b2 = self.polar(nx, ny, points) < c.blocked_within
            t2 = math.atan2(target[1] - ny, target[0] - nx)
            lam = c.discount**depth
            for cand in self.candidates(b2, t2 % (2 * math.pi)):
                g2 = g + lam * (c.mu1 * self._delta(cand, t2) + c.mu2 * self._delta(cand, direction) + c.mu3 * self._delta(cand, direction))
                mx, my = nx + c.step * math.cos(cand), ny + c.step * math.sin(cand)
                heapq.heappush(heap, (g2 + self._h(mx, my, cand, target, depth + 1), g2, depth + 1, first, mx, my, cand))
        return Steering(best_first, self.clearance(x, y, best_first, points), blocked, nodes)

    def _delta(self, a: float, b: float) -> float:
        """Angular difference in sectors."""
        return abs((a - b + math.pi) % (2 * math.pi) - math.pi) / self.width


    def _h(self, x: float, y: float, direction: float, target: tuple[float, float], depth: int) -> float:
        c = self.config
        if depth >= c.depth:
            return 0.0
        t = math.atan2(target[1] - y, target[0] - x)
        return c.discount**depth * min(c.mu1, c.mu2) * self._delta(direction, t)


def _thin(points: np.ndarray, cell: float) -> np.ndarray:
    """One point per ``cell``-sized square (the memory of several scans repeats each wall)."""
    if len(points) < 2:
        return points
    q = np.floor(points / cell).astype(np.int64)
    _, keep = np.unique(q[:, 0] * 1_000_003 + q[:, 1], return_index=True)
    return points[keep]
