"""A start past a joint's limit is still a start (sim.robot.motion; no simulator: a wall in joint
space). A contact or a push can bend a joint a little past its limit, and the encoder reads it
so; OMPL skipped such a start as out of bounds on every slice of the search, and put_in waited
out its 60 s (popcorn seed 38)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("ompl", reason="the planner extra (ompl) is not installed")

from sim.robot.motion import UPPER, ArmMotionPlanner  # noqa: E402


class _Wall:
    """Free everywhere but a slab of shoulder pan round 0 with the shoulder lifted (q1 > 0)."""

    def is_free(self, q) -> bool:
        return not (-0.3 < q[0] < 0.3 and q[1] > 0.0)

    def path_free(self, a, b, resolution: float = 0.003, valid=None) -> bool:
        valid = valid or self.is_free
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(1, int(np.ceil(np.abs(b - a).max() / resolution)))
        return all(valid(a + (b - a) * (i / n)) for i in range(1, n + 1))


def test_a_start_a_little_past_the_shoulder_s_limit_is_planned_from():
    start = np.array([-0.6, UPPER[1] + 0.01, 0.0, 1.0, 0.0, 1.0, 0.0])
    goal = np.array([0.6, 1.4, 0.0, 1.0, 0.0, 1.0, 0.0])
    planner = ArmMotionPlanner(_Wall(), start, [goal])
    path = planner.solve(timeout=20)
    assert path is not None, planner.failure
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    assert min(q[1] for q in path) <= 0.0  # round the wall, below it


def test_goals_past_the_limits_are_still_refused():
    start = np.array([-0.6, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0])
    beyond = start.copy()
    beyond[1] = UPPER[1] + 0.05
    planner = ArmMotionPlanner(_Wall(), start, [beyond])
    assert planner.path is None and "out of the joint limits" in planner.failure
