"""A roll wound to a whole turn goes on turning without a spin (sim.robot.robot.Robot._unwind):
PhysX keeps a continuous joint within +-2 pi and wraps it when it crosses; a forearm roll moved
past -2 pi within a control step spun 2 rad in 50 ms (its drive's target a turn away), and
open(oven) felt "blocked" sweeping the door (kitchen 3 of bench/skills.py)."""

from __future__ import annotations

import math

import pytest

pytestmark = pytest.mark.sim


def test_a_roll_moved_across_minus_two_pi_turns_smoothly(kitchen):
    import torch

    from sim.env.agent import Q_ARM, TUCK_ARM
    from sim.robot.controllers import wrap
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    robot = world.robot
    start = TUCK_ARM.copy()
    start[4] = -2 * math.pi + 0.05  # the forearm roll wound almost a whole turn
    q = robot.true_qpos()
    q[Q_ARM] = start
    kitchen.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
    robot.ctl.arm, robot.ctl.arm_goal = start.copy(), start.copy()
    robot.faults.reset_arm(start)
    for _ in range(5):
        world.step()
    goal = start.copy()
    goal[4] -= 0.3  # on, the short way: across -2 pi
    robot.ctl.arm_to(goal, speed=0.5)
    worst = 0.0
    for _ in range(30):
        world.step()
        worst = max(worst, robot.arm_effort_error())
    assert worst < 0.1, f"the drives lagged {worst:.2f} rad"
    assert abs(wrap(robot.true_qpos()[Q_ARM][4] - goal[4])) < 0.02
