"""Motion primitives: the arm, gripper and base moves every arm skill is a sequence of.

Each primitive runs one control step at a time: :meth:`Primitive.advance` returns True when it
is done, False while it runs, or a string saying why it cannot go on. Options shared by all:
``gripper`` (a finger target applied once the motion is done, then ``settle`` ticks of
waiting), ``optional`` (a failure or resistance ends the primitive instead of the skill) and
``label`` (the feedback, and the skill's phase while it runs).

* :class:`Reach`: IK for a gripper pose, then joint-space motion at a joint-speed limit;
* :class:`Joints`: joint-space motion to a configuration;
  ``avoid=True`` on either goes round the scene along a collision-free RRT path (OMPL,
  :class:`~sim.robot.motion.ArmMotionPlanner`, planned a slice per tick);
* :class:`Line`: a straight Cartesian line at a set speed, IK every tick;
* :class:`Arc`: a path given as a function of s in [0, 1] (the handle round the door's hinge);
* :class:`Approach`: a line along an axis until the arm meets resistance (a press);
* :class:`Drive`: the base straight ahead or back by a distance;
* :class:`Pause`: the head pointed somewhere, a few ticks of waiting;
* :class:`LookAgain`: a fresh look, and the skill's script made again from it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import sapien

from sim.env.agent import Q_ARM
from sim.robot.motion import ArmMotionPlanner
from sim.skills.poses import lerp_pose, look_pose

if TYPE_CHECKING:
    from sim.skills.sequence import ArmSkill

Progress = bool | str  # True: done; False: running; a string: why it failed


class Primitive:
    """One move of an arm skill (see the module's docstring)."""

    kind = "primitive"
    checks_contact = True  # a tracking error far above normal while it runs means the arm is blocked

    def __init__(self, label: str = "", *, gripper: float | None = None, settle: int = 0, optional: bool = False) -> None:
        self.label = label
        self.gripper = gripper
        self.settle = settle
        self.optional = optional

    def advance(self, skill: ArmSkill) -> Progress:
        raise NotImplementedError

    def stop_here(self, skill: ArmSkill) -> None:
        """Give up the motion where the arm is (an optional primitive that met resistance)."""
        ctl = skill.robot.ctl
        ctl.arm_goal = ctl.arm.copy()

    def plan_again(self, skill: ArmSkill) -> bool:
        """The arm met resistance on the way: plan the motion again from where it stands, if this
        primitive can (True) and has not done so already; otherwise the step fails (False)."""
        return False

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.label!r})"


def _joint_speed(speed: float) -> float:
    return speed if speed > 0.2 else 0.8  # (a Cartesian speed given to a joint move: the default)


