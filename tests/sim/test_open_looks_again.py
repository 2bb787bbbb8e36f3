"""open(oven) looks again after the pull (sim.skills.door.Open): the base backs off, the hand
goes aside, and the way round the door's edge is planned from the door as that look sees it.
Letting go of the handle, the hand dragged the door from 0.62 to 1.05 rad as the base backed
(kitchen 14 of bench/skills.py); the way round its edge, planned for 0.62, swept it back shut."""

from __future__ import annotations

import dataclasses

import pytest

pytestmark = pytest.mark.sim


def _labels(steps) -> list[str]:
    return [s.label for s in steps]


def test_the_sweep_is_planned_from_the_look_after_the_pull(kitchen):
    from sim.navigation import teleport
    from sim.skills.primitives import Arc
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    teleport(world, world.places["counter"])
    world.navigation.reset(world.places["counter"])
    robot = world.robot
    robot.ctl.torso = 0.3
    robot.look_at(world.kitchen.oven_look_point(None))
    for _ in range(30):
        world.step()
    world.look()
    assert world.belief.oven is not None and world.belief.oven.door_angle == pytest.approx(0.0, abs=0.05)
    skill = world.skill("open(oven)")
    skill.start("open(oven)")
    first = skill.script()
    labels = _labels(first)
    assert labels.index("pull the door") < labels.index("step back") < labels.index("the hand out of the view") \
        < labels.index("look at the door again") < labels.index("round the door's edge")

    # the look after the pull sees the door dragged on to 1.05 rad: swept on from there, no second pull or step back
    skill.stepped_back = True
    world.belief.oven = dataclasses.replace(world.belief.oven, door_angle=1.05)
    again = skill.script()
    assert _labels(again)[0] == "round the door's edge" and "pull the door" not in _labels(again)
    assert "step back" not in _labels(again) and "step in again" in _labels(again)
    sweep = next(s for s in again if isinstance(s, Arc))
    assert sweep.duration == pytest.approx(skill.push_duration * (skill.angle - 1.05) / (skill.angle - skill.pull_angle))

    # that look did not see the door (the belief kept the percept the pull was planned from): where the pull left it
    world.belief.oven = skill.pulled_from
    predicted = next(s for s in skill.script() if isinstance(s, Arc))
    assert predicted.duration == pytest.approx(skill.push_duration)
