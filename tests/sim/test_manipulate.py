"""Algorithm 2's branches (sim/skills/manipulate.py) with scripted blocking: no simulator."""

from __future__ import annotations

import math
import types

import numpy as np
import pytest

pytest.importorskip("ompl", reason="the sim extra is not installed")

from sim.skills.manipulate import Decision, ErrorEstimate, decide, densify  # noqa: E402

# a 1-joint "arm" along x: the hand is at (q, 0, 0); the target at x = 1
PATH = [np.array([0.0]), np.array([1.0])]
TARGET = np.array([1.0, 0.0, 0.0])


def hand_at(q):
    return np.array([float(q[0]), 0.0, 0.0])


def blocked_beyond(x):
    """An obstacle, inflated by the error, from x on."""
    return lambda qs: np.array([q[0] < x for q in qs])


def test_a_path_the_inflated_model_lets_through_is_executed_whole():
    d = decide(PATH, blocked_beyond(2.0), hand_at, TARGET, in_range=0.08)
    assert d.kind == "execute" and d.blocked is None
    assert d.path[0][0] == 0.0 and d.path[-1][0] == pytest.approx(1.0)


def test_blocked_near_the_target_the_partial_path_hands_over_to_the_end_to_end_layer():
    d = decide(PATH, blocked_beyond(0.95), hand_at, TARGET, in_range=0.08)
    assert d.kind == "end_to_end"
    assert all(q[0] < 0.95 for q in d.path) and d.path[-1][0] > 0.9  # up to the blocking point
    assert d.blocked == pytest.approx(1.0 - d.path[-1][0])


def test_blocked_far_from_the_target_it_senses_again():
    d = decide(PATH, blocked_beyond(0.5), hand_at, TARGET, in_range=0.08)
    assert d.kind == "sense_again" and d.blocked > 0.4 and all(q[0] < 0.5 for q in d.path)


def test_blocked_at_once_it_does_not_move():
    d = decide(PATH, blocked_beyond(-1.0), hand_at, TARGET, in_range=0.08)
    assert d.kind == "sense_again" and len(d.path) == 1 and d.path[0][0] == 0.0


def test_the_error_grows_with_distance_and_shrinks_seen_together():
    e = ErrorEstimate(rotation=math.radians(2.0), floor=0.003)
    assert e.at(1.0) == pytest.approx(0.003 + math.tan(math.radians(2.0)))
    assert e.at(2.0) > e.at(1.0) > e.at(0.2)
    assert e.at(1.0, seen_together=True) == pytest.approx(e.at(1.0) / 2)
    assert e.at(100.0) == e.most


def test_densify_keeps_the_ends_and_bounds_the_step():
    dense = densify([np.zeros(2), np.array([0.1, -0.05])], 0.02)
    assert np.allclose(dense[0], 0) and np.allclose(dense[-1], [0.1, -0.05])
    assert max(np.abs(b - a).max() for a, b in zip(dense, dense[1:], strict=False)) <= 0.02 + 1e-12
    assert isinstance(Decision("execute", dense), Decision)


# ---- the loop, one control step at a time, with a scripted planner and scripted blocking ----------
class FakeCtl:
    def __init__(self):
        self.arm_goal = np.zeros(7)
        self.arm = np.zeros(7)
        self.torso = 0.3

    def arm_to(self, q, speed=0.8):
        self.arm_goal = self.arm = np.asarray(q, float)

    def arm_along(self, waypoints, speed=0.8):  # (at once: the test is about where the arm ends)
        self.arm_to(waypoints[-1], speed)

    def arm_settled(self, tol=1e-3):
        return True


class FakeRobot:
    """A 7-joint arm whose hand is at (q[0], 0, 0): the target at x = 1."""

    def __init__(self):
        self.ctl = FakeCtl()
        self.looks = []

    def base_pose(self):
        return (0.0, 0.0, 0.0)

    def qpos(self):
        q = np.zeros(15)
        q[[5, 7, 8, 9, 10, 11, 12]] = self.ctl.arm
        return q

    def fk(self, q):
        return types.SimpleNamespace(p=np.array([q[5], 0.0, 0.0]))

    @property
    def kinematics(self):
        return types.SimpleNamespace(fk=self.fk)

    def arm_effort_error(self):
        return 0.0

    def look_at(self, point):
        self.looks.append(np.asarray(point))


