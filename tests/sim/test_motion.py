"""Collision-free arm motion (RRT-Connect through OMPL) against the live scene."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def _blocked_goal(checker, start):
    """A free configuration near ``start`` (within 1 rad a joint: a local problem, solved in
    seconds) that the straight joint move from ``start`` cannot reach."""
    from sim.robot.motion import LOWER, UPPER

    rng = np.random.default_rng(1)
    for q in start + rng.uniform(-1.0, 1.0, (600, 7)):
        q = np.clip(q, LOWER, UPPER)
        if checker.is_free(q) and not checker.path_free(start, q, resolution=0.03):
            return q
    raise AssertionError("no blocked goal in the sample")


def test_rrt_goes_round_what_the_straight_move_hits(driver):
    from sim.env.agent import TUCK_ARM
    from sim.robot.collision import ArmCollisionChecker
    from sim.robot.motion import ArmMotionPlanner

    driver.steps(5)
    checker = ArmCollisionChecker(driver.env, margin=0.005)
    goal = _blocked_goal(checker, TUCK_ARM)
    planner = ArmMotionPlanner(checker, TUCK_ARM, [goal])
    path = planner.solve(timeout=120)
    assert path is not None, planner.failure
    assert not planner.straight
    assert np.allclose(path[0], TUCK_ARM) and np.allclose(path[-1], goal, atol=1e-6)
    assert max(np.abs(b - a).max() for a, b in zip(path, path[1:], strict=False)) <= 0.05 + 1e-9
    fine = ArmCollisionChecker(driver.env, margin=0.0)
    assert all(fine.path_free(a, b, resolution=0.01) for a, b in zip(path, path[1:], strict=False))


def test_a_free_straight_move_needs_no_search_and_bad_goals_are_named(driver):
    from sim.env.agent import TUCK_ARM
    from sim.robot.collision import ArmCollisionChecker
    from sim.robot.motion import ArmMotionPlanner

    checker = ArmCollisionChecker(driver.env)
    near = TUCK_ARM + np.array([0.05, 0, 0, 0, 0, 0, 0])
    planner = ArmMotionPlanner(checker, TUCK_ARM, [near])
    assert planner.done and planner.straight and np.allclose(planner.path[-1], near)
    hit = next(q for q in np.random.default_rng(0).uniform(-1.5, 1.5, (300, 7)) if not checker.is_free(q))
    planner = ArmMotionPlanner(checker, TUCK_ARM, [hit])
    assert planner.path is None and planner.failure.startswith("every goal configuration collides with the scene (")


def test_an_arm_that_starts_in_contact_may_move_off(driver):
    """A start touching the table (as after putting something down) is no dead end: the arm may
    move a little to get free, then keeps the margin."""
    from sim.env.agent import TUCK_ARM
    from sim.robot.collision import ArmCollisionChecker
    from sim.robot.motion import ArmMotionPlanner

    driver.steps(5)
    checker = ArmCollisionChecker(driver.env, margin=0.005)
    rng = np.random.default_rng(0)
    lo = np.array([-1.6, -1.2, -3, -2.2, -3, -2.1, -3])
    hit = next(q for q in rng.uniform(lo, -lo, (300, 7))
               if (c := checker.contacts(q)) and len(c) == 1 and "table" in c[0].a + c[0].b)
    ts = np.linspace(0, 1, 200)
    touching = next(q for q in (TUCK_ARM + t * (hit - TUCK_ARM) for t in ts)
                    if any("table" in c.a + c.b for c in checker.contacts(q)))
    assert np.abs(touching - TUCK_ARM).max() > 0.5  # far enough that the way back leaves the escape zone
    planner = ArmMotionPlanner(checker, touching, [TUCK_ARM])
    path = planner.solve(timeout=60)
    assert planner.escaping and path is not None, planner.failure
    assert np.allclose(path[-1], TUCK_ARM)
    far = [q for q in path if np.abs(q - touching).max() > planner.escape]
    assert far and all(checker.is_free(q) for q in far)
