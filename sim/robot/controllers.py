"""The robot's low-level controllers: targets that persist between ticks, turned into the env's action.

Skills command the robot by setting these targets (base velocity, arm joint targets with a speed
limit, gripper, head pan/tilt, torso); :meth:`Controllers.action` makes the 13-D ``pd_joint_pos``
action of :class:`sim.env.agent.KejiaFetch` from them once per control step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.env.agent import TUCK_ARM

GRIPPER_OPEN, GRIPPER_CLOSED = 0.04, 0.0  # finger joint targets (m, each finger)


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class Controllers:
    """Targets of the robot's low-level controllers, kept between ticks."""

    base_v: float = 0.0  # m/s forward
    base_w: float = 0.0  # rad/s
    arm: np.ndarray = field(default_factory=lambda: TUCK_ARM.copy())  # joint targets now
    arm_goal: np.ndarray = field(default_factory=lambda: TUCK_ARM.copy())  # where `arm` is heading
    arm_speed: float = 0.8  # rad/s, the most any arm joint target moves
    finger: float = GRIPPER_OPEN
    head: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.7]))  # pan, tilt
    torso: float = 0.2

    CONTINUOUS = (2, 4, 6)  # upperarm, forearm and wrist roll: no limits, go the short way round
    _path: list = field(default_factory=list, repr=False)  # waypoints before arm_goal (arm_along)
    _path_goal: np.ndarray | None = field(default=None, repr=False)

    def arm_to(self, q, speed: float | None = None) -> None:
        goal = np.asarray(q, float).copy()
        for j in self.CONTINUOUS:
            goal[j] = self.arm[j] + wrap(goal[j] - self.arm[j])
        self.arm_goal = goal
        if speed is not None:
            self.arm_speed = speed

    def arm_along(self, waypoints, speed: float | None = None) -> None:
        """Follow joint-space waypoints (a planned path) to the last, along the straight segments
        between them (the ones the collision checker passed), the fastest joint at the speed
        limit, without stopping at each: the step left at a waypoint goes on along the next.
        Any later :meth:`arm_to` (or a new ``arm_goal``) ends it."""
        points, ref = [], self.arm
        for q in waypoints:
            q = np.asarray(q, float).copy()
            for j in self.CONTINUOUS:
                q[j] = ref[j] + wrap(q[j] - ref[j])
            points.append(q)
            ref = q
        if not points:
            return
        self.arm_goal = points[-1]
        self._path, self._path_goal = points[:-1], self.arm_goal
        if speed is not None:
            self.arm_speed = speed

    def arm_at(self, q) -> None:
        """The arm's target and goal at ``q`` at once, no motion towards it at the speed limit
        (a path followed by IK a step at a time; a stop where the joints are)."""
        self.arm = np.asarray(q, float).copy()
        self.arm_goal = self.arm.copy()

    def turn_arm(self, shift) -> None:
        """The joints' coordinates were shifted by ``shift`` (whole turns of continuous joints: the
        same pose): the target, the goal and the path's waypoints go with them, in place (the
        path stays the goal's)."""
        shift = np.asarray(shift, float)
        self.arm += shift
        self.arm_goal += shift
        for q in self._path:
            q += shift

    def arm_settled(self, tol: float = 1e-6) -> bool:
        return bool(np.abs(self.arm_goal - self.arm).max() <= tol)

    def advance(self, dt: float) -> None:
        step = self.arm_speed * dt
        if self._path_goal is not self.arm_goal:  # (a move commanded since: the path is over)
            self._path, self._path_goal = [], None
        if self._path_goal is None:
            self.arm = self.arm + np.clip(self.arm_goal - self.arm, -step, step)
            return
        for q in [*self._path, self.arm_goal]:
            delta = q - self.arm
            need = float(np.abs(delta).max())
            if need > step:
                self.arm = self.arm + delta * (step / need)
                return
            self.arm, step = q.copy(), step - need
            if self._path:
                self._path.pop(0)

    def action(self) -> np.ndarray:
        gripper = float(np.clip((self.finger + 0.01) / 0.03 - 1.0, -1.0, 1.0))  # [-0.01, 0.05] -> [-1, 1]
        return np.concatenate([self.arm, [gripper], self.head, [self.torso], [self.base_v, self.base_w]]).astype(np.float32)