class Joints(Primitive):
    """Joint-space motion to ``q`` (7 arm joints); with ``avoid``, along an RRT path round the
    scene, to ``q`` or any of ``alternatives``."""

    kind = "joints"

    def __init__(self, q, label: str = "", *, speed: float = 0.8, avoid: bool = False, alternatives=(),
                 done_effort: float = 0.05, **options) -> None:
        super().__init__(label, **options)
        self.q = np.asarray(q, float)
        self.speed = speed
        self.avoid = avoid
        self.alternatives = tuple(alternatives)
        self.done_effort = done_effort
        self._sent = False
        self._planner: ArmMotionPlanner | None = None
        self._path: list[np.ndarray] | None = None
        self._k = 0
        self._straight = False
        self._replanned = False

    def advance(self, skill: ArmSkill) -> Progress:
        if self.avoid:
            return self._avoiding(skill)
        ctl = skill.robot.ctl
        if not self._sent:
            if self._straight_blocked(skill):
                # the straight joint move would cut through what the arm's model holds (the wrist
                # swept through the torso on its way from the tuck to the oven's handle, kitchen
                # 39): round it along an RRT path instead
                self.avoid = True
                return self._avoiding(skill)
            ctl.arm_to(self.q, speed=_joint_speed(self.speed))
            self._sent = True
        return ctl.arm_settled() and skill.robot.arm_effort_error() < self.done_effort

    def _straight_blocked(self, skill: ArmSkill) -> bool:
        """Whether the straight move from the commanded configuration to :attr:`q` leaves the
        collision model's free space while both its ends lie in it (one batched edge check; an
        end in contact, such as a hand closing round what it grasps, is the move's purpose and
        is not second-guessed). Only over the robot's own model (:attr:`ArmSkill.motion_checking`)."""
        if skill.motion_checking != "model":
            return False
        checker = skill.motion_checker()
        start = skill.robot.ctl.arm_goal.copy()
        return checker.is_free(start) and checker.is_free(self.q) and not checker.path_free(start, self.q, 0.02)

    def plan_again(self, skill: ArmSkill) -> bool:
        """Felt blocked along its path: once, a new RRT path from where the arm stands (its drives
        lag a fast path's corners and can cut into what the path went round: the wrist into the
        robot's own torso, tucking after put_in, 2.7 cm deep by the arm's model; a straight move
        goes round the scene the second time); the search may start in contact and move off it
        (:attr:`ArmMotionPlanner.escape`)."""
        if self._replanned:
            return False
        self._replanned = True
        self.avoid = True
        skill.robot.ctl.arm_at(skill.robot.qpos()[Q_ARM])
        self._planner, self._path, self._k, self._straight = None, None, 0, False
        return True

    def _avoiding(self, skill: ArmSkill) -> Progress:
        """Plan an RRT path a slice per tick (the robot holds still meanwhile), then follow it.
        Falls back to the straight move when the planner cannot start (the arm already
        touching something: it must first move off)."""
        robot, ctl = skill.robot, skill.robot.ctl
        if self._planner is None:
            self._planner = ArmMotionPlanner(skill.motion_checker(), ctl.arm_goal.copy(), [self.q, *self.alternatives])
        planner = self._planner
        if planner.failure and self._path is None:
            if not self._straight:
                self._straight = True
                ctl.arm_to(self.q, speed=0.8)
            skill.feedback = f"{skill.action}: {self.label} (straight: {planner.failure})"
            return ctl.arm_settled() and robot.arm_effort_error() < 0.05
        if self._path is None:
            if not planner.step(skill.rrt_budget):
                if planner.planning_s > skill.rrt_timeout and planner.escaping and not self._straight:
                    # the arm starts touching the model (it just let go of a cup on the counter)
                    # and no way off was found: the straight move, felt for contact
                    self._straight = True
                    ctl.arm_to(self.q, speed=0.8)
                    skill.feedback = f"{skill.action}: {self.label} (straight: no way off a contact found)"
                    planner.failure = "started in contact"
                    return False
                if planner.planning_s > skill.rrt_timeout:
                    return f"no collision-free path {self.label or ''} in {skill.rrt_timeout:.0f} s of planning"
                skill.feedback = f"{skill.action}: planning a path {self.label} ({planner.planning_s:.1f} s)"
                return False
            assert planner.path is not None  # (step() returned True)
            self._path, self._k = planner.path, 0
            skill.rrt_log.append((self.label, planner.planning_s, len(planner.path)))
        path = self._path
        if self._k < len(path):
            ctl.arm_along(path[self._k:], speed=0.8)
            self._k = len(path)
            return False
        return ctl.arm_settled(1e-3) and robot.arm_effort_error() < 0.05


class Reach(Primitive):
    """IK for the gripper pose ``pose``, then a joint move there. With ``chain`` (the default),
    the skill first picks the arm configuration from which the lines and arcs after it stay
    feasible (:func:`sim.skills.sequence.plan_starts` turns it into a :class:`Joints`)."""

    kind = "reach"

    def __init__(self, pose: sapien.Pose, label: str = "", *, speed: float = 0.8, avoid: bool = False,
                 chain: bool = True, from_readings: bool = False, done_effort: float = 0.03, **options) -> None:
        super().__init__(label, **options)
        self.pose = pose
        self.speed = speed
        self.avoid = avoid
        self.chain = chain
        self.from_readings = from_readings  # IK from the joint readings rather than the commanded arm
        self.done_effort = done_effort
        self._joints: Joints | None = None
        self._sent = False

    def advance(self, skill: ArmSkill) -> Progress:
        robot = skill.robot
        if self.avoid:
            if self._joints is None:
                q = robot.ik(self.pose, q_init=robot.commanded_qpos(), thorough=True)
                if q is None:
                    return f"no IK solution for {self.label or 'a waypoint'}"
                self._joints = Joints(q[Q_ARM], self.label, avoid=True)
            return self._joints.advance(skill)
        if not self._sent:
            q = robot.ik(self.pose, q_init=None if self.from_readings else robot.commanded_qpos(), thorough=True)
            if q is None:
                return f"no IK solution for {self.label or 'a waypoint'}"
            robot.ctl.arm_to(q[Q_ARM], speed=_joint_speed(self.speed))
            self._sent = True
        return robot.ctl.arm_settled() and robot.arm_effort_error() < self.done_effort


