"""A path felt blocked is planned again once from where the arm stands (sim.skills.primitives.Joints.
plan_again; no simulator). Tucking after put_in, the drives lagging a fast path's corners cut the
wrist into the robot's own torso (2.7 cm deep by the arm's model) and put_in failed with the cup
inside; planned again from there, the tuck went round."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("ompl", reason="the planner extra (ompl) is not installed")

from sim.env.agent import Q_ARM, TUCK_ARM  # noqa: E402
from sim.robot.controllers import Controllers  # noqa: E402
from sim.skills.primitives import Joints, Line  # noqa: E402


def _skill(reading: np.ndarray):
    q = np.zeros(15)
    q[Q_ARM] = reading
    robot = SimpleNamespace(ctl=Controllers(), qpos=lambda: q.copy())
    return SimpleNamespace(robot=robot)


def test_a_blocked_rrt_path_is_planned_again_once_from_where_the_arm_stands():
    stuck = np.array([0.3, 0.95, -1.6, 1.7, -2.0, 1.65, 0.6])
    skill = _skill(stuck)
    tuck = Joints(TUCK_ARM, "tuck", avoid=True)
    tuck._planner, tuck._path, tuck._k = object(), [stuck, TUCK_ARM], 2  # (half way along its path)
    assert tuck.plan_again(skill)
    assert tuck._planner is None and tuck._path is None  # a new search, from the reading
    assert np.allclose(skill.robot.ctl.arm, stuck) and np.allclose(skill.robot.ctl.arm_goal, stuck)
    assert not tuck.plan_again(skill)  # blocked again: the step fails


def test_straight_moves_and_lines_are_not_planned_again():
    skill = _skill(TUCK_ARM)
    assert not Joints(TUCK_ARM, "tuck").plan_again(skill)
    assert not Line(None, "retract").plan_again(skill)