class FakeSkill:
    rrt_budget, rrt_timeout, model_margin = 0.05, 10.0, 0.01

    def __init__(self, blocked_from):
        self.robot = FakeRobot()
        self.blocked_from = blocked_from  # margin -> x beyond which the inflated model blocks
        self.margins, self.handed, self.rrt_log = [], [], []
        self.belief = types.SimpleNamespace(look=lambda: None)
        self.action, self.feedback = "grasp(cup)", ""

    def motion_checker(self, margin=None):
        self.margins.append(margin)
        edge = self.blocked_from(margin) if margin is not None else 99.0
        return types.SimpleNamespace(free=lambda qs: np.array([q[0] < edge for q in qs]), margin=margin)

    layer = True  # an end-to-end layer takes over when handed the target

    def end_to_end(self, target):
        self.handed.append(np.asarray(target))
        return self.layer

    def sees_with_gripper(self, point):
        return True


class ScriptedPlanner:
    refuse_above = None  # a margin above which no path is found

    def __init__(self, checker, start, goals):
        self.failure, self.planning_s, self.escaping = "", 0.0, False
        margin = getattr(checker, "margin", None)
        if self.refuse_above is not None and margin is not None and margin > self.refuse_above:
            self.failure = "every goal configuration collides with the scene"
        self.path = [np.asarray(start, float), np.asarray(goals[0], float)]

    def step(self, budget):
        return True


def run_manipulate(monkeypatch, blocked_from, **kwargs):
    import sim.skills.manipulate as M

    monkeypatch.setattr(M, "ArmMotionPlanner", ScriptedPlanner)
    skill = FakeSkill(blocked_from)
    goal = np.zeros(7)
    goal[0] = 1.0
    prim = M.Manipulate([goal], TARGET, "pre-grasp", **kwargs)
    for _ in range(2000):
        done = prim.advance(skill)
        if done is not False:
            return prim, skill, done
    raise AssertionError("never finished")


def test_blocked_far_it_senses_again_from_closer_and_the_smaller_error_lets_it_through(monkeypatch):
    # an obstacle near the path: an error over 2 cm blocks it half-way, a smaller one does not
    prim, skill, done = run_manipulate(monkeypatch, lambda m: 0.5 if m > 0.02 else 99.0,
                                       estimate=ErrorEstimate(rotation=math.radians(2.0)))
    assert done is True and prim.retry == 1 and not prim.handed_over
    # each round: the planner keeping the error's margin, then the check of its path with the error
    checked = skill.margins[1::2]
    assert len(checked) == 2 and checked[0] > 0.02 > checked[1]  # the second look shrank the error
    assert len(skill.robot.looks) == 1 and skill.robot.ctl.arm[0] == pytest.approx(1.0)


def test_blocked_near_the_target_it_hands_over_where_it_stopped(monkeypatch):
    prim, skill, done = run_manipulate(monkeypatch, lambda m: 0.96, in_range=0.08)
    assert done is True and prim.handed_over and len(skill.handed) == 1
    assert 0.9 < skill.robot.ctl.arm[0] < 0.96


def test_with_no_end_to_end_layer_the_rest_of_the_planned_path_runs(monkeypatch):
    monkeypatch.setattr(FakeSkill, "layer", False)
    prim, skill, done = run_manipulate(monkeypatch, lambda m: 0.96, in_range=0.08)
    assert done is True and prim.handed_over and len(skill.handed) == 1
    assert skill.robot.ctl.arm[0] == pytest.approx(1.0)  # at the goal the next moves were planned from


def test_blocked_far_every_time_it_fails_after_its_retries_saying_where(monkeypatch):
    prim, skill, done = run_manipulate(monkeypatch, lambda m: 0.3, retry_limit=3)
    assert isinstance(done, str) and "blocked" in done and "after 3 tries" in done
    assert prim.retry == 3 and len(skill.robot.looks) == 2


def test_a_path_that_starts_in_contact_is_judged_from_where_it_gets_free():
    in_contact_then_free = lambda qs: np.array([q[0] > 0.1 for q in qs])  # noqa: E731
    assert decide(PATH, in_contact_then_free, hand_at, TARGET, in_range=0.08).kind == "execute"
    then_blocked = lambda qs: np.array([0.1 < q[0] < 0.5 for q in qs])  # noqa: E731
    d = decide(PATH, then_blocked, hand_at, TARGET, in_range=0.08)
    assert d.kind == "sense_again" and 0.4 < d.path[-1][0] < 0.5


def test_no_path_keeping_the_error_s_margin_it_plans_over_the_model_and_checks_that(monkeypatch):
    monkeypatch.setattr(ScriptedPlanner, "refuse_above", 0.011)
    prim, skill, done = run_manipulate(monkeypatch, lambda m: 0.96, in_range=0.08)
    assert done is True and prim.handed_over  # planned over the model, blocked near the target
    assert skill.margins[0] > 0.011 and skill.margins[1] is None  # the inflated try, then the model
