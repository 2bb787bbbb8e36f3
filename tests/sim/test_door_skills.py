"""close(oven) in the kitchen: from a door left at 80 degrees the skill sweeps it shut, judged by
its own look and by the simulator, without shoving the oven back on the counter (the hand
touching the open door on its way there and pushing on past shut slid the oven 7 cm into the
wall, where perception then lost it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.sim


def test_close_shuts_the_door_and_leaves_the_oven_where_it_stood(kitchen):
    from kejia_bt.skills.base import SkillStatus
    from sim.navigation import teleport
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    world.people.put_in_oven("cup")
    world.people.set_door(math.radians(80))
    teleport(world, world.places["counter"])
    world.navigation.reset(world.places["counter"])
    for _ in range(5):
        world.step()
    before = kitchen.oven.pose.p[0].cpu().numpy()[:2].copy()
    skill = world.skill("close(oven)")
    skill.start("close(oven)")
    status = SkillStatus.RUNNING
    for _ in range(1500):  # 75 s of world time
        world.perceive()
        status = skill.step()
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    assert status is SkillStatus.SUCCESS, skill.failure
    assert float(kitchen.mechanics.door_angle[0]) < kitchen.mechanics.spec.closed_angle
    moved = np.linalg.norm(kitchen.oven.pose.p[0].cpu().numpy()[:2] - before)
    assert moved < 0.02, f"the oven was pushed {moved * 100:.1f} cm"
