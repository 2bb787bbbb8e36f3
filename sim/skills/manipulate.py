"""Algorithm 2 of the paper (Section 6.1): a reach planned with RRT, checked with the model
inflated by the current perception error, executed whole, up to its blocking point, or sensed
again from closer.

1. plan a path with RRT-Connect over the robot's collision model of what it perceived: first
   keeping the error's margin (such a path is valid as planned), else with the model's own
   small margin; no path: fail;
2. check the path with the model inflated by the *error estimate* (:class:`ErrorEstimate`: it
   grows with the camera's rotation error and the distance to the target, and shrinks when the
   gripper and the target are seen together);
3. valid: execute it; else execute it up to its blocking point p (the last state the inflated
   model lets through);
4. p within reach of the target: hand over to the end-to-end layer (the skill's
   :meth:`~sim.skills.sequence.ArmSkill.end_to_end` hook; until issue 12 fills it, the skill's
   own closing moves run from there);
5. otherwise sense again from where the hand now is (closer: the error shrinks), and retry, at
   most ``retry_limit`` times; then fail, saying where the path was blocked.

:func:`decide` is step 2-4 as a pure function (tested with scripted blocking); :class:`Manipulate`
is the primitive that runs the loop one control step at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sim.env.agent import Q_ARM
from sim.robot.motion import ArmMotionPlanner
from sim.skills.primitives import Primitive, Progress

if TYPE_CHECKING:
    from sim.skills.sequence import ArmSkill


@dataclass(frozen=True)
class ErrorEstimate:
    """How far a target may be from where perception puts it (metres).

    ``floor + distance * tan(rotation)``: a camera whose calibration may be off by ``rotation``
    misplaces a point ``distance`` away by that much; halved (``together``) when the gripper and
    the target are seen in one picture (their offset is measured, not the camera's model)."""

    rotation: float = math.radians(1.5)
    floor: float = 0.004
    together: float = 0.5
    most: float = 0.06

    def at(self, distance: float, seen_together: bool = False) -> float:
        e = self.floor + max(0.0, distance) * math.tan(self.rotation)
        return min(self.most, e * (self.together if seen_together else 1.0))


@dataclass(frozen=True)
class Decision:
    """What Algorithm 2 does with a planned path: ``kind`` is "execute" (valid under the
    inflated model), "end_to_end" (blocked within reach of the target) or "sense_again"
    (blocked far from it); ``path`` is what to execute (up to the blocking point); ``blocked``
    the hand's distance from the target at that point (m), None when valid."""

    kind: str
    path: list[np.ndarray]
    blocked: float | None = None


def densify(path: list[np.ndarray], step: float) -> list[np.ndarray]:
    out = [np.asarray(path[0], float)]
    for a, b in zip(path, path[1:], strict=False):
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(1, int(math.ceil(np.abs(b - a).max() / step)))
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    return out


def decide(path: list[np.ndarray], free, hand_at, target, in_range: float, step: float = 0.02) -> Decision:
    """Steps 2-4 of Algorithm 2 for ``path`` (arm configurations): ``free(qs)`` says which of
    many configurations the inflated model lets through; ``hand_at(q)`` is the gripper's
    position (FK); ``in_range`` the distance from ``target`` within which a blocked reach hands
    over to the end-to-end layer. A path that starts in contact is judged from where it gets free."""
    dense = densify(path, step)
    ok = np.asarray(free(np.array(dense)), bool)
    # an arm that starts in contact (it just let go of a cup, a push left it against the door)
    # moves off it first: blocked means blocked after it got free
    off = int(np.argmax(ok)) if ok.any() else len(ok)
    if off < len(ok) and ok[off:].all():
        return Decision("execute", dense)
    k = off + int(np.argmin(ok[off:])) if off < len(ok) else 0  # the first blocked state after that
    prefix = dense[:max(1, k)]  # up to the blocking point (the start when the first move is blocked)
    gap = float(np.linalg.norm(np.asarray(hand_at(prefix[-1])) - np.asarray(target, float)))
    return Decision("end_to_end" if gap <= in_range else "sense_again", prefix, gap)


class Manipulate(Primitive):
    """A reach to any of ``goals`` (arm configurations) for work at ``target`` (a world point),
    by Algorithm 2 (see the module's docstring)."""

    kind = "manipulate"
    look_ticks = 8
    #: s of planning before a reach gives up: over the collision model RRT-Connect finds such
    #: reaches in 0.01-1 s (bench/results/manipulation.md); one not found in this will not be
    planning_limit = 8.0
    inflated_limit = 1.5  # s of looking for a path that keeps the error's margin before planning over the model

    def __init__(self, goals, target, label: str = "", *, in_range: float = 0.08, retry_limit: int = 3,
                 estimate: ErrorEstimate = ErrorEstimate(), **options) -> None:
        super().__init__(label, **options)
        self.goals = [np.asarray(g, float) for g in goals]
        self.target = np.asarray(target, float)
        self.in_range, self.retry_limit, self.estimate = in_range, retry_limit, estimate
        self.retry = 0
        self.error: float | None = None
        self.decision: Decision | None = None
        self.handed_over = False
        self.log: list[str] = []  # what each round did, for the feedback and a failure's words
        self._planner: ArmMotionPlanner | None = None
        self._k = 0
        self._sensing = 0  # ticks left for the head to turn before the look again
        self._inflated_try = False  # the planner now searching keeps the error's margin

    def advance(self, skill: ArmSkill) -> Progress:
        robot, ctl = skill.robot, skill.robot.ctl
        if self.error is None:  # the error of the first look, from the head camera
            self.error = self.estimate.at(self._distance_from_camera(skill))
        if self._sensing > 0:
            self._sensing -= 1
            skill.feedback = f"{skill.action}: {self.label} blocked; looking again from closer"
            if self._sensing == 0:
                self.error = self._sense_again(skill)
            return False
        if self.decision is None:
            if self._planner is None:  # first a path that keeps the error's margin: valid as planned
                self._inflated_try = True
                self._planner = ArmMotionPlanner(skill.motion_checker(margin=max(self.error, skill.model_margin)),
                                                 ctl.arm_goal.copy(), self.goals)
            planner = self._planner
            if self._inflated_try and (planner.failure or planner.planning_s > self.inflated_limit):
                # none with that margin: plan over the model itself and see where it is blocked
                self._inflated_try = False
                self._planner = planner = ArmMotionPlanner(skill.motion_checker(), ctl.arm_goal.copy(), self.goals)
            if planner.failure:
                return f"no arm motion {self.label}: {planner.failure}"
            if not planner.step(skill.rrt_budget):
                if planner.planning_s > self.planning_limit and not self._inflated_try:
                    if planner.escaping and planner.goals:
                        # the arm starts touching the model (a held cup against the oven's front):
                        # the model cannot tell a way off; the straight move, felt for contact, can
                        self.log.append("from a start in contact: the straight move")
                        planner.path = [np.asarray(planner.start, float), planner.goals[0]]
                    else:
                        return (f"no collision-free path {self.label} in {self.planning_limit:.0f} s of planning "
                                f"({len(planner.goals)} free goal configurations)")
                else:
                    skill.feedback = f"{skill.action}: planning {self.label} ({planner.planning_s:.1f} s)"
                    return False
            assert planner.path is not None
            inflated = skill.motion_checker(margin=self.error)
            kin = robot.kinematics
            q_full = robot.qpos()

            def hand_at(q_arm):
                q = q_full.copy()
                q[Q_ARM] = q_arm
                return kin.fk(q).p

            self.decision = decide(planner.path, inflated.free, hand_at, self.target, self.in_range)
            d = self.decision
            self.log.append(f"round {self.retry + 1}: error {self.error * 100:.1f} cm, {d.kind}"
                            + (f" (blocked {d.blocked * 100:.0f} cm from the target)" if d.blocked is not None else ""))
            skill.rrt_log.append((self.label, planner.planning_s, len(planner.path)))
            self._k = 0
        d = self.decision
        if self._k < len(d.path):  # the whole path (or its part up to p), without a stop at each waypoint
            ctl.arm_along(d.path[self._k:], speed=0.8)
            self._k = len(d.path)
            return False
        if ctl.arm_settled(1e-3):
            if robot.arm_effort_error() > 0.05:
                return False
            if d.kind == "execute":
                return True
            if d.kind == "end_to_end":
                self.handed_over = True
                if skill.end_to_end(self.target):
                    return True
                # no end-to-end layer: the rest of the planned path, slowly and felt for contact
                # (the moves after the reach were planned from its goal, not from where it stopped)
                rest = densify(self._planner.path, 0.02)[len(d.path):] if self._planner is not None else []
                self.decision = Decision("execute", rest or d.path[-1:])
                self._k = 0
                self.log.append("no end-to-end layer: the rest of the path")
                return False
            # blocked far from the target: sense again from closer, with the error that gives
            self.retry += 1
            if self.retry >= self.retry_limit:
                return (f"the path {self.label} stays blocked {d.blocked * 100:.0f} cm from the target after "
                        f"{self.retry} tries ({'; '.join(self.log)})")
            robot.look_at(self.target)  # sense again: the head turns to the target, then looks
            self._sensing = self.look_ticks
            self.decision, self._planner = None, None
        return False

    def _distance_from_camera(self, skill: ArmSkill) -> float:
        """From the head camera (about 1.35 m above the base with the torso up) to the target."""
        x, y, _ = skill.robot.base_pose()
        return float(np.linalg.norm(self.target - np.array([x, y, 1.05 + skill.robot.ctl.torso])))

    def _sense_again(self, skill: ArmSkill) -> float:
        """Look at the target again with the hand near it: the error at the hand's distance,
        less when the gripper camera sees the target too."""
        robot = skill.robot
        skill.belief.look()
        hand = robot.fk(robot.qpos()).p
        together = skill.sees_with_gripper(self.target)
        return self.estimate.at(float(np.linalg.norm(np.asarray(hand) - self.target)), seen_together=together)
