"""Arm skills as sequences of motion primitives, run one control step at a time.

An :class:`ArmSkill` first drives back onto its place if a failed skill left the base off it,
points the head where it works (:meth:`ArmSkill.look_target`), looks, and builds its sequence of
primitives (:mod:`sim.skills.primitives`) from what it saw (:meth:`ArmSkill.script`); then it
runs them in turn. The arm's tracking error (targets vs joint readings) far above normal means
the arm is blocked: the skill stops and fails with the primitive it was in.

Where to stand (:mod:`sim.skills.stance`): before it moves, the skill checks that the arm can
make the whole script from where the base stands (:func:`~sim.skills.reach.reach_check`). When it
cannot, or when this action already failed from here, it picks another stance round the place
from which it can, drives there, looks again and plans again; a failure names the move that
cannot be made and how many stances were tried.

Before running, each free-space :class:`~sim.skills.primitives.Reach` becomes a joint move to a
configuration from which the lines and arcs that follow stay feasible (:func:`plan_starts`).
"""

from __future__ import annotations

import math
import os
from collections import Counter

import numpy as np

from kejia_bt.navigation.skill import NavigateSkill
from kejia_bt.skills.base import SkillStatus
from sim.env.agent import Q_ARM, TUCK_ARM
from sim.perception import Template
from sim.scene import collision_scene
from sim.skills.base import SimSkill
from sim.skills.manipulate import Manipulate
from sim.skills.poses import CLOSED, OPEN, aside_pose, carry_pose
from sim.skills.primitives import Drive, Joints, Line, Primitive, Reach
from sim.skills.reach import Unreachable, chained_poses, clear_chain_starts, reach_check
from sim.skills.stance import Base, StanceDrive, choose_stance, free_ground, reasons_in_words


