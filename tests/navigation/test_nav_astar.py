"""A*: shortest paths of known length on hand-made grids, forbidden regions, resumable search."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kejia_bt.navigation.astar import AStar, PlanningGrid, plan
from kejia_bt.navigation.floorplan import two_room_flat
from kejia_bt.navigation.occupancy import OccupancyMap

S2 = math.sqrt(2)


def grid(rows: list[str]) -> np.ndarray:
    return np.array([[ch == "#" for ch in row] for row in rows])


@pytest.mark.parametrize(("rows", "start", "goal", "length"), [
    (["....."], (0, 0), (0, 4), 4.0),
    ([".....", ".....", ".....", "....."], (0, 0), (3, 3), 3 * S2),
    ([".....", ".....", "....."], (0, 0), (2, 4), 2 * S2 + 2),
    # a wall with a gap at the bottom; no cutting the wall's corner
    (["...#...", "...#...", "...#...", "...#...", "......."], (0, 0), (0, 6), 4 * S2 + 6),
    # a U: around the inside
    (["#######", "#.....#", "#.###.#", "#.#.#.#", "###.###"], (3, 3), (1, 1), math.inf),
])
def test_shortest_path_lengths(rows, start, goal, length):
    g = PlanningGrid.from_array(grid(rows))
    path = plan(g, start, goal)
    if length == math.inf:
        assert path is None
        return
    assert path is not None
    assert path.length == pytest.approx(length, abs=1e-9)
    assert path.cells[0] == start and path.cells[-1] == goal
    steps = np.abs(np.diff(np.array(path.cells), axis=0))
    assert (steps.max(axis=1) == 1).all()
    blocked = grid(rows)
    assert not any(blocked[c] for c in path.cells)


def test_spiral_length_matches_a_breadth_first_count():
    rows = ["..........", ".########.", ".#......#.", ".#.####.#.", ".#.#..#.#.", ".#.#.##.#.", ".#.#....#.", ".#.######.",
            ".#........"]
    g = PlanningGrid.from_array(grid(rows))
    path = plan(g, (4, 4), (0, 0))
    assert path is not None
    # Dijkstra on the same graph, written out plainly, is the reference
    import heapq

    blocked = grid(rows)
    R, C = blocked.shape
    dist = {(4, 4): 0.0}
    heap = [(0.0, (4, 4))]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[(r, c)]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nr, nc = r + dr, c + dc
                if (dr, dc) == (0, 0) or not (0 <= nr < R and 0 <= nc < C) or blocked[nr, nc]:
                    continue
                if dr and dc and (blocked[r + dr, c] or blocked[r, c + dc]):
                    continue
                nd = d + (S2 if dr and dc else 1.0)
                if nd < dist.get((nr, nc), math.inf):
                    dist[(nr, nc)] = nd
                    heapq.heappush(heap, (nd, (nr, nc)))
    assert path.length == pytest.approx(dist[(0, 0)], abs=1e-9)


def test_resumable_search_equals_one_shot():
    g = PlanningGrid.from_map(OccupancyMap.from_floorplan(two_room_flat()))
    start, goal = g.cell(1.0, 1.5), g.cell(7.5, 2.5)
    whole = plan(g, start, goal)
    search = AStar(g, start, goal)
    calls = 0
    while not search.run(50):
        calls += 1
    assert calls > 3 and search.result is not None and whole is not None
    assert search.result.cells == whole.cells


def test_inflation_keeps_the_robot_off_walls_and_way_points_keep_clearance():
    plan_ = two_room_flat()
    g = PlanningGrid.from_map(OccupancyMap.from_floorplan(plan_))
    path = plan(g, g.cell(1.0, 1.5), g.cell(7.5, 2.5))
    assert path is not None
    centres = np.array([g.geometry.centre(*c) for c in path.cells])
    assert plan_.clearance(centres[:, 0], centres[:, 1]).min() >= 0.28 + 0.03 - 0.05
    # the way points run through the door's middle third
    wp = path.waypoints
    crossing = [p for a, b in zip(wp, wp[1:], strict=False) for p in [a + (b - a) * (5.0 - a[0]) / (b[0] - a[0])] if (a[0] - 5) * (b[0] - 5) < 0]
    assert len(crossing) == 1 and 2.3 <= crossing[0][1] <= 2.6
    assert len(wp) < len(path.cells) / 4


def test_forbidden_region_and_reasons():
    plan_ = two_room_flat()
    m = OccupancyMap.from_floorplan(plan_)
    g = PlanningGrid.from_map(m, forbidden=[plan_.regions["bedroom"]])
    search = AStar(g, g.cell(1.0, 1.5), g.cell(7.5, 2.5))
    search.run()
    assert search.result is None and search.failure == "the goal is in a forbidden region"
    # with the kitchen's west half forbidden, the way round is longer but exists
    from kejia_bt.navigation.geometry import Rect

    free = plan(PlanningGrid.from_map(m), g.cell(1.0, 1.5), g.cell(1.0, 4.5))
    detour = plan(PlanningGrid.from_map(m, forbidden=[Rect(0.0, 2.0, 1.4, 4.0)]), g.cell(1.0, 1.5), g.cell(1.0, 4.5))
    assert free is not None and detour is not None and detour.length > free.length + 0.5
    g = PlanningGrid.from_map(m)
    wall = AStar(g, g.cell(1.0, 1.5), g.cell(5.0, 1.0))
    wall.run()
    assert wall.failure == "the goal is too close to an obstacle"


def test_forbidden_region_keeps_the_body_out_and_lets_a_robot_at_its_edge_leave():
    """Cells within the robot's radius (plus the lethal margin) of a forbidden region are
    forbidden too (its edge acts as a wall); a robot standing in that band may step away."""
    from kejia_bt.navigation.astar import CostParams
    from kejia_bt.navigation.geometry import Rect
    from kejia_bt.navigation.occupancy import MapGeometry

    free = np.zeros((40, 40), bool)
    p = CostParams(robot_radius=0.3, lethal_margin=0.0, inflation=0.3, weight=0.0)
    region = Rect(1.5, 0.0, 2.5, 2.5)
    g = PlanningGrid.from_blocked(free, MapGeometry((0.0, 0.0), 0.1, (40, 40)), p, 0.1, [region])
    assert g.forbidden[g.cell(1.3, 1.0)] and not g.forbidden[g.cell(1.1, 1.0)]  # 0.2 m off the edge: banned
    assert not g.forbidden_band[g.cell(2.0, 1.0)]  # inside: not a band cell
    path = plan(g, g.cell(0.5, 0.5), g.cell(3.5, 0.5))  # round the region's top end
    assert path is not None and min(region.distance(*xy) for xy in path.waypoints) >= 0.3 - 0.05
    out = AStar(g, g.cell(1.35, 1.0), g.cell(0.5, 3.5))  # standing in the band
    out.run()
    assert out.result is not None
    inside = AStar(g, g.cell(2.0, 1.0), g.cell(0.5, 3.5))
    inside.run()
    assert inside.result is None and inside.failure == "the start is in a forbidden region"
