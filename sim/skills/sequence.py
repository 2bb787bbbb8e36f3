"""Arm skills as sequences of motion primitives, run one control step at a time.

An :class:`ArmSkill` first drives back onto its place if a failed skill left the base off it,
points the head where it works (:meth:`ArmSkill.look_target`), looks, and builds its sequence of
primitives (:mod:`sim.skills.primitives`) from what it saw (:meth:`ArmSkill.script`); then it
runs them in turn. The arm's tracking error (targets vs joint readings) far above normal means
the arm is blocked: the skill stops and fails with the primitive it was in.

Before running, each free-space :class:`~sim.skills.primitives.Reach` becomes a joint move to a
configuration from which the lines and arcs that follow stay feasible (:func:`plan_starts`).
"""

from __future__ import annotations

import os

import numpy as np
import sapien

from kejia_bt.navigation.skill import NavigateSkill
from kejia_bt.skills.base import SkillStatus
from sim.env.agent import Q_ARM, TUCK_ARM
from sim.perception import TEMPLATES
from sim.scene import collision_scene
from sim.skills.base import SimSkill
from sim.skills.poses import OPEN, carry_pose
from sim.skills.primitives import Arc, Joints, Line, Primitive, Reach


class ArmSkill(SimSkill):
    """Base of the arm skills: subclasses give :meth:`script` (and :meth:`look_target`,
    :meth:`finish`, :meth:`released`)."""

    timeout = 60.0
    blocked_error = 0.25  # rad of tracking error: the arm is blocked
    torso = 0.3
    rrt_margin = 0.005  # m kept from the scene on RRT moves (the PhysX checker)
    model_margin = 0.01  # m kept from the scene on RRT moves over the robot's own collision model
    #: what RRT moves check against: "model", the robot's own collision model of what it perceived
    #: (sim.robot.collision_model), or "physx", the simulator's live scene (its ground truth)
    motion_checking = os.environ.get("KEJIA_ARM_CHECKER", "model")
    rrt_budget = 0.05  # s of planning per tick
    rrt_timeout = 45.0  # s of planning before an RRT move gives up (2-60 s measured here under load)
    look_ticks = 8  # ticks for the head to turn before the look
    redock = True  # drive back onto the place first if the base is off it
    put_at: np.ndarray | None = None  # where the skill sets its object down (place, put_in)

    def on_start(self) -> None:
        robot = self.robot
        self.phase = "look"
        self.wait = self.look_ticks
        self.steps: list[Primitive] = []
        self.i = 0
        self.gripped = False
        self.rrt_log: list[tuple[str, float, int]] = []  # (label, planning seconds, path length)
        self.realign: NavigateSkill | None = None
        if self.redock:
            # a skill that failed half-way may have left the base off its place (a step back)
            place = self.navigation_place()
            goal = self.kitchen.places[place]
            x, y, yaw = robot.base_pose()
            if np.hypot(goal.x - x, goal.y - y) > 0.03 or abs(np.remainder(goal.theta - yaw + np.pi, 2 * np.pi) - np.pi) > 0.05:
                self.realign = NavigateSkill(self.navigation)  # type: ignore[arg-type]  # (the world: a World too)
                self.realign.start(f"navigate({place})")
        robot.ctl.torso = self.torso
        self._point_head()

    def navigation_place(self) -> str:
        return self.belief.where_am_i()

    def motion_checker(self):
        """The collision checker of this skill's RRT moves (see :attr:`motion_checking`)."""
        robot = self.robot
        if self.motion_checking != "model":
            return robot.collision_checker(margin=self.rrt_margin)
        held = robot.holding()
        scene = collision_scene(self.kitchen, self.belief.oven, self.belief.positions, robot.base_pose(),
                                skip=[held] if held else [])
        radius = None
        if held:
            t = TEMPLATES.get(held)
            radius = float(np.hypot(t.length / 2, t.height / 2)) if t else 0.06
        return robot.collision_model(scene, margin=self.model_margin, held_radius=radius)

    def _point_head(self) -> None:
        target = self.look_target()
        if target is not None:
            self.robot.look_at(target)

    # ---- hooks ----------------------------------------------------------------------------------
    def look_target(self):
        """Where to point the head before the look (None: leave it)."""
        return None

    def script(self) -> list[Primitive] | str:
        """The primitives from what the look saw, or why there are none."""
        raise NotImplementedError

    def finish(self) -> SkillStatus:
        return SkillStatus.SUCCESS

    def released(self) -> None:
        """The hand let go of what it held (the robot knows where it put it: see :meth:`put`)."""

    def abort(self) -> None:
        """Leave the arm safe: hold still where it is (a scripted retreat could hit things)."""
        ctl = self.robot.ctl
        ctl.arm_goal = ctl.arm.copy()

    def on_stop(self) -> None:
        if self.realign is not None:
            self.realign.stop()
        self.abort()

    # ---- the runner -----------------------------------------------------------------------------
    def on_step(self) -> SkillStatus:
        robot = self.robot
        if self.overdue():
            self.abort()
            return self.fail(f"{self.action}: not done after {self.timeout:.0f} s")
        if self.realign is not None:
            status = self.realign.step()
            if status is SkillStatus.RUNNING:
                return SkillStatus.RUNNING
            why, self.realign = self.realign.failure, None
            if status is SkillStatus.FAILURE:
                return self.fail(f"{self.action}: could not get back onto the place ({why})")
            self._point_head()
            self.wait = self.look_ticks
        if self.wait > 0:
            self.wait -= 1
            return SkillStatus.RUNNING
        if self.phase == "look":
            self.belief.look()
            plan = self.script()
            if isinstance(plan, str):
                self.abort()
                return self.fail(f"{self.action}: {plan}")
            self.steps = plan_starts(self, plan)
            self.phase = self.steps[0].label if self.steps else "done"
            return SkillStatus.RUNNING
        if self.i >= len(self.steps):
            return self.finish()
        step = self.steps[self.i]
        self.phase = step.label or step.kind
        if step.checks_contact and robot.arm_effort_error() > self.blocked_error:
            if not step.optional:
                self.abort()
                return self.fail(f"{self.action}: the arm is blocked ({step.label or step.kind})")
            robot.ctl.arm = robot.qpos()[Q_ARM]  # an optional step met resistance: stop it there
            robot.ctl.arm_goal = robot.ctl.arm.copy()
            self._next()
            return SkillStatus.RUNNING
        self.feedback = f"{self.action}: {step.label or step.kind} ({self.i + 1}/{len(self.steps)})"
        self.progress = self.i / max(1, len(self.steps))
        done = step.advance(self)
        if isinstance(done, str) and step.optional:
            step.stop_here(self)
            done = True
        if isinstance(done, str):
            self.abort()
            return self.fail(f"{self.action}: {done}")
        if done:
            if step.gripper is not None and not self.gripped:
                robot.ctl.finger = step.gripper
                if step.gripper >= OPEN and robot.held is not None:  # let go: out of the hand now,
                    robot.let_go()  # even if a later primitive fails, and where it was put
                    self.released()
                self.gripped = True
                self.wait = max(step.settle, 12)
                return SkillStatus.RUNNING
            self.wait = 0 if step.gripper is not None else step.settle
            self._next()
        return SkillStatus.RUNNING

    def _next(self) -> None:
        self.i += 1
        self.gripped = False


