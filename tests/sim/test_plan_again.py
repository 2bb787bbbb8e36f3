"""A path felt blocked is planned again once from where the arm stands (sim.skills.primitives.Joints.
plan_again; no simulator), and a straight joint move the arm's model sees cutting through the
scene goes round it from the start (Joints._straight_blocked). Tucking after put_in, the drives lagging a fast path's corners cut the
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


def test_a_blocked_straight_move_goes_round_the_scene_the_second_time():
    stuck = np.array([0.3, 0.95, -1.6, 1.7, -2.0, 1.65, 0.6])
    skill = _skill(stuck)
    move = Joints(TUCK_ARM, "in front of the handle")
    assert not move.avoid
    assert move.plan_again(skill)  # the next attempt differs: an RRT path from where it stands
    assert move.avoid and move._planner is None
    assert np.allclose(skill.robot.ctl.arm_goal, stuck)
    assert not move.plan_again(skill)


def test_lines_are_not_planned_again():
    assert not Line(None, "retract").plan_again(_skill(TUCK_ARM))


class _Wall:
    """A collision model with a wall across joint 0 at 0.5 rad (free on either side of it)."""

    def is_free(self, q) -> bool:
        return abs(float(np.asarray(q)[0]) - 0.5) > 0.05

    def path_free(self, a, b, resolution=0.01, valid=None) -> bool:
        lo, hi = sorted((float(a[0]), float(b[0])))
        return not (lo <= 0.5 <= hi)


def _modelled(start: np.ndarray):
    skill = _skill(start)
    skill.robot.ctl.arm_at(start)
    skill.motion_checking = "model"
    skill.motion_checker = lambda: _Wall()
    return skill


def test_a_straight_move_the_model_sees_blocked_goes_round_from_the_start():
    start = np.zeros(7)
    goal = np.zeros(7)
    goal[0] = 1.0
    move = Joints(goal, "in front of the handle")
    assert move._straight_blocked(_modelled(start))
    beside = goal.copy()
    beside[0] = 0.3  # on the same side of the wall: straight
    assert not Joints(beside, "near")._straight_blocked(_modelled(start))
    into = goal.copy()
    into[0] = 0.5  # the goal itself in contact (a hand closing round what it grasps): straight
    assert not Joints(into, "onto")._straight_blocked(_modelled(start))
    skill = _modelled(start)
    skill.motion_checking = "physx"  # (the PhysX checker is too slow to ask on every move)
    assert not move._straight_blocked(skill)
