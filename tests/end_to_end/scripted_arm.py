"""A scripted arm and a scripted 'network' for the end-to-end tests (no simulator).

The arm's first three joints are the hand's position. It follows its command, except through a
wall at x = ``wall`` (a contact ahead) and while a person pushes it (``push``, added to the
hand). Its gripper camera sees the object's face fill the picture's centre nearer than the reach
depth once the hand is at x >= ``near``.
"""

from __future__ import annotations

import numpy as np
import sapien

from sim.end_to_end.labels import GO
from sim.env.agent import Q_ARM


class Ctl:
    """The arm's controller: it takes each command at once and counts them."""

    def __init__(self, arm):
        self.arm, self.arm_goal, self.finger = arm.copy(), arm.copy(), 0.0
        self.moves = 0

    def arm_to(self, q, speed=0.8):
        self.moves += 1
        self.arm, self.arm_goal = np.asarray(q, float).copy(), np.asarray(q, float).copy()

    def arm_settled(self, tol=1e-3):
        return True


class ScriptedArm:
    def __init__(self, wall=0.05, near=np.inf):
        self.wall, self.near = wall, near
        self.push = np.zeros(3)
        q = np.zeros(7)
        self.ctl = Ctl(q)
        self.true = q.copy()
        self.images = 0

    def _q(self, arm):
        q = np.zeros(15)
        q[Q_ARM] = arm
        return q

    def step(self):
        self.true = self.ctl.arm.copy()
        self.true[0] = min(self.true[0], self.wall)
        self.true[:3] += self.push

    def qpos(self):
        return self._q(self.true)

    def commanded_qpos(self):
        return self._q(self.ctl.arm_goal)

    def fk(self, q):
        return sapien.Pose(p=np.asarray(q, float)[Q_ARM][:3].tolist())

    def ik(self, pose, q_init=None, max_jump=None, thorough=False):
        arm = np.zeros(7)
        arm[:3] = pose.p
        return self._q(arm)

    def arm_effort_error(self):
        return float(np.abs(self.ctl.arm - self.true).max())

    def hand_rgbd(self, size=64, fov=None):
        self.images += 1
        depth = np.full((size, size), 150, np.uint16)
        if self.true[0] >= self.near:
            depth[size // 4:3 * size // 4, size // 4:3 * size // 4] = 100
        return np.zeros((size, size, 3), np.uint8), depth


class Scripted:
    """A 'network' that says the moves it is given, then go, each with ``margin``."""

    def __init__(self, moves=(), margin=0.9):
        self.moves, self.margin, self.meta, self.seen = list(moves), margin, {"image_size": 64}, []

    def decide(self, image, depth, prev):
        self.seen.append(prev)
        move = self.moves.pop(0) if self.moves else GO
        return move, self.margin, np.eye(5)[move]