class ArmSkill(SimSkill):
    """Base of the arm skills: subclasses give :meth:`script` (and :meth:`look_target`,
    :meth:`finish`, :meth:`released`)."""

    timeout = 60.0
    blocked_error = 0.25  # rad of tracking error on a joint that stands (nearly) still: the arm is blocked
    torso = 0.3
    rrt_margin = 0.005  # m kept from the scene on RRT moves (the PhysX checker)
    model_margin = 0.01  # m kept from the scene on RRT moves over the robot's own collision model
    #: what RRT moves check against: "model", the robot's own collision model of what it perceived
    #: (sim.robot.collision_model), or "physx", the simulator's live scene (its ground truth)
    motion_checking = os.environ.get("KEJIA_ARM_CHECKER", "model")
    rrt_budget = 0.05  # s of planning per tick
    rrt_timeout = 10.0  # s of planning before an RRT move gives up (over the collision model 0.01-1 s)
    look_ticks = 8  # ticks for the head to turn before the look
    redock = True  # drive back onto the place first if the base is off it
    max_stance_moves = 2  # drives to another stance within one attempt
    #: hold the base where the moves started (the wheels' velocity control alone gives way: a hand
    #: that met the oven pushed the base 17 cm back during put_in's line, and the world-fixed
    #: target left reach); the doors' skills turn it off (pushing a door, the base may give)
    brake = True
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
        self.base: Base | None = None  # the stance a script is being planned for (None: where the base is)
        self.stance_drive: StanceDrive | None = None
        self.stance_moves = 0
        self.stance_note = ""  # how the stance was chosen (for the feedback and a failure's words)
        self.hold: Base | None = None  # where the base is held while the moves run (see brake)
        self.end_to_end_log: list[dict] = []  # a record per end-to-end stage run (sim.end_to_end.servo)
        self.guard_fired: list[str] = []  # why the end-to-end layer's confidence guard fired, each time
        self.hand_backs = 0
        self.head_waited = 0  # ticks the look has waited for the torso and the head (see _head_still)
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

    # ---- where to stand -------------------------------------------------------------------------
    def stance_base(self) -> Base:
        """The base pose the script is planned for: a candidate stance while one is tested,
        else where the base stands."""
        return self.base if self.base is not None else self.robot.base_pose()

    def stance_q(self) -> np.ndarray:
        """The full joint vector (commanded arm and torso) with the base at :meth:`stance_base`."""
        q = self.robot.qpos()
        q[Q_ARM] = self.robot.ctl.arm
        q[3] = self.robot.ctl.torso
        q[:3] = self.stance_base()
        return q

    def _free_at(self, base: Base):
        """Whether an arm configuration is clear of the scene model with the base at ``base``
        (for the goals of the reaches that go round the scene)."""
        if self.motion_checking != "model":
            return None
        checker = self.motion_checker(base=base)
        return checker.is_free

    #: m the arm may overlap the scene model on a line that must keep clear, when no branch keeps
    #: clear of it by the model's margin (the held cup's sphere, round a cylinder, overlaps the
    #: oven's opening on put_in's line where the cup itself does not)
    deep_overlap = 0.03

    def _deep_free_at(self, base: Base):
        """Whether an arm configuration stays out of the scene model by more than
        :attr:`deep_overlap`, with the base at ``base`` (the model made on first use)."""
        if self.motion_checking != "model":
            return None
        made = []

        def deep(q_arm) -> bool:
            if not made:
                made.append(self.motion_checker(margin=-self.deep_overlap, base=base))
            return made[0].is_free(q_arm)
        return deep

    def stance_target(self):
        """The point the work is at (a stance may turn towards it); None: the place's own heading."""
        target = self.look_target()
        return None if target is None else np.asarray(target, float)[:2]

    def stance_reach(self) -> tuple[float, float] | None:
        """How far (m) from the base's centre :meth:`stance_target` is best worked on, or None:
        stances outside it are tried later (:func:`~sim.skills.stance.candidate_stances`)."""
        return None

    def stance_sides(self) -> list:
        """The furniture's other sides a stance may be sought at too (see
        :func:`~sim.skills.stance.furniture_sides`), besides round the place: none by default
        (the place is where the skill's work is done from: the oven's front)."""
        return []

    def script_for(self, base: Base):
        """:meth:`script` planned as if the base stood at ``base``."""
        self.base = base
        try:
            return self.script()
        finally:
            self.base = None

    def fail(self, why: str) -> SkillStatus:
        self.attempts.record(self.action, self.robot.base_pose(), why)
        return super().fail(why)

    def _stance_or_fail(self, plan: list[Primitive] | Unreachable) -> list[Primitive] | str | None:
        """The script to run from here; None when the base drives to a better stance first;
        a string when no stance will do."""
        here = self.robot.base_pose()
        why = str(plan) if isinstance(plan, Unreachable) else reach_check(self.robot, plan, here, free=self._free_at(here),
                                                                           deep=self._deep_free_at(here))
        before = self.attempts.failed_from(self.action, here)
        if why is None and before is None:
            return plan
        if self.stance_moves >= self.max_stance_moves:
            return plan if why is None else f"{why} (after {self.stance_moves} moves to other stances)"
        assert not isinstance(plan, str) or why is not None
        place = self.navigation_place()
        reasons: Counter = Counter()
        stance, tested = choose_stance(self.script_for, self.robot, self.kitchen.places[place],
                                       free_ground(self.navigation.navigator, self.kitchen.places[place]),
                                       target_xy=self.stance_target(), reach=self.stance_reach(),
                                       avoid=[here, *self.attempts.tried(self.action)],
                                       free_at=self._free_at, deep_at=self._deep_free_at, sides=self.stance_sides(),
                                       reasons=reasons)
        if stance is None:
            if why is None and not isinstance(plan, str):  # failed from here before, and no other stance works:
                return plan  # try again from here, re-sensed
            others = f" (from those: {reasons_in_words(reasons)})" if reasons else ""
            return f"{why}, from here or any of {tested} other stances round the {place}{others}"
        self.stance_moves += 1
        dx, dy = stance[0] - here[0], stance[1] - here[1]
        self.stance_note = (f"{why or 'failed from here before'}: to a stance "
                            f"{np.hypot(dx, dy) * 100:.0f} cm away ({tested} tested)")
        self.stance_drive = StanceDrive(self.navigation, stance, f"a stance at the {place}")
        self.stance_drive_started = self.robot.time
        self.phase = "to a stance"
        return None

    def motion_checker(self, margin: float | None = None, base: Base | None = None):
        """The collision checker of this skill's RRT moves (see :attr:`motion_checking`), the
        scene kept ``margin`` away (default: :attr:`model_margin`; Algorithm 2 inflates it by
        the perception error), for the base at ``base`` (default: where it stands)."""
        robot = self.robot
        if self.motion_checking != "model":
            return robot.collision_checker(margin=self.rrt_margin if margin is None else margin)
        held = robot.holding()
        scene = collision_scene(self.kitchen, self.belief.oven, self.belief.positions,
                                robot.base_pose() if base is None else base, skip=self.unmodelled())
        radius = None
        if held:
            t = self.template(held)
            radius = float(np.hypot(t.length / 2, t.height / 2)) if t else 0.06
        return robot.collision_model(scene, margin=self.model_margin if margin is None else margin, held_radius=radius)

    def template(self, obj: str):
        """The model of ``obj`` the robot perceives it by (the kitchen's own: a spare cup's too)."""
        return Template.of(obj, getattr(self.belief, "templates", None))

    def height(self, obj: str, default: float = 0.09) -> float:
        """``obj``'s height by its model (:meth:`template`), or ``default`` without one."""
        t = self.template(obj)
        return t.height if t is not None else default

    def unmodelled(self) -> list[str]:
        """The objects the arm's collision model leaves out: the one held (it moves with the
        hand: a sphere round it instead) and any the skill's hand closes round."""
        held = self.robot.holding()
        return [held] if held else []

    #: rad the head's joints, and m the torso, may lie from their targets for a look; and the
    #: most ticks waited for them after :attr:`look_ticks`. The head was pointed as the skill
    #: began, the torso then rose 10 cm (to :attr:`torso`), and in kitchen 61 (the oven 1 m
    #: ahead) the look aimed 10 cm high found no oven: open(oven) and press(button) gave up
    head_tolerance = 0.003
    torso_tolerance = 0.005
    head_wait_most = 40

    def _head_still(self) -> bool:
        """Whether the torso and the head have reached where they are being taken (or the
        skill has waited :attr:`head_wait_most` ticks for them)."""
        robot = self.robot
        error = getattr(robot, "head_error", None)
        if error is None:
            return True
        self.head_waited += 1
        if self.head_waited > self.head_wait_most:
            return True
        return error() <= self.head_tolerance and robot.torso_error() <= self.torso_tolerance

    def _point_head(self) -> None:
        target = self.look_target()
        if target is not None:
            self.robot.look_at(target)

    # ---- hooks ----------------------------------------------------------------------------------
    def look_target(self):
        """Where to point the head before the look (None: leave it)."""
        return None

    def script(self) -> list[Primitive] | str:
        """The primitives from what the look saw for the base at :meth:`stance_base`, or why
        there are none (an :class:`~sim.skills.reach.Unreachable` when it is the stance: the
        runner then looks for another)."""
        raise NotImplementedError

    def finish(self) -> SkillStatus:
        return SkillStatus.SUCCESS

    def closed(self) -> None:
        """The fingers closed and settled (a grasp's hook: what they hold is in the hand from now
        on, for the belief and the checks while the skill goes on lifting and carrying it)."""

    def released(self) -> None:
        """The hand let go of what it held (the robot knows where it put it: see :meth:`put`)."""

    def end_to_end(self, target) -> bool:
        """Algorithm 2 handed over near ``target`` (:mod:`sim.skills.manipulate`): the
        end-to-end layer closes the last centimetres; True when it took over. It does when the
        script has an end-to-end stage (:class:`~sim.end_to_end.servo.Servo`) after the current
        step: the moves between are skipped and the stage runs next. Otherwise (a script
        without one) the reach runs the rest of its planned path, felt for contact, and the
        skill's closing moves go on from the configuration they were planned from."""
        later = [j for j in range(self.i + 1, len(self.steps)) if self.steps[j].kind == "end_to_end"]
        if not later:
            return False
        self.i = later[0] - 1  # (the runner's _next() after the reach steps onto the stage)
        return True

    def hand_aside(self, base: Base, point, label: str = "the hand out of the view") -> Reach:
        """The hand to the side of the robot away from ``point`` (x, y: what the head camera must
        see) with the base at ``base``: out of the picture's way there (an optional move round the
        scene, for a look that follows)."""
        x, y, yaw = base
        bearing = math.atan2(point[1] - y, point[0] - x) - yaw
        side = -1.0 if math.sin(bearing) > 0 else 1.0  # (the point to the left: the hand to the right)
        return Reach(aside_pose((x, y, yaw), side), label, avoid=True, optional=True)

    def look_again(self) -> None:
        """Look again (the head pointed at :meth:`look_target`) and make the script again from
        that look: the steps planned so far are dropped."""
        self.steps, self.i, self.phase = [], 0, "look"
        self._point_head()
        self.wait = self.look_ticks

    max_hand_backs = 2  # times the end-to-end layer may hand back to planning in one attempt

    def hand_back(self, why: str):
        """The end-to-end layer's confidence guard fired (:mod:`sim.end_to_end.guard`): look
        again (a fresh percept) and plan again (RRT), at most :attr:`max_hand_backs` times; then
        fail with ``why``. Returns what the primitive returns (False: running; a string: fail)."""
        self.hand_backs = getattr(self, "hand_backs", 0) + 1
        if self.hand_backs > self.max_hand_backs:
            return f"{why} (handed back to planning {self.max_hand_backs} times already)"
        self.feedback = f"{self.action}: {why}; planning again from a fresh look"
        self.look_again()
        return False

    def sees_with_gripper(self, point) -> bool:
        """Whether the gripper camera sees ``point`` (in its picture, nothing nearer in front)."""
        frame = self.robot.hand_frame()
        u, v, depth = frame.project(point)
        h, w = frame.depth.shape
        if depth <= 0 or not (0 <= u < w and 0 <= v < h):
            return False
        measured = float(frame.depth[int(v), int(u)])
        return measured <= 0 or measured > depth - 0.03

    def abort(self) -> None:
        """Leave the arm safe: hold still where it is (a scripted retreat could hit things)."""
        ctl = self.robot.ctl
        ctl.arm_goal = ctl.arm.copy()
        ctl.base_v = ctl.base_w = 0.0

    def on_stop(self) -> None:
        if self.realign is not None:
            self.realign.stop()
        if self.stance_drive is not None:
            self.stance_drive.stop()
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
        if self.stance_drive is not None:
            state = self.stance_drive.step()
            self.feedback = f"{self.action}: {self.stance_note}; {self.stance_drive.feedback}"
            if state == "running":
                return SkillStatus.RUNNING
            self.stance_drive = None
            self.started += self.robot.time - self.stance_drive_started  # the drive is not the skill's own time
            if state != "arrived":
                return self.fail(f"{self.action}: {state}")
            self.phase = "look"
            self._point_head()
            self.wait = self.look_ticks
        if self.wait > 0:
            self.wait -= 1
            return SkillStatus.RUNNING
        if self.phase == "look":
            self._point_head()  # (again, from where the head now is: the torso may have risen since)
            if not self._head_still():
                return SkillStatus.RUNNING
        if self.phase == "look":
            self.head_waited = 0
            self.belief.look()
            plan = self.script()
            if isinstance(plan, str) and not isinstance(plan, Unreachable):
                self.abort()
                return self.fail(f"{self.action}: {plan}")
            plan = self._stance_or_fail(plan)
            if plan is None:
                return SkillStatus.RUNNING
            if isinstance(plan, str):
                self.abort()
                return self.fail(f"{self.action}: {plan}")
            self.steps = plan_starts(self, plan)
            self.phase = self.steps[0].label if self.steps else "done"
            self.hold = robot.base_pose()
            return SkillStatus.RUNNING
        if self.i >= len(self.steps):
            robot.ctl.base_v = robot.ctl.base_w = 0.0
            return self.finish()
        step = self.steps[self.i]
        self.phase = step.label or step.kind
        if isinstance(step, Drive):
            self.hold = None  # (where it drives to is held after it)
        elif self.brake:
            self._hold_base()
        # (felt on the last control step's physics steps, the arm held there: robot.contact)
        if step.checks_contact and robot.contact_felt():
            if step.plan_again(self):  # (once: the next attempt differs, from where the arm stands)
                self.feedback = f"{self.action}: {step.label or step.kind}: blocked on the way, planning again"
                return SkillStatus.RUNNING
            if not step.optional:
                self.abort()
                return self.fail(f"{self.action}: the arm is blocked ({step.label or step.kind})")
            robot.ctl.arm_at(robot.qpos()[Q_ARM])  # an optional step met resistance: stop it there
            self._next()
            return SkillStatus.RUNNING
        self.feedback = f"{self.action}: {step.label or step.kind} ({self.i + 1}/{len(self.steps)})"
        self.progress = self.i / max(1, len(self.steps))
        done = step.advance(self)
        if step.checks_contact:  # (for the next control step, at the speed the step commands)
            robot.contact.arm(self.blocked_error, robot.ctl.arm_speed)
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
            if step.gripper is not None and step.gripper <= CLOSED:
                self.closed()  # the fingers have settled on what they hold
            self.wait = 0 if step.gripper is not None else step.settle
            self._next()
        return SkillStatus.RUNNING

    def _next(self) -> None:
        done = self.steps[self.i] if self.i < len(self.steps) else None
        self.i += 1
        self.gripped = False
        if self.hold is None:
            self.hold = self.robot.base_pose()
        if isinstance(done, Drive):  # the reaches after a drive: planned from where the base now stands
            self.steps[self.i:] = plan_starts(self, self.steps[self.i:])

    def _hold_base(self) -> None:
        """Drive back to where the moves started: along the heading and in yaw (a differential
        base cannot correct sideways)."""
        if self.hold is None:
            return
        x, y, yaw = self.robot.base_pose()
        hx, hy, hyaw = self.hold
        ahead = (hx - x) * np.cos(yaw) + (hy - y) * np.sin(yaw)
        turn = float(np.remainder(hyaw - yaw + np.pi, 2 * np.pi) - np.pi)
        ctl = self.robot.ctl
        ctl.base_v = float(np.clip(3.0 * ahead, -0.15, 0.15)) if abs(ahead) > 0.003 else 0.0
        ctl.base_w = float(np.clip(3.0 * turn, -0.3, 0.3)) if abs(turn) > 0.005 else 0.0


