"""A* on a grid derived from the quadtree map: inflation by the robot's radius, a clearance cost,
forbidden regions, way points by line of sight.

The search is resumable: :meth:`AStar.run` expands at most a given number of nodes and can be
called again on the next control tick, so planning never blocks a tick for long.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from kejia_bt.navigation.geometry import Rect
from kejia_bt.navigation.occupancy import UNKNOWN, MapGeometry, OccupancyMap

SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class CostParams:
    """How obstacles cost.

    Attributes:
        robot_radius: cells whose centre is nearer than ``robot_radius + lethal_margin`` to an
            obstacle are lethal (the robot's centre may not enter them).
        inflation: beyond the lethal band, cells nearer than this cost extra, up to ``weight``
            times a free cell's cost at the lethal edge (quadratic fall-off): paths keep to the
            middle of doors and corridors.
        unknown_is_obstacle: whether unexplored cells block.
    """

    robot_radius: float = 0.28
    lethal_margin: float = 0.03
    inflation: float = 0.65
    weight: float = 4.0
    unknown_is_obstacle: bool = True


class PlanningGrid:
    """Costs per cell for A*: ``cost[r, c]`` multiplies the step length (``inf``: lethal).

    Attributes:
        geometry: the planning cells (may be coarser than the map's).
        clearance: distance from each cell centre to the nearest obstacle, metres.
        cost: per-cell cost factor, >= 1, ``inf`` where lethal.
        forbidden: cells excluded by forbidden regions: inside one or nearer to it than the
            robot's radius plus the lethal margin, as if its edge were a wall (lethal, not inflated).
    """

    def __init__(self, geometry: MapGeometry, clearance: np.ndarray, cost: np.ndarray, forbidden: np.ndarray | None = None,
                 forbidden_band: np.ndarray | None = None) -> None:
        self.geometry = geometry
        self.clearance = clearance
        self.cost = cost
        self.forbidden = forbidden if forbidden is not None else np.zeros(cost.shape, bool)
        #: forbidden cells outside the regions themselves (within the robot's radius of one), not
        #: lethal for obstacles: a robot that stands there may leave (A* escapes across them)
        self.forbidden_band = forbidden_band if forbidden_band is not None else np.zeros(cost.shape, bool)

    @classmethod
    def from_blocked(cls, blocked: np.ndarray, geometry: MapGeometry, params: CostParams | None = None,
                     planning_resolution: float | None = None, forbidden: Sequence[Rect] = ()) -> PlanningGrid:
        """From a boolean obstacle grid at ``geometry``'s cells, sampled at cell centres of a
        grid with ``planning_resolution`` (default: the same cells)."""
        p = params or CostParams()
        res = geometry.resolution
        clear_fine = cv2.distanceTransform((~blocked).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * res
        pres = planning_resolution or res
        rows = int(math.floor(geometry.shape[0] * res / pres))
        cols = int(math.floor(geometry.shape[1] * res / pres))
        g = MapGeometry(geometry.origin, pres, (rows, cols))
        centres = g.centre(*np.indices((rows, cols)))
        fr, fc = geometry.cell_of(centres)
        fr, fc = np.clip(fr, 0, geometry.shape[0] - 1), np.clip(fc, 0, geometry.shape[1] - 1)
        clearance = clear_fine[fr, fc].astype(float)
        # a cell whose centre lies in a blocked fine cell has no clearance at all
        clearance[blocked[fr, fc]] = 0.0
        lethal = clearance < p.robot_radius + p.lethal_margin
        edge = p.robot_radius + p.lethal_margin
        span = max(p.inflation - edge, 1e-9)
        extra = p.weight * np.clip((p.inflation - clearance) / span, 0.0, 1.0) ** 2
        cost = 1.0 + extra
        cost[lethal] = np.inf
        banned = np.zeros((rows, cols), bool)
        core = np.zeros((rows, cols), bool)
        for rect in forbidden:  # the robot's whole body keeps out: the region's edge is a wall
            banned |= rect.distance(centres[..., 0], centres[..., 1]) < edge
            core |= rect.contains(centres[..., 0], centres[..., 1])
        band = banned & ~core & ~lethal
        cost[banned] = np.inf
        return cls(g, clearance, cost, banned, band)

    @classmethod
    def from_map(cls, m: OccupancyMap, params: CostParams | None = None, resolution: float | None = 0.1,
                 forbidden: Sequence[Rect] = (), obstacles: np.ndarray | None = None) -> PlanningGrid:
        """From an occupancy map (occupied, and unknown if so configured, block), with extra
        obstacle points ``(K, 2)`` in metres (what the laser sees that the map lacks)."""
        p = params or CostParams()
        t = m.ternary()
        blocked = t == 1
        if p.unknown_is_obstacle:
            blocked = blocked | (t == UNKNOWN)
        if obstacles is not None and len(obstacles):
            r, c = m.geometry.cell_of(np.asarray(obstacles))
            ok = m.geometry.inside(r, c)
            blocked = blocked.copy()
            blocked[r[ok], c[ok]] = True
        return cls.from_blocked(blocked, m.geometry, p, resolution, forbidden)

    @classmethod
    def from_array(cls, blocked: np.ndarray, resolution: float = 1.0, origin: tuple[float, float] = (0.0, 0.0),
                   params: CostParams | None = None) -> PlanningGrid:
        """A hand-made grid (tests): with no params, blocked cells are lethal and every other cell
        costs 1 (no inflation)."""
        g = MapGeometry(origin, resolution, blocked.shape)
        if params is None:
            cost = np.where(blocked, np.inf, 1.0)
            clearance = cv2.distanceTransform((~blocked).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * resolution
            return cls(g, clearance.astype(float), cost)
        return cls.from_blocked(blocked, g, params)

    def cell(self, x: float, y: float) -> tuple[int, int]:
        r, c = self.geometry.cell_of(np.array([x, y]))
        return int(r), int(c)

    def inside(self, cell: tuple[int, int]) -> bool:
        return 0 <= cell[0] < self.cost.shape[0] and 0 <= cell[1] < self.cost.shape[1]

    def free(self, cell: tuple[int, int]) -> bool:
        return self.inside(cell) and bool(np.isfinite(self.cost[cell]))


@dataclass
class Path:
    """A planned path.

    Attributes:
        cells: grid cells from start to goal.
        waypoints: way points in metres ``(K, 2)``: the cells' centres thinned by line of sight
            (first: the start cell, last: the goal cell).
        length: metres along the cells.
        cost: the A* cost (length weighted by the cell costs).
        expansions: nodes A* expanded.
    """

    cells: list[tuple[int, int]]
    waypoints: np.ndarray
    length: float
    cost: float
    expansions: int = 0
    extra: dict = field(default_factory=dict)


class AStar:
    """A resumable A* search, 8-connected, no corner cutting.

    The step from a cell to a neighbour costs its length times the mean of the two cells'
    costs; the heuristic is the octile distance (admissible: costs are >= 1).

    Args:
        grid: the costs.
        start, goal: cells.
        escape: when the start cell is lethal (the robot stands too near an obstacle after
            avoiding it), lethal cells within this many metres of it whose clearance is not below
            the start's may be crossed at ``escape_cost`` per metre.
    """

    def __init__(self, grid: PlanningGrid, start: tuple[int, int], goal: tuple[int, int], escape: float = 0.4, escape_cost: float = 20.0) -> None:
        self.grid = grid
        self.start, self.goal = start, goal
        rows, cols = grid.cost.shape
        self.W = cols + 2
        cost = np.full((rows + 2, cols + 2), np.inf)
        cost[1:-1, 1:-1] = grid.cost
        if grid.inside(start) and not np.isfinite(grid.cost[start]) and not grid.forbidden[start]:
            rr, cc = np.indices((rows, cols))
            near = np.hypot(rr - start[0], cc - start[1]) * grid.geometry.resolution <= escape
            ok = near & ~grid.forbidden & (grid.clearance >= grid.clearance[start] - 1e-9) & ~np.isfinite(grid.cost)
            cost[1:-1, 1:-1][ok] = escape_cost
        if grid.inside(start) and grid.forbidden_band[start]:  # standing at a forbidden region's edge: step away
            rr, cc = np.indices((rows, cols))
            near = np.hypot(rr - start[0], cc - start[1]) * grid.geometry.resolution <= escape
            cost[1:-1, 1:-1][near & grid.forbidden_band] = escape_cost
        self._cost = cost.ravel().tolist()
        self.done = False
        self.result: Path | None = None
        self.failure = ""
        self.expansions = 0
        s, g = self._index(start), self._index(goal)
        self._s, self._g = s, g
        self._gr, self._gc = goal
        if not grid.inside(start) or not grid.inside(goal):
            self._finish(f"{'start' if not grid.inside(start) else 'goal'} lies outside the map")
            return
        if not math.isfinite(self._cost[g]):
            self._finish("the goal is in a forbidden region" if grid.forbidden[goal] else "the goal is too close to an obstacle")
            return
        if not math.isfinite(self._cost[s]):
            self._finish("the start is in a forbidden region" if grid.forbidden[start] else "the start is inside an obstacle")
            return
        self._open: list[tuple[float, float, int]] = [(self._h(s), 0.0, s)]
        self._best = {s: 0.0}
        self._parent: dict[int, int] = {s: -1}
        self._closed: set[int] = set()

    def _index(self, cell: tuple[int, int]) -> int:
        return (cell[0] + 1) * self.W + cell[1] + 1

    def _h(self, i: int) -> float:
        r, c = divmod(i, self.W)
        dr, dc = abs(r - 1 - self._gr), abs(c - 1 - self._gc)
        return (dr + dc) + (SQRT2 - 2) * min(dr, dc)

    def _finish(self, failure: str = "") -> None:
        self.done = True
        self.failure = failure

    def run(self, max_expansions: int | None = None) -> bool:
        """Expand up to ``max_expansions`` nodes (all if None); returns whether the search is done
        (then :attr:`result` is the path, or None with :attr:`failure` saying why)."""
        if self.done:
            return True
        W, cost, goal = self.W, self._cost, self._g
        open_, best, parent, closed = self._open, self._best, self._parent, self._closed
        straight = ((-W, 1.0), (W, 1.0), (-1, 1.0), (1, 1.0))
        diagonal = ((-W - 1, -W, -1), (-W + 1, -W, 1), (W - 1, W, -1), (W + 1, W, 1))
        h = self._h
        budget = max_expansions if max_expansions is not None else 1 << 62
        n = 0
        while open_ and n < budget:
            _, g, i = heapq.heappop(open_)
            if i in closed:
                continue
            if i == goal:
                self.expansions += n
                self._build()
                return True
            closed.add(i)
            n += 1
            ci = cost[i]
            for d, step in straight:
                j = i + d
                cj = cost[j]
                if cj == math.inf or j in closed:
                    continue
                ng = g + step * (ci + cj) * 0.5
                if ng < best.get(j, math.inf):
                    best[j] = ng
                    parent[j] = i
                    heapq.heappush(open_, (ng + h(j), ng, j))
            for d, a, b in diagonal:
                j = i + d
                cj = cost[j]
                if cj == math.inf or cost[i + a] == math.inf or cost[i + b] == math.inf or j in closed:
                    continue
                ng = g + SQRT2 * (ci + cj) * 0.5
                if ng < best.get(j, math.inf):
                    best[j] = ng
                    parent[j] = i
                    heapq.heappush(open_, (ng + h(j), ng, j))
        self.expansions += n
        if not open_:
            self._finish("no path: the goal cannot be reached from the start")
            return True
        return False

    def _build(self) -> None:
        W = self.W
        cells, i = [], self._g
        while i != -1:
            r, c = divmod(i, W)
            cells.append((r - 1, c - 1))
            i = self._parent[i]
        cells.reverse()
        res = self.grid.geometry.resolution
        length = sum(math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(cells, cells[1:], strict=False)) * res
        cost = self._best[self._g] * res
        self.result = Path(cells, waypoints(self.grid, cells), length, cost, self.expansions)
        self.done = True


def plan(grid: PlanningGrid, start: tuple[int, int], goal: tuple[int, int]) -> Path | None:
    """Search to the end in one call (tests, offline use)."""
    search = AStar(grid, start, goal)
    search.run()
    return search.result


def waypoints(grid: PlanningGrid, cells: list[tuple[int, int]]) -> np.ndarray:
    """Thin a cell path to way points: from each way point, skip ahead to the farthest cell that
    is in line of sight through cells no costlier than the path's own between them (so the
    shortcut keeps the path's clearance)."""
    g = grid.geometry
    pts = g.centre(np.array([c[0] for c in cells]), np.array([c[1] for c in cells]))
    if len(cells) <= 2:
        return pts
    cost = grid.cost
    path_cost = np.array([cost[c] for c in cells])
    keep = [0]
    i = 0
    while i < len(cells) - 1:
        j = len(cells) - 1
        while j > i + 1:
            between = path_cost[i : j + 1]
            # never cut across lethal cells (an escape from a start too near an obstacle)
            if np.isfinite(between).all() and _segment_ok(cost, cells[i], cells[j], between.max() + 1e-9):
                break
            j -= 1
        keep.append(j)
        i = j
    return pts[keep]


def _segment_ok(cost: np.ndarray, a: tuple[int, int], b: tuple[int, int], limit: float) -> bool:
    n = int(max(abs(b[0] - a[0]), abs(b[1] - a[1])) * 2) + 1
    t = np.linspace(0.0, 1.0, n + 1)
    r = np.rint(a[0] + (b[0] - a[0]) * t).astype(int)
    c = np.rint(a[1] + (b[1] - a[1]) * t).astype(int)
    return bool((cost[r, c] <= limit).all())
