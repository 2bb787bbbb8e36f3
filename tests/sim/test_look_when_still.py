"""An arm skill looks only once its torso and head have reached where they are being taken
(sim.skills.sequence.ArmSkill._head_still; no simulator), at most ``head_wait_most`` ticks late.
The head was pointed as the skill began, the torso then rose 10 cm, and in kitchen 61 (the oven
1 m ahead) the look aimed 10 cm high found no oven: open(oven) and press(button) gave up."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

pytest.importorskip("ompl", reason="the planner extra (ompl) is not installed")

from sim.skills.sequence import ArmSkill  # noqa: E402


def _skill(head: list[float], torso: list[float]) -> ArmSkill:
    skill = ArmSkill.__new__(ArmSkill)
    readings = {"head": iter(head), "torso": iter(torso)}
    skill.robot = SimpleNamespace(head_error=lambda: next(readings["head"]), torso_error=lambda: next(readings["torso"]))
    skill.head_waited = 0
    return skill


def test_the_look_waits_for_the_torso_and_the_head():
    skill = _skill(head=[0.001, 0.001, 0.001], torso=[0.08, 0.02, 0.001])
    assert not skill._head_still()  # the torso still rising
    assert not skill._head_still()
    assert skill._head_still()


def test_a_head_still_turning_holds_the_look():
    skill = _skill(head=[0.2, 0.01, 0.002], torso=[0.0, 0.0, 0.0])
    assert [skill._head_still() for _ in range(3)] == [False, False, True]


def test_the_wait_is_bounded():
    n = ArmSkill.head_wait_most
    skill = _skill(head=[0.5] * (n + 1), torso=[0.0] * (n + 1))
    assert not any(skill._head_still() for _ in range(n))
    assert skill._head_still()


def test_a_robot_without_a_head_reading_looks_at_once():
    skill = ArmSkill.__new__(ArmSkill)
    skill.robot = SimpleNamespace()
    assert skill._head_still()
