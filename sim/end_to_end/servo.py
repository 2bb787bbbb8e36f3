"""Algorithm 3 of the paper as a motion primitive: the end-to-end control loop.

:class:`Servo` runs one move per control step::

    a_{t-1} = go
    loop: I_t = the gripper camera's RGB-D picture; a_t = argmax g(I_t, a_{t-1});
          move the hand one step along a_t (in the target's approach frame); a_{t-1} = a_t;
          contact (the arm's joint effort beyond its expected value, the hand held back along
          the approach): stop
    target reached (the last move was go): press / close / open the gripper; else fail

The joint "effort" is the tracking error of the arm's position drives (targets vs readings),
the simulated counterpart of the paper's motor-current spike; its expected value is learnt on
the way, in free motion *forward* (after three go moves in a row: the sideways moves' tracking
error is larger and would hide a contact): ``contact_factor`` times its running mean, at least
``contact_error``. A spike counts as contact only when the hand is also held back *along the
approach* by ``contact_depth`` more than it lags its command in free forward motion (the drives
lag a moving command by ~1.5 steps here), so a push from the side is not a contact: the loop
carries on and the pictures correct it.

The confidence guard (:mod:`sim.end_to_end.guard`) watches every decision; when it fires the
hand backs off ``backoff`` and the skill hands back to RRT planning with a fresh percept
(:meth:`sim.skills.sequence.ArmSkill.hand_back`). Every run leaves its record in
``skill.end_to_end_log`` (moves, guard firings, contact, rates).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from sim.end_to_end.guard import ConfidenceGuard
from sim.end_to_end.labels import GO, MOVES, ApproachFrame
from sim.env.agent import Q_ARM
from sim.skills.primitives import Primitive, Progress

if TYPE_CHECKING:
    from sim.skills.sequence import ArmSkill

_POLICIES: dict = {}


def policy_for(target: str, path=None):
    """The shipped (or given) weights of ``target`` as a :class:`~sim.end_to_end.network.Policy`, loaded once."""
    from sim.end_to_end.network import Policy, shipped

    key = str(path or shipped(target))
    if key not in _POLICIES:
        _POLICIES[key] = Policy.for_target(target, path)
    return _POLICIES[key]


class Servo(Primitive):
    """Algorithm 3 towards ``target`` (a shipped target's name: its weights) along ``forward``
    (the approach direction, from what the robot perceived), ``up`` the frame's up hint.
    ``finish``: "press" (push ``press_depth`` past the contact for ``hold`` ticks), or None
    (the primitive's ``gripper`` option closes/opens the fingers once done).

    ``start`` (a gripper_link pose): first a joint move there (the hand's orientation for the
    loop is the start's), then the loop. ``after_hand_over``: the stage runs only when an
    earlier step of the skill's script handed over (Algorithm 2's
    :class:`~sim.skills.manipulate.Manipulate` with ``handed_over``: the skill jumped here by
    :meth:`~sim.skills.sequence.ArmSkill.end_to_end`); otherwise it is done at once and moves
    nothing, its ``gripper`` left alone (a grasp's planned approach already closed the hand).

    ``soft``: each step moves by the *expected* move under the network's probabilities (each
    move's step weighted by its probability) instead of the most likely move's whole step: near
    the edge of the labels' tolerance, where "go" and a sideways move are about as likely, the
    hand keeps closing the last millimetres while it goes forward (the grasps; the press keeps
    the paper's argmax).

    ``reach_depth`` (mm; a grasp's target): the target pose counts as reached, and the loop
    stops without a contact (a cup slides away from the palm rather than hold it back), when the
    gripper camera's median depth over the picture's central ``REACH_PATCH`` is at most this
    after a go move (Algorithm 3, line 13: then the gripper closes)."""

    kind = "end_to_end"

    def __init__(self, target: str, forward, label: str = "", *, up=(0.0, 0.0, 1.0), policy=None, step: float = 0.002,
                 contact_error: float = 0.008, contact_factor: float = 1.5, contact_depth: float = 0.0015,
                 lag_prior: float | None = None, max_steps: int = 160, max_travel: float = 0.08, finish: str | None = None, press_depth: float = 0.006,
                 hold: int = 6, backoff: float = 0.03, guard: ConfidenceGuard | None = None, start=None,
                 after_hand_over: bool = False, start_speed: float = 0.4, reach_depth: float | None = None,
                 soft: bool = False, **options) -> None:
        super().__init__(label or "end-to-end", **options)
        self.target = target
        self.frame = ApproachFrame.of(forward, up)
        self.policy = policy
        self.step, self.contact_error, self.contact_factor, self.contact_depth = step, contact_error, contact_factor, contact_depth
        self.lag_prior = 1.75 * step if lag_prior is None else lag_prior
        self.max_steps, self.max_travel, self.finish = max_steps, max_travel, finish
        self.press_depth, self.hold, self.backoff = press_depth, hold, backoff
        self.guard = guard or ConfidenceGuard(step=step)
        self.start, self.after_hand_over, self.start_speed = start, after_hand_over, start_speed
        self._to_start = False  # the joint move to ``start`` is under way
        self.skipped = False  # (after_hand_over and no hand-over: nothing done)
        self.reach_depth = reach_depth
        self.soft = soft
        self.reached = False  # stopped by ``reach_depth``
        self.depths: list[float] = []  # the central patch's median depth of each picture (mm)
        self.prev = GO
        self.moves: list[int] = []
        self.margins: list[float] = []
        self.contact: bool | None = None
        self.fired: str | None = None
        self._goal: np.ndarray | None = None  # the working point's commanded position (gripper_link origin)
        self._R: np.ndarray | None = None  # the hand's orientation, held
        self._free_effort: list[float] = []  # tracking error in free forward motion
        self._free_lag: list[float] = []  # how far the hand lags its command along the approach then (m)
        self._blocked = 0
        self._hold = 0
        self._backing = False
        self._travel = 0.0
        self._wall: list[float] = []
        self._infer: list[float] = []
        self._render: list[float] = []
        self._last_wall: float | None = None

    # ---- helpers ------------------------------------------------------------------------------------
    def _pose(self, p):
        import sapien

        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self._R, p
        return sapien.Pose(T)

    def _command(self, skill: ArmSkill, p, speed: float | None = None) -> bool:
        robot = skill.robot
        q_init = robot.commanded_qpos()
        q = robot.ik(self._pose(p), q_init=q_init, max_jump=0.3)
        if q is None:
            q = robot.ik(self._pose(p), q_init=q_init)
        if q is None:
            return False
        if speed is None:
            robot.ctl.arm = q[Q_ARM]
            robot.ctl.arm_goal = q[Q_ARM]
        else:
            robot.ctl.arm_to(q[Q_ARM], speed=speed)
        return True

    def _held_back(self, skill: ArmSkill) -> float:
        """How far the hand is held back along the approach (m): commanded minus read, forward."""
        robot = skill.robot
        d = np.asarray(robot.fk(robot.commanded_qpos()).p, float) - np.asarray(robot.fk(robot.qpos()).p, float)
        along = float(d @ self.frame.forward)
        return along if along >= 0.7 * float(np.linalg.norm(d)) else 0.0

    #: rows and columns (64x64 picture) whose median depth ``reach_depth`` looks at
    REACH_PATCH = (24, 40, 24, 40)
    #: free-motion samples a baseline needs; the newest ``RECENT`` are left out of it (a contact's
    #: first steps must not raise the bar they are measured against)
    BASELINE, RECENT = 3, 3

    def _baseline(self, values: list[float], n: int) -> list[float]:
        older = values[:-self.RECENT][-n:]
        return older if len(older) >= self.BASELINE else []

    def expected_effort(self) -> float:
        free = self._baseline(self._free_effort, 20)
        if not free:
            return self.contact_error
        return max(self.contact_error, self.contact_factor * float(np.mean(free)))

    def expected_lag(self) -> float:
        """How far the hand lags its command along the approach in free forward motion (m): the
        most of the older free steps, at least ``lag_prior`` (the drives here: ~1.5 steps behind
        a moving command). Not their median: after a sideways move, and with gear backlash, the
        first go steps lag little, and a baseline of those made the steady lag look like a contact."""
        free = self._baseline(self._free_lag, 10)
        return max(self.lag_prior, float(np.max(free))) if free else self.lag_prior

    def record(self) -> dict:
        wall = np.diff(self._wall) if len(self._wall) > 1 else np.array([])
        return {"target": self.target, "moves": len(self.moves), "counts": {m: self.moves.count(i) for i, m in enumerate(MOVES)},
                "contact": self.contact, "reached": self.reached, "guard": self.fired, "last_move": MOVES[self.prev],
                "min_margin": round(min(self.margins), 3) if self.margins else None,
                "loop_hz_wall": round(1.0 / float(np.median(wall)), 1) if len(wall) else None,
                "infer_ms": round(1e3 * float(np.median(self._infer)), 3) if self._infer else None,
                "render_ms": round(1e3 * float(np.median(self._render)), 2) if self._render else None}

    @staticmethod
    def handed_over(skill: ArmSkill) -> bool:
        """Whether a step of ``skill``'s script before the current one handed over to this layer."""
        steps = getattr(skill, "steps", [])
        return any(getattr(s, "handed_over", False) for s in steps[:getattr(skill, "i", 0)])

    # ---- the loop -------------------------------------------------------------------------------------
    def advance(self, skill: ArmSkill) -> Progress:
        robot = skill.robot
        now = time.perf_counter()
        if self._goal is None and self.after_hand_over and not self._to_start and not self.handed_over(skill):
            self.skipped = True
            self.gripper = None  # (the runner: done, no gripper action)
            return True
        if self._goal is None and self.start is not None:
            if not self._to_start:
                self._R = self.start.to_transformation_matrix()[:3, :3]
                if not self._command(skill, np.asarray(self.start.p, float), speed=self.start_speed):
                    return f"end-to-end {self.target}: no IK solution for the start of the loop"
                self._to_start = True
                skill.feedback = f"{skill.action}: end-to-end: to the start of the loop"
                return False
            if not robot.ctl.arm_settled():
                return False
        if self._goal is None:
            if self.policy is None:
                self.policy = policy_for(self.target)
            pose = robot.fk(robot.commanded_qpos())
            self._goal = np.asarray(pose.p, float)
            if self._R is None:
                self._R = pose.to_transformation_matrix()[:3, :3]
            skill.end_to_end_log.append(self.record())
        if self._backing:  # the guard fired: back off, then hand back to planning
            if robot.ctl.arm_settled():
                skill.end_to_end_log[-1] = self.record()
                return skill.hand_back(f"end-to-end {self.target}: {self.fired}")
            return False
        if self.contact is not None:  # pressing: hold past the contact, then done
            if self._hold > 0:
                self._hold -= 1
                return False
            skill.end_to_end_log[-1] = self.record()
            if self.prev != GO:
                return (f"end-to-end {self.target}: contact before the target was reached "
                        f"(the last move was {MOVES[self.prev]}, after {len(self.moves)} moves)")
            return True
        effort = robot.arm_effort_error()
        held = self._held_back(skill)
        blocked = (len(self.moves) >= 3 and effort > self.expected_effort()
                   and held > self.expected_lag() + self.contact_depth)
        self._blocked = self._blocked + 1 if blocked else 0
        if self._blocked >= 2:  # two control steps in a row (one is a jolt: the first moves, a shove)
            # Algorithm 3, line 8: collision detected: stop (then press / close / open)
            self.contact = True
            skill.feedback = f"{skill.action}: end-to-end: contact after {len(self.moves)} moves"
            if self.finish == "press":  # push on past the contact for a moment
                self._command(skill, robot.fk(robot.qpos()).p + self.frame.forward * self.press_depth)
            else:
                robot.ctl.arm = robot.qpos()[Q_ARM]
                robot.ctl.arm_goal = robot.ctl.arm.copy()
            self._hold = self.hold
            skill.end_to_end_log[-1] = self.record()
            return False
        if len(self.moves) >= 3 and self.moves[-3:] == [GO, GO, GO] and not blocked:  # free forward motion
            self._free_effort.append(effort)
            self._free_lag.append(held)
        if len(self.moves) >= self.max_steps or self._travel > self.max_travel:
            why = (f"no contact after {len(self.moves)} moves" if len(self.moves) >= self.max_steps
                   else f"no contact after {self._travel * 100:.0f} cm forward")
            return self._fire(skill, why)
        t = time.perf_counter()
        rgb, depth = robot.hand_rgbd(self.policy.meta.get("image_size", 64), self.policy.meta.get("fov"))
        t1 = time.perf_counter()
        move, margin, probs = self.policy.decide(rgb, depth, self.prev)
        self._infer.append(time.perf_counter() - t1)
        self._render.append(t1 - t)
        self.moves.append(move)
        self.margins.append(margin)
        if self.reach_depth is not None:
            r0, r1, c0, c1 = self.REACH_PATCH
            patch = np.asarray(depth, float)[r0:r1, c0:c1]
            patch = patch[patch > 0]
            self.depths.append(float(np.median(patch)) if patch.size else float("inf"))
            if self.prev == GO and len(self.moves) >= 3 and self.depths[-1] <= self.reach_depth:
                # Algorithm 3, line 13: the target pose is reached (the picture says so): stop here
                self.moves.pop()
                self.margins.pop()
                self.reached, self.contact, self._hold = True, False, 0
                robot.ctl.arm = robot.qpos()[Q_ARM]
                robot.ctl.arm_goal = robot.ctl.arm.copy()
                skill.feedback = f"{skill.action}: end-to-end: the {self.target} reached after {len(self.moves)} moves"
                skill.end_to_end_log[-1] = self.record()
                return False
        why = self.guard.update(move, margin)
        if why is not None:
            return self._fire(skill, why)
        if self.soft:  # the expected move under the network's probabilities (each move's step weighted)
            p = np.asarray(probs, float)
            self._goal = self._goal + sum(p[k] * self.frame.step(k, self.step) for k in range(len(MOVES)))
            self._travel += self.step * float(p[GO])
        else:
            self._goal = self._goal + self.frame.step(move, self.step)
            if move == GO:
                self._travel += self.step
        if not self._command(skill, self._goal):
            return f"end-to-end {self.target}: no IK solution for the next move ({MOVES[move]})"
        self.prev = move  # (Algorithm 3, line 7: the move made is the next step's a_{t-1})
        self._wall.append(now)
        skill.feedback = f"{skill.action}: end-to-end: {MOVES[move]} (margin {margin:.2f}, {len(self.moves)} moves)"
        if len(self.moves) % 10 == 0:
            skill.end_to_end_log[-1] = self.record()
        return False

    def _fire(self, skill: ArmSkill, why: str) -> Progress:
        """The guard fired: back off along the approach, then hand back (see :meth:`advance`)."""
        self.fired = why
        skill.guard_fired.append(why)
        skill.end_to_end_log[-1] = self.record()
        robot = skill.robot
        back = np.asarray(robot.fk(robot.qpos()).p, float) - self.frame.forward * self.backoff
        self._backing = True
        if not self._command(skill, back, speed=0.4):
            return skill.hand_back(f"end-to-end {self.target}: {why}")
        return False


class Alone:
    """What a :class:`Servo` needs of its skill when the loop runs by itself (the grasp trials
    of Table 1 and Figs. 4-5, tests): the robot, a feedback line, the logs; a hand-back is
    recorded and ends the loop with its reason (there is no planner to hand back to)."""

    def __init__(self, robot, action: str = "end-to-end") -> None:
        self.robot, self.action, self.feedback = robot, action, ""
        self.end_to_end_log: list[dict] = []
        self.guard_fired: list[str] = []
        self.handed_back: list[str] = []

    def hand_back(self, why: str) -> str:
        self.handed_back.append(why)
        return why


def run_alone(world, servo: Servo, ticks: int = 300) -> tuple[Progress, Alone]:
    """Algorithm 3's loop by itself, one control step of ``world`` per tick, to its end or
    ``ticks``: (its result: True, a failure's reason, or False when still running; the stand-in skill)."""
    stage = Alone(world.robot)
    result: Progress = False
    for _ in range(ticks):
        result = servo.advance(stage)
        if result is not False:
            break
        world.step()
    return result, stage