class Follow(Primitive):
    """The gripper along ``path(s)``, s from 0 to 1 over ``duration`` seconds, IK every tick."""

    kind = "follow"

    def __init__(self, path: Callable[[float], sapien.Pose], duration: float, label: str = "", **options) -> None:
        super().__init__(label, **options)
        self.path = path
        self.duration = duration
        self._s = 0.0
        self._lag = 0

    def advance(self, skill: ArmSkill) -> Progress:
        robot, ctl = skill.robot, skill.robot.ctl
        if self._s >= 1.0:
            if robot.arm_effort_error() < 0.05 or self._lag > 20:
                return True
            self._lag += 1
            return False
        if not ctl.arm_settled(1e-3):
            return False  # catching up with a re-solved configuration
        s = min(1.0, self._s + robot.dt / max(self.duration, robot.dt))
        q = robot.ik(self.path(s), q_init=robot.commanded_qpos(), max_jump=0.3)
        if q is not None:
            ctl.arm_at(q[Q_ARM])
        else:  # the branch ends (a joint limit): re-solve, move there at the speed limit
            q = robot.ik(self.path(s), q_init=robot.commanded_qpos())
            if q is None or np.abs(q[Q_ARM] - ctl.arm_goal).max() > 1.2:
                return f"no IK solution along {self.label or 'the path'} at {s:.0%}"
            ctl.arm_to(q[Q_ARM], speed=0.6)
        self._s = s
        return False


class Arc(Follow):
    """A path given as a function of s in [0, 1], followed over ``duration`` seconds."""

    kind = "arc"

    def samples(self, n: int = 20) -> list[sapien.Pose]:
        return [self.path(k / n) for k in range(n + 1)]

    def end(self) -> sapien.Pose:
        return self.path(1.0)


class Line(Follow):
    """A straight Cartesian line from where the hand is commanded to ``pose`` at ``speed`` m/s.
    ``clear``: the arm must keep clear of the scene model along it (into the oven past its open
    door): the reach before it picks, of the arm's branches that follow the line, one that does."""

    kind = "line"

    def __init__(self, pose: sapien.Pose, label: str = "", *, speed: float = 0.08, clear: bool = False, **options) -> None:
        super().__init__(lambda s: pose, 1.0, label, **options)
        self.pose = pose
        self.speed = speed
        self.clear = clear
        self._started = False

    def advance(self, skill: ArmSkill) -> Progress:
        if not self._started:
            start = skill.robot.fk(skill.robot.commanded_qpos())
            self.path = lambda s: lerp_pose(start, self.pose, s)
            self.duration = float(np.linalg.norm(np.asarray(self.pose.p) - np.asarray(start.p))) / self.speed
            self._started = True
        return super().advance(skill)

    def samples_from(self, last: sapien.Pose, n: int = 8) -> list[sapien.Pose]:
        return [lerp_pose(last, self.pose, k / n) for k in range(1, n + 1)]

    def end(self) -> sapien.Pose:
        return self.pose


