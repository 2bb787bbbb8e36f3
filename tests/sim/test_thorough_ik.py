"""A move about to be made searches IK harder before it gives up (no simulator: a scripted
solver). At the workspace's edge the first search (24 starts, seed 0) missed a pose beside the
oven's open door that the stance's check had solved 5 mm away; close(oven) failed, twice, and
the popcorn task gave up (kitchen seed 14)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("sapien", reason="the sim extra (sapien) is not installed")

from sim.robot.robot import Robot  # noqa: E402


class EdgeSolver:
    """Finds the pose only from the random starts of seed 2."""

    def __init__(self):
        self.calls = []

    def solve(self, target, q, use_torso=False, max_jump=None, tries=24, seed=0):
        self.calls.append((tries, seed, max_jump))
        return np.ones(15) if seed == 2 and max_jump is None else None


def _robot():
    return SimpleNamespace(kinematics=EdgeSolver(), ctl=SimpleNamespace(torso=0.1), qpos=lambda: np.zeros(15),
                           thorough_searches=Robot.thorough_searches)


def test_a_thorough_search_tries_other_starts_before_none():
    robot = _robot()
    assert Robot.ik(robot, "pose", thorough=True) is not None
    assert [c[:2] for c in robot.kinematics.calls] == [(24, 0), (96, 1), (96, 2)]


def test_the_quick_search_of_the_stance_checks_and_path_following_stay_quick():
    robot = _robot()
    assert Robot.ik(robot, "pose") is None and len(robot.kinematics.calls) == 1
    robot = _robot()
    assert Robot.ik(robot, "pose", max_jump=0.3, thorough=True) is None and len(robot.kinematics.calls) == 1