def plan_starts(skill: ArmSkill, steps: list[Primitive]) -> list[Primitive]:
    """Turn each chained :class:`Reach` into a joint move to a configuration from which the
    lines and arcs that follow it stay feasible (:func:`chain_starts`; an optional line ends
    the chain: it may stop where IK does). A reach that goes round the scene (``avoid``) becomes
    Algorithm 2's :class:`~sim.skills.manipulate.Manipulate` to those configurations. Up to the
    first move of the base: the reaches after it are planned when it has ended (:meth:`ArmSkill._next`),
    from where the base then stands."""
    out = list(steps)
    robot = skill.robot
    for i, step in enumerate(steps):
        if isinstance(step, Drive):
            break
        if not isinstance(step, Reach):
            continue
        later, clear = chained_poses(steps[i + 1:], step.pose, flags=True) if step.chain else ([], [])
        poses = [step.pose] + later
        if len(poses) == 1 and not step.avoid:
            continue
        # no random seeds: sane arms; an RRT move gets several goals (any will do: RRT is far
        # more reliable with several, shared/FACTS.md); lines that must keep clear of the scene
        # pick the arm's branch that does
        if len(poses) > 1:
            base = robot.base_pose()
            free = skill._free_at(base) if any(clear) else None
            search = {"tries": 1 + len(robot.kinematics.SEEDS), "most": 4 if step.avoid else 1, "clear": [False] + clear,
                      "restarts": 3}
            starts, touching = clear_chain_starts(robot, poses, free=free, **search)
            deep = skill._deep_free_at(base) if touching else None
            if touching and deep is not None:  # none keeps clear by the margin: one that does not run into it
                starts = clear_chain_starts(robot, poses, free=deep, **search)[0]
            starts = starts or touching
        else:
            q = robot.ik(step.pose, q_init=robot.commanded_qpos(), thorough=True)
            starts = [q] if q is not None else []
        if not starts:
            continue  # (the reach itself then says it has no IK solution)
        goals = [s[Q_ARM] for s in starts]
        options = {"gripper": step.gripper, "settle": step.settle, "optional": step.optional}
        if step.avoid:
            out[i] = Manipulate(goals, step.pose.p, step.label, **options)
        else:
            out[i] = Joints(goals[0], step.label, **options)
    return out


def home(base: tuple[float, float, float]) -> list[Primitive]:
    """Back to the tuck pose by way of the carry pose for the base at ``base`` (straight joint
    motion from an arm reaching into the oven would sweep through the door or the counter)."""
    return [Line(carry_pose(base), "retract", speed=0.15, optional=True),
            Joints(TUCK_ARM, "tuck", avoid=True)]
