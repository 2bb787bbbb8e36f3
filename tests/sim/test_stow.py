"""An arm a failed skill left out is folded in before the base drives (sim.skills.stow): the
hand stopped in the oven, past its open door, goes to the tuck round the door, and the drive
leaves the oven where it stood. In popcorn seed 9 the hand, stopped behind the oven's door by a
failed open(oven), swung straight to the tuck as the base left for the table."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sim.env.agent import TUCK_ARM


def test_an_arm_at_the_tuck_is_not_out_and_one_beside_it_is():
    from sim.skills.stow import arm_out

    def robot(arm):
        return SimpleNamespace(holding=lambda: None, ctl=SimpleNamespace(arm_goal=np.asarray(arm, float)))

    assert not arm_out(robot(TUCK_ARM))
    assert not arm_out(robot(TUCK_ARM + np.array([0, 0, 0, 0, 2 * math.pi, 0, 0])))  # (the forearm a turn round)
    assert arm_out(robot(TUCK_ARM + np.array([0, 0, 0, 0.3, 0, 0, 0])))


@pytest.mark.sim
def test_the_hand_in_the_oven_is_folded_in_round_the_door_before_the_drive(kitchen):
    import torch

    from kejia_bt.skills.base import SkillStatus
    from sim.env.agent import Q_ARM
    from sim.navigation import teleport
    from sim.skills.poses import look_pose
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    world.people.set_door(math.radians(80))
    teleport(world, world.places["counter"])
    world.navigation.reset(world.places["counter"])
    robot = world.robot
    g = world.kitchen.oven
    inside = kitchen.oven_world_point(((g.cavity_lo[0] + g.cavity_hi[0]) / 2, (g.cavity_lo[1] + g.cavity_hi[1]) / 2,
                                       (g.cavity_lo[2] + g.cavity_hi[2]) / 2))
    front = kitchen.oven_world_point((1.0, 0, 0)) - kitchen.oven_world_point((0, 0, 0))
    q = robot.ik(look_pose(np.asarray(inside) + front * 0.05, -front), q_init=robot.qpos())
    assert q is not None
    kitchen.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
    robot.ctl.arm, robot.ctl.arm_goal = q[Q_ARM].copy(), q[Q_ARM].copy()
    robot.faults.reset_arm(robot.true_qpos()[Q_ARM])
    for _ in range(10):
        world.step()
    oven, door = kitchen.oven.pose.p[0].cpu().numpy()[:2].copy(), float(kitchen.mechanics.door_angle[0])
    skill = world.skill("navigate(table)")
    skill.start("navigate(table)")
    assert "folding the arm in" in skill.feedback
    status = SkillStatus.RUNNING
    for _ in range(1200):  # 60 s of world time
        world.perceive()
        status = skill.step()
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    assert status is SkillStatus.SUCCESS, skill.failure
    assert np.abs(robot.qpos()[Q_ARM] - TUCK_ARM).max() < 0.05
    moved = np.linalg.norm(kitchen.oven.pose.p[0].cpu().numpy()[:2] - oven)
    assert moved < 0.01, f"the oven was pushed {moved * 100:.1f} cm"
    assert abs(float(kitchen.mechanics.door_angle[0]) - door) < 0.05
