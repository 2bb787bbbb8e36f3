"""The approach along the button's axis (sim.skills.primitives.Approach; no simulator) says
"nothing met" only once the arm has caught up with the end of its travel: under a push, with
the gears' backlash, the drives lagged the moving command by 9 mm, the command reached its end
with the finger tips 8 mm short and the button pushed 0.4 mm of the 2.5 that count."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("ompl", reason="the planner extra (ompl) is not installed")

from sim.skills.primitives import Approach  # noqa: E402


class _LaggingArm:
    """A robot whose arm error is ``lag`` rad while the command moves; once the command stands,
    the error shrinks by ``decay`` per control step (the arm catching up; the readings move as
    it does), from control step ``blocked_at`` on it grows (the finger pressed against the
    button at the end of its travel), and with ``creep`` it wavers without settling (the gears'
    play)."""

    dt = 0.05

    def __init__(self, lag: float = 0.009, decay: float = 0.6, blocked_at: int | None = None, creep: bool = False) -> None:
        self.error, self.decay, self.blocked_at, self.creep, self.steps = lag, decay, blocked_at, creep, 0
        self.ctl = SimpleNamespace(arm=np.zeros(7), arm_at=lambda q: None)

    def arm_effort_error(self) -> float:
        return self.error

    def qpos(self):
        return np.full(15, -self.error)

    def ik(self, pose, q_init=None):
        return np.zeros(15)

    def tick(self, approach: Approach) -> None:
        self.steps += 1
        if approach.offset >= -approach.past:
            return  # (the command still moves: the lag stays)
        if self.blocked_at is not None and self.steps >= self.blocked_at:
            self.error += 0.004
        elif self.creep:
            self.error = 0.009 + 0.0005 * (self.steps % 2)
        else:
            self.error *= self.decay


def _run(robot: _LaggingArm, approach: Approach, most: int = 400) -> tuple[bool | None, int]:
    skill = SimpleNamespace(robot=robot, action="press(button)", feedback="")
    for _ in range(most):
        if approach.advance(skill) is True:
            return approach.contact, robot.steps
        robot.tick(approach)
    raise AssertionError("the approach never ended")


def _approach() -> Approach:
    return Approach(np.zeros(3), np.array([1.0, 0.0, 0.0]), "approach", start=0.02, past=0.012, speed=0.03)


def test_nothing_met_is_said_only_after_the_arm_caught_up():
    robot = _LaggingArm()
    contact, steps = _run(robot, _approach())
    travel = round((0.02 + 0.012) / (0.03 * robot.dt))  # control steps the command moves
    assert contact is False
    assert steps > travel  # it waited at the end
    assert robot.error < 2e-4  # until the arm stood there


def test_a_press_felt_while_waiting_at_the_end_is_a_contact():
    robot = _LaggingArm(decay=0.8, blocked_at=25)  # the tip reaches the button after the command ended
    contact, _ = _run(robot, _approach())
    assert contact is True


def test_the_wait_is_bounded():
    robot = _LaggingArm(creep=True)
    approach = _approach()
    contact, steps = _run(robot, approach)
    assert contact is False
    assert steps <= round((0.02 + 0.012) / (0.03 * robot.dt)) + approach.catch_up_s / robot.dt + approach.hold + 2