# ---- arm configurations for whole paths ----------------------------------------------------------
def chain_starts(robot, poses: list[sapien.Pose], tries: int = 12, max_jump: float = 0.3, most: int = 4):
    """Up to ``most`` distinct arm configurations (full qpos) for ``poses[0]`` from which IK can
    follow every later pose in turn without a jump (within the joint limits), the current
    arm's seed first: the start of a path (approach, grasp, pull round the hinge) is chosen so
    the whole path stays feasible."""
    kin = robot.kinematics
    q_now = robot.qpos()
    q_now[Q_ARM] = robot.ctl.arm
    q_now[3] = robot.ctl.torso
    rng = np.random.default_rng(0)
    seeds = [q_now[Q_ARM]] + list(kin.SEEDS)
    while len(seeds) < tries:
        lo = np.where(np.isfinite(kin.lower[Q_ARM]), kin.lower[Q_ARM], -np.pi)
        hi = np.where(np.isfinite(kin.upper[Q_ARM]), kin.upper[Q_ARM], np.pi)
        seeds.append(rng.uniform(lo, hi))
    found: list[np.ndarray] = []
    for arm in seeds:
        q0 = q_now.copy()
        q0[Q_ARM] = arm
        start = kin.solve(poses[0], q0, max_jump=10.0)
        if start is None or any(np.abs(start[Q_ARM] - f[Q_ARM]).max() < 0.1 for f in found):
            continue
        q, ok = start, True
        for pose in poses[1:]:
            q = kin.solve(pose, q, max_jump=max_jump)
            if q is None:
                ok = False
                break
        if ok:
            found.append(start)
            if len(found) >= most:
                break
    return found


def chain_start(robot, poses: list[sapien.Pose], tries: int = 12, max_jump: float = 0.3):
    """The first of :func:`chain_starts`, or None when no start found does it."""
    found = chain_starts(robot, poses, tries, max_jump, most=1)
    return found[0] if found else None


def plan_starts(skill: ArmSkill, steps: list[Primitive]) -> list[Primitive]:
    """Turn each chained :class:`Reach` into a :class:`Joints` move to a configuration from which
    the lines and arcs that follow it stay feasible (:func:`chain_starts`)."""
    out = list(steps)
    for i, step in enumerate(steps):
        if not isinstance(step, Reach) or not step.chain:
            continue
        poses, last = [step.pose], step.pose
        for nxt in steps[i + 1:]:
            if isinstance(nxt, Line):
                poses += nxt.samples_from(last)
                last = nxt.end()
            elif isinstance(nxt, Arc):
                poses += nxt.samples()
                last = nxt.end()
            else:
                break
        if len(poses) == 1:
            continue
        # no random seeds: sane arms; an RRT move gets several goals (any will do: RRT is far
        # more reliable with several, shared/FACTS.md)
        starts = chain_starts(skill.robot, poses, tries=1 + len(skill.robot.kinematics.SEEDS), most=4 if step.avoid else 1)
        if starts:
            out[i] = Joints(starts[0][Q_ARM], step.label, gripper=step.gripper, settle=step.settle, avoid=step.avoid,
                            alternatives=tuple(s[Q_ARM] for s in starts[1:]))
    return out


def home(robot) -> list[Primitive]:
    """Back to the tuck pose by way of the carry pose (straight joint motion from an arm reaching
    into the oven would sweep through the door or the counter)."""
    return [Line(carry_pose(robot.base_pose()), "retract", speed=0.15, optional=True),
            Joints(TUCK_ARM, "tuck", avoid=True)]
