"""Fold the arm in before a drive, along a path round the scene as the robot sees it.

A skill that fails leaves the arm where it stopped (:meth:`~sim.skills.sequence.ArmSkill.abort`:
a scripted retreat could hit things). The drive that follows used to command the tuck straight
and drive at once: in popcorn seed 9 the hand, stopped behind the oven's open door when
``open(oven)`` felt it blocked, swept the door and dragged the oven round by 28 degrees as the
base left for the table, and ``put_in`` could reach the oven from no stance after that.
:class:`StowArm` looks where the hand is (the door, the oven as they now stand), then moves the arm
to the tuck (or, holding something, to the carry pose) along an RRT path over the collision
model; the navigate skill runs it before it drives (:meth:`sim.world.SapienWorld.stow_arm`).
"""

from __future__ import annotations

import numpy as np

from sim.env.agent import TUCK_ARM
from sim.robot.controllers import Controllers, wrap
from sim.skills.poses import carry_pose, moved, rotation_of
from sim.skills.primitives import Joints, Line, Reach
from sim.skills.sequence import ArmSkill

#: rad: the arm's joints within this of the tuck are folded in; m: the hand within this of the
#: carry pose is carrying
TUCKED = 0.05
CARRYING = 0.03


def arm_out(robot) -> bool:
    """Whether the arm stands out of where it drives: not at the tuck, or, holding something,
    the hand not at the carry pose (by the commanded joints: where the arm is being held)."""
    if robot.holding() is None:
        gap = np.asarray(robot.ctl.arm_goal, float) - TUCK_ARM
        for j in Controllers.CONTINUOUS:  # (a roll a whole turn round is where it was)
            gap[j] = wrap(float(gap[j]))
        return float(np.abs(gap).max()) > TUCKED
    hand = np.asarray(robot.fk(robot.commanded_qpos()).p, float)
    return float(np.linalg.norm(hand - np.asarray(carry_pose(robot.base_pose()).p, float))) > CARRYING


class StowArm(ArmSkill):
    """The arm to the tuck (the carry pose with something held) round the scene model."""

    name = "stow_arm"
    #: m the hand first draws back along the way it points (out of the oven, from behind its
    #: door: a path planned from there is short; from in the cavity, within the model's margin of
    #: its walls, RRT found none in 10 s), and at what speed
    withdraw = 0.20
    withdraw_speed = 0.08
    redock = False  # (it folds the arm in where the base stands: the drive goes on from there)
    timeout = 30.0

    def look_target(self):
        return np.asarray(self.robot.fk(self.robot.commanded_qpos()).p, float)  # (what the hand is by)

    def script(self):
        base = self.robot.base_pose()
        hand = self.robot.fk(self.robot.commanded_qpos())
        back = Line(moved(hand, -(rotation_of(hand) @ np.array([1.0, 0.0, 0.0])) * self.withdraw), "draw the hand back",
                    speed=self.withdraw_speed, optional=True)
        if self.robot.holding() is not None:
            return [back, Reach(carry_pose(base), "carry", avoid=True, chain=False)]
        return [back, Joints(TUCK_ARM, "tuck", avoid=True)]
