"""The arm planner holds no memory once it is done or dropped (no simulator: a joint-space wall).
OMPL's callbacks held the planner strongly, a cycle through C++ that Python's collector cannot
break: every planner a skill gave up stayed alive with its trees to the end of the process (an
eval worker's memory grew with each episode; nanobind listed the leaks at exit)."""

from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest

pytest.importorskip("ompl", reason="the sim extra (ompl) is not installed")
pytest.importorskip("numba", reason="the sim extra (numba) is not installed")


class Wall:
    """Joint space with a wall across joint 0 from -0.2 to 0.2, but for a gap at joint 1 > 0.8."""

    def is_free(self, q) -> bool:
        q = np.asarray(q, float)
        return not (abs(q[0]) < 0.2 and q[1] < 0.8)

    def path_free(self, a, b, resolution, valid=None) -> bool:
        valid = valid or self.is_free
        n = max(1, int(np.ceil(np.abs(np.asarray(b) - a).max() / resolution)))
        return all(valid(np.asarray(a) + (np.asarray(b) - a) * k / n) for k in range(n + 1))


def _batched_wall():
    """The wall as the arm's own collision model answers: an edge in one call (OMPL's motion
    validator then calls back into the planner, the cycle that leaked)."""
    from sim.robot.collision_model import ArmCollisionModel

    class BatchedWall(Wall, ArmCollisionModel):
        def __init__(self):  # (no arm, no scene: the wall above)
            pass

    return BatchedWall()


START = np.array([-0.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
GOAL = np.array([0.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("batched", [False, True])
def test_a_planner_given_up_mid_search_is_freed(batched):
    from sim.robot.motion import ArmMotionPlanner

    planner = ArmMotionPlanner(_batched_wall() if batched else Wall(), START, [GOAL])
    assert planner.batched is batched
    assert not planner.done
    planner.step(0.001)  # the trees begun
    gone = weakref.ref(planner)
    del planner
    gc.collect()
    assert gone() is None


@pytest.mark.parametrize("batched", [False, True])
def test_a_planner_that_found_its_path_lets_ompl_go_and_keeps_the_path(batched):
    from sim.robot.motion import ArmMotionPlanner

    planner = ArmMotionPlanner(_batched_wall() if batched else Wall(), START, [GOAL])
    path = planner.solve(timeout=30)
    assert path is not None, planner.failure
    assert np.allclose(path[0], START) and np.allclose(path[-1], GOAL)
    assert all(Wall().is_free(q) for q in path)
    assert planner._ss is None and planner._keep is None