class Approach(Primitive):
    """The hand along ``-axis`` towards ``point`` (closed fingers first, looking along ``-axis``),
    from ``start`` metres in front of it to ``past`` metres behind it, at ``speed``, until the
    arm meets resistance (a tracking error above ``contact_error`` within ``near`` of the
    point); then it holds still ``hold`` ticks. At the end of the travel the command waits for
    the arm to catch up (:attr:`catch_up_s`) before it says nothing was met. :attr:`contact`
    says whether it met something."""

    kind = "approach"
    catch_up_s = 1.0  # s the command waits at the end of the travel for the arm to get there
    still = 1e-4  # rad a control step: the arm has stopped

    def __init__(self, point, axis, label: str = "", *, start: float = 0.10, past: float = 0.012, reach: float = 0.0,
                 speed: float = 0.03, contact_error: float = 0.01, near: float = 0.02, hold: int = 4, **options) -> None:
        super().__init__(label, **options)
        self.point, self.axis = np.asarray(point, float), np.asarray(axis, float)
        self.offset, self.past, self.reach = start, past, reach
        self.speed, self.contact_error, self.near, self.hold = speed, contact_error, near, hold
        self.contact: bool | None = None
        self._hold = 0
        self._waited = 0  # control steps held at the end of the travel
        self._last_q: np.ndarray | None = None

    def pose_at(self, offset: float) -> sapien.Pose:
        return look_pose(self.point + self.axis * (offset + self.reach), -self.axis)

    def advance(self, skill: ArmSkill) -> Progress:
        robot = skill.robot
        if self.contact is not None:
            if self._hold > 0:
                self._hold -= 1
                return False
            return True
        if robot.arm_effort_error() > self.contact_error and self.offset < self.near:
            self.contact, self._hold = True, self.hold
            skill.feedback = f"{skill.action}: contact"
            return False
        if self.offset < -self.past:
            # the command is at the end of the travel, the arm still behind it (its drives lag a
            # moving command by several mm, more with the gears' backlash: a press under a push
            # stopped 8 mm short and moved the button 0.4 of the 2.5 mm that count): it is held
            # there until the arm stands still (its readings move less than :attr:`still` rad a
            # control step) or :attr:`catch_up_s` has passed; nothing met by then
            self._waited += 1
            q = robot.qpos()[Q_ARM]
            still = self._last_q is not None and float(np.abs(q - self._last_q).max()) < self.still
            self._last_q = q
            if still or self._waited * robot.dt >= self.catch_up_s:
                self.contact, self._hold = False, 0
            return False
        self.offset -= self.speed * robot.dt
        if not self.command(robot):
            return "lost IK on the approach"
        skill.feedback = f"{skill.action}: {self.offset * 100:.1f} cm to the target"
        return False

    def command(self, robot) -> bool:
        """The arm sent towards :meth:`pose_at` the current offset (IK from where it is being
        taken); False when there is no IK solution."""
        q_init = robot.qpos()
        q_init[Q_ARM] = robot.ctl.arm
        q = robot.ik(self.pose_at(self.offset), q_init=q_init)
        if q is None:
            return False
        robot.ctl.arm_at(q[Q_ARM])
        return True


class Drive(Primitive):
    """The base straight ahead by ``distance`` metres (negative: back), at most 0.25 m/s."""

    kind = "base"
    checks_contact = False  # the arm is still; a base move jolts it

    def __init__(self, distance: float, label: str = "", **options) -> None:
        super().__init__(label, **options)
        self.distance = distance
        self._origin: tuple[float, float] | None = None

    def advance(self, skill: ArmSkill) -> Progress:
        robot = skill.robot
        x, y, yaw = robot.base_pose()
        if self._origin is None:
            self._origin = (x, y)
        ox, oy = self._origin
        left = self.distance - ((x - ox) * math.cos(yaw) + (y - oy) * math.sin(yaw))
        if abs(left) < 0.005:
            robot.ctl.base_v = 0.0
            return True
        robot.ctl.base_v = float(np.clip(2.0 * left, -0.25, 0.25))
        robot.ctl.base_w = 0.0
        return False


class LookAgain(Primitive):
    """The skill looks again and plans again from that look (:meth:`ArmSkill.look_again`): after
    a move that cleared the head camera's view."""

    kind = "look"
    checks_contact = False

    def __init__(self, label: str = "", *, mark: str | None = None, **options) -> None:
        super().__init__(label, **options)
        self.mark = mark  # a flag the skill's next script reads (set on the skill, True)

    def advance(self, skill: ArmSkill) -> Progress:
        if self.mark:
            setattr(skill, self.mark, True)
        skill.look_again()
        return False


class Pause(Primitive):
    """Point the head at ``look_at`` (if given) once the arm has settled, then wait ``ticks``."""

    kind = "pause"

    def __init__(self, ticks: int, label: str = "", *, look_at=None, **options) -> None:
        super().__init__(label, **options)
        self.ticks = ticks
        self.look_at = look_at
        self._pointed = False

    def advance(self, skill: ArmSkill) -> Progress:
        if not self._pointed:
            if not skill.robot.ctl.arm_settled():
                return False
            if self.look_at is not None:
                skill.robot.look_at(self.look_at)
            self._pointed = True
        self.ticks -= 1
        return self.ticks < 0
