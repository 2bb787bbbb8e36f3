"""Algorithm 3's loop on a scripted arm (no simulator): one move per step, a stop on the effort
spike of a contact ahead, not on a push from the side; the guard's back-off and hand-back."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torch", reason="the learn extra (torch) is not installed")
sapien = pytest.importorskip("sapien", reason="the sim extra (sapien) is not installed")

from scripted_arm import Scripted, ScriptedArm  # noqa: E402  (tests/end_to_end/scripted_arm.py)

from sim.end_to_end.labels import GO, LEFT, MOVES  # noqa: E402
from sim.end_to_end.servo import Servo  # noqa: E402


class Skill:
    def __init__(self, robot):
        self.robot, self.action, self.feedback = robot, "press(button)", ""
        self.end_to_end_log, self.guard_fired, self.handed_back = [], [], []

    def hand_back(self, why):
        self.handed_back.append(why)
        return False


def run(servo, skill, ticks=200):
    for _ in range(ticks):
        done = servo.advance(skill)
        if done is not False:
            return done
        skill.robot.step()
        if skill.handed_back:
            return None
    return "ran out"


def test_the_loop_starts_with_go_moves_once_a_step_and_stops_on_the_contact_spike():
    arm = ScriptedArm(wall=0.05)
    net = Scripted([LEFT, LEFT])
    servo = Servo("button", [1.0, 0.0, 0.0], policy=net, step=0.002, finish="press")
    skill = Skill(arm)
    assert run(servo, skill) is True
    assert net.seen[:3] == [GO, LEFT, LEFT]  # a_{t-1} starts as go, then the move made
    assert servo.contact is True and arm.images == len(servo.moves)
    assert np.isclose(arm.true[1], 0.004)  # two moves left, 2 mm each
    # it stopped at the wall, within a few steps of reaching it, and pushed on past the contact
    go_steps = servo.moves.count(GO)
    assert 0.05 / 0.002 <= go_steps <= 0.05 / 0.002 + 6, go_steps
    assert arm.ctl.arm[0] > arm.wall and skill.end_to_end_log[-1]["contact"] is True
    assert skill.end_to_end_log[-1]["counts"]["left"] == 2 and not skill.guard_fired


def test_a_push_from_the_side_is_not_a_contact_and_contact_before_alignment_fails():
    arm = ScriptedArm(wall=0.05)
    servo = Servo("button", [1.0, 0.0, 0.0], policy=Scripted([GO] * 5), step=0.002)
    skill = Skill(arm)
    for _ in range(6):
        assert servo.advance(skill) is False
        arm.step()
    arm.push = np.array([0.0, 0.03, 0.0])  # a shove sideways: a big tracking error, not ahead
    assert servo.advance(skill) is False and servo.contact is None
    arm.step()
    arm.push = np.zeros(3)
    assert run(servo, skill) is True and servo.contact
    arm = ScriptedArm(wall=1.0)
    servo = Servo("button", [1.0, 0.0, 0.0], policy=Scripted([GO, GO, LEFT] + [LEFT] * 50), step=0.002)
    skill = Skill(arm)
    for _ in range(3):
        assert servo.advance(skill) is False
        arm.step()
    arm.wall = -0.01  # something comes at the hand while it moves sideways
    arm.step()
    why = run(servo, skill)
    assert isinstance(why, str) and "contact before the target was reached" in why and MOVES[LEFT] in why


def test_the_guard_backs_off_and_hands_back_to_planning():
    arm = ScriptedArm(wall=1.0)
    servo = Servo("button", [1.0, 0.0, 0.0], policy=Scripted([], margin=0.01), step=0.002)
    skill = Skill(arm)
    assert run(servo, skill) is None
    assert skill.handed_back and "unsure" in skill.handed_back[0] and len(skill.guard_fired) == 1
    assert arm.ctl.arm[0] < 0.0  # backed off along the approach
    arm = ScriptedArm(wall=1.0)  # no contact within the travel: fire too
    servo = Servo("button", [1.0, 0.0, 0.0], policy=Scripted(), step=0.002, max_travel=0.02)
    skill = Skill(arm)
    assert run(servo, skill) is None and "no contact after" in skill.guard_fired[0]
