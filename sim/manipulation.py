"""Scripted manipulation skills of SapienWorld: grasp, place, open, close, put_in, take_out.

Each skill looks at where it works, perceives, and builds a short script of gripper waypoints
from what it saw (object positions, the oven's pose and the oven's model); :class:`ArmScript`
runs the script one control step at a time:

* ``move``: IK for the waypoint, then joint-space motion at a joint-speed limit (free space);
* ``line``: a straight Cartesian line at a set speed, IK every tick (approach, retreat, lift);
* ``arc``: a path given as a function of s in [0, 1] (the door's handle around its hinge).

A gripper command and a few settling ticks may follow a waypoint. The arm's tracking error
(targets vs joint readings) far above normal means the arm is blocked: the skill stops and
fails (Algorithm 2's re-perception and the end-to-end layer are the next steps).
This is open-loop execution of one perception, not yet the paper's error-tolerant manipulation.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sapien

from kejia_bt.skills.base import Skill, SkillStatus
from sim.agent import Q_ARM, TUCK_ARM
from sim.kinematics import look_pose

OPEN, CLOSED = 0.05, -0.01  # finger targets: wide open, squeezing


@dataclass
class Waypoint:
    kind: str  # "move" | "line" | "arc" | "joints" | "gripper"
    pose: sapien.Pose | None = None
    path: Callable[[float], sapien.Pose] | None = None
    joints: np.ndarray | None = None
    gripper: float | None = None
    speed: float = 0.08  # m/s (line, arc length / duration) or rad/s (move, joints)
    duration: float = 0.0  # s, for arcs
    settle: int = 0
    label: str = ""
    optional: bool = False  # a failure here (no IK) ends the waypoint instead of the skill
    chain: bool = True  # a move: choose its arm configuration so the lines after it stay feasible
    avoid: bool = False  # a move/joints: go round the scene along a collision-free RRT path (sim.motion)
    alternatives: tuple = ()  # more arm configurations an RRT move may end in (any will do)


def _lerp_pose(a: sapien.Pose, b: sapien.Pose, s: float) -> sapien.Pose:
    qa, qb = np.asarray(a.q, float), np.asarray(b.q, float)
    if np.dot(qa, qb) < 0:
        qb = -qb
    q = (1 - s) * qa + s * qb
    q /= np.linalg.norm(q)
    return sapien.Pose(p=((1 - s) * np.asarray(a.p) + s * np.asarray(b.p)).tolist(), q=q.tolist())


class ArmScript(Skill):
    """Base of the scripted skills: subclasses give :meth:`look_target` and :meth:`script`."""

    timeout = 60.0
    blocked_error = 0.25  # rad of tracking error: the arm is blocked
    torso = 0.3
    rrt_margin = 0.005  # m kept from the scene on RRT moves
    rrt_budget = 0.05  # s of planning per tick
    rrt_timeout = 45.0  # s of planning before an RRT move gives up (2-60 s measured here under load)
    put_at: np.ndarray | None = None  # where the skill sets its object down (place, put_in)

    def on_start(self) -> None:
        world = self.world
        self.started = world.time
        self.phase = "look"
        self.wait = 8
        # a skill that failed half-way may have left the base off its place (a step back):
        # first drive back onto the nearest place's pose
        from sim.world import Navigate

        place = world.nearest_place()
        gx, gy, gyaw = world.places[place]
        x, y, yaw = world.base_pose()
        self.realign = None
        if math.hypot(gx - x, gy - y) > 0.03 or abs(math.remainder(gyaw - yaw, 2 * math.pi)) > 0.05:
            self.realign = Navigate(world)
            self.realign.start(f"navigate({place})")
        world.ctl.torso = self.torso
        target = self.look_target()
        if target is not None:
            world.look_at(target)
        self.steps: list[Waypoint] = []
        self.i = 0
        self.wp_state: dict = {}
        self.rrt_log: list[tuple[str, float, int]] = []  # (label, planning seconds, path length)

    # hooks
    def look_target(self):
        return None

    def script(self) -> list[Waypoint] | str:
        raise NotImplementedError

    def finish(self) -> SkillStatus:
        return SkillStatus.SUCCESS

    def released(self) -> None:
        """The hand let go of what it held (the robot knows where it put it)."""

    # the engine
    def on_step(self) -> SkillStatus:
        world = self.world
        if world.time - self.started > self.timeout:
            self.abort()
            return self.fail(f"{self.action}: not done after {self.timeout:.0f} s")
        if self.realign is not None:
            status = self.realign.step()
            if status is SkillStatus.RUNNING:
                return SkillStatus.RUNNING
            why, self.realign = self.realign.failure, None
            if status is SkillStatus.FAILURE:
                return self.fail(f"{self.action}: could not get back onto the place ({why})")
            target = self.look_target()
            if target is not None:
                world.look_at(target)
            self.wait = 8
        if self.wait > 0:
            self.wait -= 1
            return SkillStatus.RUNNING
        if self.phase == "look":
            world.look()
            plan = self.script()
            if isinstance(plan, str):
                self.abort()
                return self.fail(f"{self.action}: {plan}")
            self.steps, self.phase = plan_starts(world, plan), "run"
            return SkillStatus.RUNNING
        if self.i >= len(self.steps):
            return self.finish()
        if self.steps[self.i].kind == "base":  # the arm is still; a base move jolts it
            pass
        elif world.arm_effort_error() > self.blocked_error and self.steps[self.i].optional:
            world.ctl.arm = world.qpos()[Q_ARM]  # an optional step met resistance: stop it there
            world.ctl.arm_goal = world.ctl.arm.copy()
            self.i += 1
            self.wp_state = {}
            return SkillStatus.RUNNING
        elif world.arm_effort_error() > self.blocked_error:
            self.abort()
            return self.fail(f"{self.action}: the arm is blocked ({self.steps[self.i].label or self.steps[self.i].kind})")
        wp = self.steps[self.i]
        self.feedback = f"{self.action}: {wp.label or wp.kind} ({self.i + 1}/{len(self.steps)})"
        self.progress = self.i / max(1, len(self.steps))
        done = getattr(self, f"_{wp.kind}")(wp)
        if isinstance(done, str) and wp.optional:
            world.ctl.arm_goal = world.ctl.arm.copy()
            done = True
        if isinstance(done, str):
            self.abort()
            return self.fail(f"{self.action}: {done}")
        if done:
            if wp.gripper is not None and not self.wp_state.get("gripped"):
                world.ctl.finger = wp.gripper
                if wp.gripper >= OPEN and world.held is not None:  # let go: out of the hand now,
                    world.held = None  # even if a later waypoint fails, and where it was put
                    self.released()
                self.wp_state["gripped"] = True
                self.wait = max(wp.settle, 12)
                return SkillStatus.RUNNING
            self.wait = 0 if wp.gripper is not None else wp.settle
            self.i += 1
            self.wp_state = {}
        return SkillStatus.RUNNING

    def _move(self, wp: Waypoint):
        world = self.world
        if wp.avoid:
            if "joints" not in self.wp_state:
                q = world.ik(wp.pose, q_init=self._commanded())
                if q is None:
                    return f"no IK solution for {wp.label or 'a waypoint'}"
                self.wp_state["joints"] = q[Q_ARM]
            return self._avoiding(wp, self.wp_state["joints"])
        if "goal" not in self.wp_state:
            q = world.ik(wp.pose, q_init=self._commanded())
            if q is None:
                return f"no IK solution for {wp.label or 'a waypoint'}"
            world.ctl.arm_to(q[Q_ARM], speed=wp.speed if wp.speed > 0.2 else 0.8)
            self.wp_state["goal"] = True
        return world.ctl.arm_settled() and world.arm_effort_error() < 0.03

    def _joints(self, wp: Waypoint):
        world = self.world
        if wp.avoid:
            return self._avoiding(wp, wp.joints)
        if "goal" not in self.wp_state:
            world.ctl.arm_to(wp.joints, speed=wp.speed if wp.speed > 0.2 else 0.8)
            self.wp_state["goal"] = True
        return world.ctl.arm_settled() and world.arm_effort_error() < 0.05

    def _avoiding(self, wp: Waypoint, goal: np.ndarray):
        """A joint move round the scene: plan an RRT path a slice per tick (the robot holds
        still meanwhile), then follow it. Falls back to the straight move when the planner
        cannot start (the arm already touching something: it must first move off)."""
        from sim.motion import ArmMotionPlanner

        world, st = self.world, self.wp_state
        if "planner" not in st:
            start = world.ctl.arm_goal.copy()
            st["planner"] = ArmMotionPlanner(world.collision_checker(margin=self.rrt_margin), start,
                                             [goal, *wp.alternatives])
        planner: ArmMotionPlanner = st["planner"]
        if planner.failure and "path" not in st:
            if "straight" not in st:
                st["straight"] = True
                world.ctl.arm_to(goal, speed=0.8)
            self.feedback = f"{self.action}: {wp.label} (straight: {planner.failure})"
            return world.ctl.arm_settled() and world.arm_effort_error() < 0.05
        if "path" not in st:
            if not planner.step(self.rrt_budget):
                if planner.planning_s > self.rrt_timeout:
                    return f"no collision-free path {wp.label or ''} in {self.rrt_timeout:.0f} s of planning"
                self.feedback = f"{self.action}: planning a path {wp.label} ({planner.planning_s:.1f} s)"
                return False
            st["path"], st["k"] = planner.path, 0
            self.rrt_log.append((wp.label, planner.planning_s, len(planner.path)))
        path, k = st["path"], st["k"]
        if world.ctl.arm_settled(1e-3):
            if k >= len(path):
                return world.arm_effort_error() < 0.05
            world.ctl.arm_to(path[k], speed=0.8)
            st["k"] = k + 1
        return False

    def _gripper(self, wp: Waypoint):
        return True

    def _base(self, wp: Waypoint):
        """Drive the base straight by ``wp.speed`` * ``wp.duration`` metres (negative: back)."""
        world = self.world
        x, y, yaw = world.base_pose()
        if "origin" not in self.wp_state:
            self.wp_state["origin"] = (x, y)
        ox, oy = self.wp_state["origin"]
        goal = wp.speed * wp.duration
        moved = (x - ox) * math.cos(yaw) + (y - oy) * math.sin(yaw)
        left = goal - moved
        if abs(left) < 0.005:
            world.ctl.base_v = 0.0
            return True
        world.ctl.base_v = float(np.clip(2.0 * left, -0.25, 0.25))
        world.ctl.base_w = 0.0
        return False

    def _follow(self, wp: Waypoint, path: Callable[[float], sapien.Pose], length_s: float):
        world = self.world
        s = self.wp_state.get("s", 0.0)
        if s >= 1.0:
            return world.arm_effort_error() < 0.05 or self.wp_state.setdefault("lag", 0) > 20 or \
                self._lag()
        if not world.ctl.arm_settled(1e-3):
            return False  # catching up with a re-solved configuration
        s = min(1.0, s + world.dt / max(length_s, world.dt))
        q = world.ik(path(s), q_init=self._commanded(), max_jump=0.3)
        if q is not None:
            world.ctl.arm = q[Q_ARM]
            world.ctl.arm_goal = q[Q_ARM]
        else:  # the branch ends (a joint limit): re-solve, move there at the speed limit
            q = world.ik(path(s), q_init=self._commanded())
            if q is None or np.abs(q[Q_ARM] - world.ctl.arm_goal).max() > 1.2:
                return f"no IK solution along {wp.label or 'the path'} at {s:.0%}"
            world.ctl.arm_to(q[Q_ARM], speed=0.6)
        self.wp_state["s"] = s
        return False

    def _lag(self) -> bool:
        self.wp_state["lag"] = self.wp_state.get("lag", 0) + 1
        return False

    def _line(self, wp: Waypoint):
        if "start" not in self.wp_state:
            self.wp_state["start"] = self.world.fk(self._commanded())
        start = self.wp_state["start"]
        dist = float(np.linalg.norm(np.asarray(wp.pose.p) - np.asarray(start.p)))
        return self._follow(wp, lambda s: _lerp_pose(start, wp.pose, s), dist / wp.speed)

    def _arc(self, wp: Waypoint):
        return self._follow(wp, wp.path, wp.duration)

    def _commanded(self) -> np.ndarray:
        q = self.world.qpos()
        q[Q_ARM] = self.world.ctl.arm_goal
        return q

    def abort(self) -> None:
        """Leave the arm safe: hold still where it is (a scripted retreat could hit things)."""
        world = self.world
        world.ctl.arm_goal = world.ctl.arm.copy()

    def on_stop(self) -> None:
        self.abort()


# ---- geometry helpers ----------------------------------------------------------------------------
def _yaw_vec(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw), math.sin(yaw), 0.0])


def oven_to_world(oven, geom, local) -> np.ndarray:
    """A point of the oven's model (its local frame, door closed) in the world, from a percept."""
    c, s = math.cos(oven.yaw), math.sin(oven.yaw)
    base = oven.top - (geom.s.feet + geom.s.height)
    return np.array([oven.position[0] + local[0] * c - local[1] * s, oven.position[1] + local[0] * s + local[1] * c,
                     base + local[2]])


def _oven(world):
    oven = world.oven_percept
    return oven


GRASP_OFFSET = 0.02  # m from gripper_link's origin forward to the middle of the finger pads
SIDE_PITCH = 0.35  # rad: side grasps tilt the hand down so the wrist clears the surface


def pitched(a: np.ndarray, pitch: float) -> np.ndarray:
    """The horizontal direction ``a`` tilted down by ``pitch``."""
    return np.array([a[0] * math.cos(pitch), a[1] * math.cos(pitch), -math.sin(pitch)])
CARRY = (0.70, 0.0, 0.95)  # gripper position in the base frame while carrying (x ahead, z up; torso 0.3)


def carry_pose(world) -> sapien.Pose:
    x, y, yaw = world.base_pose()
    f = _yaw_vec(yaw)
    left = np.array([-f[1], f[0], 0.0])
    p = np.array([x, y, 0.0]) + f * CARRY[0] + left * CARRY[1] + np.array([0, 0, CARRY[2]])
    return look_pose(p, pitched(f, SIDE_PITCH))  # as grasped: the object upright


def chain_start(world, poses: list[sapien.Pose], tries: int = 12, max_jump: float = 0.3):
    """Arm joints for ``poses[0]`` from which IK can follow every later pose in turn without a
    jump (within the joint limits): the start of a path (approach, grasp, pull round the hinge)
    is chosen so the whole path stays feasible. None when no start found does it."""
    found = chain_starts(world, poses, tries, max_jump, most=1)
    return found[0] if found else None


def chain_starts(world, poses: list[sapien.Pose], tries: int = 12, max_jump: float = 0.3, most: int = 4):
    """Up to ``most`` distinct such starts (:func:`chain_start`), the current arm's seed first."""
    kin = world._kinematics()
    q_now = world.qpos()
    q_now[Q_ARM] = world.ctl.arm
    q_now[3] = world.ctl.torso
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


def plan_starts(world, steps: list[Waypoint]) -> list[Waypoint]:
    """Turn each free-space ``move`` into a ``joints`` motion to a configuration from which the
    lines and arcs that follow it stay feasible (:func:`chain_start`)."""
    out = list(steps)
    for i, wp in enumerate(steps):
        if wp.kind != "move" or not wp.chain:
            continue
        poses, last = [wp.pose], wp.pose
        for nxt in steps[i + 1 :]:
            if nxt.kind == "line":
                poses += [_lerp_pose(last, nxt.pose, k / 8) for k in range(1, 9)]
                last = nxt.pose
            elif nxt.kind == "arc":
                poses += [nxt.path(k / 20) for k in range(21)]
                last = nxt.path(1.0)
            else:
                break
        if len(poses) == 1:
            continue
        # no random seeds: sane arms; an RRT move gets several goals (any will do: RRT is far
        # more reliable with several, shared/FACTS.md)
        starts = chain_starts(world, poses, tries=1 + len(world._kinematics().SEEDS), most=4 if wp.avoid else 1)
        if starts:
            out[i] = Waypoint("joints", joints=starts[0][Q_ARM], gripper=wp.gripper, settle=wp.settle, label=wp.label,
                              avoid=wp.avoid, alternatives=tuple(s[Q_ARM] for s in starts[1:]))
    return out


def home(world) -> list[Waypoint]:
    """Back to the tuck pose by way of the carry pose (straight joint motion from an arm reaching
    into the oven would sweep through the door or the counter)."""
    return [Waypoint("line", pose=carry_pose(world), speed=0.15, label="retract", optional=True),
            Waypoint("joints", joints=TUCK_ARM, label="tuck", avoid=True)]


class Grasp(ArmScript):
    """``grasp(O)``: a side grasp of an upright object (cup, bottle) at two thirds of its height
    or a top grasp of a flat one (pen, box), from where it was last seen; then carry it."""

    name = "grasp"

    def look_target(self):
        pos = self.world.positions.get(self.args[0])
        return pos

    def script(self):
        world = self.world
        (obj,) = self.args
        pos = world.positions.get(obj)
        if pos is None:
            return f"{obj} not seen"
        x, y, _ = world.base_pose()
        a = np.array([pos[0] - x, pos[1] - y, 0.0])
        a /= np.linalg.norm(a)
        from sim.perception import ROUND, TEMPLATES

        t = TEMPLATES.get(obj)
        bottom = pos[2] - (t.height / 2 if t else 0.0)
        if obj in ROUND:
            height = t.height if t else 0.09
            fwd = pitched(a, SIDE_PITCH)
            grasp_p = np.array([pos[0], pos[1], bottom + min(0.6 * height, 0.07)]) - fwd * GRASP_OFFSET
            at = look_pose(grasp_p, fwd)
            pre = look_pose(grasp_p - fwd * 0.15, fwd)
        else:  # from above, the hand's top towards the robot's heading (fingers across it)
            centre_z = bottom + (t.height if t else 0.03) / 2
            down = np.array([0.0, 0.0, -1.0])
            at = look_pose(np.array([pos[0], pos[1], centre_z + GRASP_OFFSET]), down, up=a)
            pre = look_pose(np.array([pos[0], pos[1], centre_z + GRASP_OFFSET + 0.12]), down, up=a)
        lift = sapien.Pose(p=(np.asarray(at.p) + [0, 0, 0.10]).tolist(), q=at.q)
        back = sapien.Pose(p=(np.asarray(lift.p) - a * 0.12).tolist(), q=at.q)
        world.ctl.finger = OPEN
        return [
            Waypoint("move", pose=pre, label="pre-grasp"),
            Waypoint("line", pose=at, speed=0.06, gripper=CLOSED, settle=15, label="approach"),
            Waypoint("line", pose=lift, speed=0.08, label="lift"),
            Waypoint("line", pose=back, speed=0.10, label="back off"),
            Waypoint("move", pose=carry_pose(world), label="carry"),
        ]

    def finish(self):
        world = self.world
        gap = world.finger_gap()
        if gap < 0.008:
            world.ctl.finger = OPEN
            return self.fail(f"grasp({self.args[0]}): the gripper closed on nothing")
        world.held = self.args[0]
        return SkillStatus.SUCCESS


class Place(ArmScript):
    """``place(O,P)``: put the held object down on place P, in front of the robot, and let go."""

    name = "place"

    def look_target(self):
        return None

    def script(self):
        world = self.world
        obj, place = self.args
        if world.holding() != obj:
            return f"not holding {obj}"
        region = next((r for r in world.place_regions if r.name == place), None)
        if region is None:
            return f"no place {place} where objects can stand"
        x, y, yaw = world.base_pose()
        f = _yaw_vec(yaw)
        try:  # a free spot, clear of the oven's door (straight ahead at the counter is its front)
            target = np.array([*world.free_spot(place, obj), 0.0])
        except RuntimeError:
            target = np.array([x, y, 0.0]) + f * 0.70
            target[0] = float(np.clip(target[0], region.x[0] + 0.1, region.x[1] - 0.1))
            target[1] = float(np.clip(target[1], region.y[0] + 0.1, region.y[1] - 0.1))
        from sim.perception import TEMPLATES

        t = TEMPLATES.get(obj)
        height = t.height if t else 0.09
        z = region.height + min(0.6 * height, 0.07) + 0.01
        self.put_at = np.array([target[0], target[1], region.height + height / 2])
        fwd = pitched(f, SIDE_PITCH)
        at = look_pose(np.array([target[0], target[1], z]) - fwd * GRASP_OFFSET, fwd)
        above = sapien.Pose(p=(np.asarray(at.p) + [0, 0, 0.08]).tolist(), q=at.q)
        back = sapien.Pose(p=(np.asarray(at.p) - f * 0.15).tolist(), q=at.q)
        return [
            Waypoint("move", pose=above, label="above the spot"),
            Waypoint("line", pose=at, speed=0.05, gripper=OPEN, settle=10, label="lower"),
            Waypoint("line", pose=back, speed=0.08, label="back off"),
            *home(self.world),
        ]

    def released(self) -> None:
        world = self.world
        obj, place = self.args
        world.memory = (world.memory - {f"in({obj},{world.OVEN})"} - {f"on({obj},{p})" for p in world.places}) \
            | {f"on({obj},{place})"}
        if self.put_at is not None:
            world.positions[obj] = self.put_at.copy()  # where to look for it next

    def finish(self):
        self.world.held = None
        self.released()
        return SkillStatus.SUCCESS


class _OvenSkill(ArmScript):
    def look_target(self):
        world = self.world
        oven = world.oven_percept
        if oven is not None:
            return [oven.position[0], oven.position[1], oven.top - 0.1]
        x, y = world.env.layout.oven_xy
        return [x, y, world.env.layout.counter_size[2] + 0.15]

    def oven(self):
        return self.world.oven_percept, self.world.env.oven_geom

    def door_looks(self, fluent: str, words: str):
        """Open the fingers, look at the oven: success if the door is seen ``fluent``."""
        world = self.world
        world.ctl.finger = OPEN
        world.look_at(self.look_target())
        if world.look().holds(f"{fluent}({self.args[0]})"):
            return SkillStatus.SUCCESS
        return self.fail(f"{self.name}({self.args[0]}): the door does not look {words}")


class Open(_OvenSkill):
    """``open(V)``: grasp the handle and pull it round the hinge as far as the arm can follow
    (``pull_angle``), let go, then reach behind the door's free edge and push it open from the
    inside to ``angle``; back off round the door and tuck."""

    name = "open"
    timeout = 150.0  # world seconds: the motion planning round the door is counted in
    pull_angle = 0.6
    angle = 1.45
    step_back = 0.15  # m the base backs off for the sweep (the arm cannot point ahead close in)
    duration = 2.5
    push_duration = 3.0

    def script(self):
        oven, g = self.oven()
        if oven is None:
            return "the oven is not in view"
        if oven.door_angle is None:
            return "the door is not in view"
        front = _yaw_vec(oven.yaw)
        hinge_local = np.array([g.x1, g.y0, g.z0 + g.s.height / 2])
        rel = g.handle_point() - hinge_local
        start_angle = oven.door_angle
        to_world = lambda v: oven_to_world(oven, g, hinge_local + v) - oven_to_world(oven, g, hinge_local)  # noqa: E731

        def handle_pose(theta: float, out: float) -> sapien.Pose:
            c, s = math.cos(theta), math.sin(theta)
            r = np.array([rel[0] * c + rel[1] * s, -rel[0] * s + rel[1] * c, rel[2]])
            normal = np.array([c, -s, 0.0])  # the door's outward normal, local frame
            return look_pose(oven_to_world(oven, g, hinge_local + r + normal * out), -to_world(normal))

        def pull(s: float) -> sapien.Pose:
            return handle_pose(start_angle + s * (self.pull_angle - start_angle), GRASP_OFFSET)

        pre = handle_pose(start_angle, GRASP_OFFSET + 0.10)
        grip = handle_pose(start_angle, GRASP_OFFSET)
        self.world.ctl.finger = OPEN
        samples = [_lerp_pose(pre, grip, k / 8) for k in range(9)] + [pull(k / 20) for k in range(21)]
        start = chain_start(self.world, samples)
        if start is None:
            return "no arm motion reaches the handle and follows it round the hinge"
        end = pull(1.0)
        away = sapien.Pose(p=(np.asarray(end.p) - (_rot(end) @ np.array([1.0, 0, 0])) * 0.08).tolist(), q=end.q)

        # the sweep: round the door's free edge to its inner side, then the hand (pointing into
        # the oven, fingers closed) swings the door open with its side, round the hinge
        into = -front
        z = hinge_local[2]

        def at_rel(x: float, y: float) -> np.ndarray:  # a point given relative to the hinge (local)
            return oven_to_world(oven, g, np.array([hinge_local[0] + x, hinge_local[1] + y, z]))

        r_sweep, half_hand = g.door_len - 0.07, 0.045

        def sweep(s: float) -> sapien.Pose:
            th = self.pull_angle + s * (self.angle - self.pull_angle)
            c, sn = math.cos(th), math.sin(th)
            x = sn * r_sweep - c * half_hand
            y = c * r_sweep + sn * half_hand
            return look_pose(at_rel(x, y), into)

        c0, s0 = math.cos(self.pull_angle), math.sin(self.pull_angle)
        reach = g.door_len + 0.13
        p2 = look_pose(at_rel(s0 * reach - 0.12 * c0, c0 * reach + 0.12 * s0), into)  # round it
        start_sweep = sweep(0.0)
        done = sweep(1.0)
        clear = sapien.Pose(p=(np.asarray(done.p) + front * 0.10).tolist(), q=done.q)
        return [
            Waypoint("joints", joints=start[Q_ARM], label="in front of the handle"),
            Waypoint("line", pose=grip, speed=0.05, gripper=CLOSED, settle=12, label="to the handle"),
            Waypoint("arc", path=pull, duration=self.duration, gripper=OPEN, settle=8, label="pull the door"),
            Waypoint("line", pose=away, speed=0.08, gripper=CLOSED, settle=6, label="let go", optional=True),
            Waypoint("base", speed=-self.step_back, duration=1.0, label="step back"),
            Waypoint("move", pose=p2, label="round the door's edge", avoid=True),
            Waypoint("line", pose=start_sweep, speed=0.06, label="behind the door"),
            Waypoint("arc", path=sweep, duration=self.push_duration, label="sweep the door open"),
            Waypoint("line", pose=clear, speed=0.10, label="away from the door", optional=True),
            *home(self.world),
            Waypoint("base", speed=self.step_back, duration=1.0, label="step in again"),
        ]

    def finish(self):
        return self.door_looks("door_open", "open")


class Close(_OvenSkill):
    """``close(V)``: step back, put the hand (pointing into the oven, fingers closed) against the
    open door's outer face near its free edge, sweep it round the hinge until it shuts, back off,
    tuck, step in again."""

    name = "close"
    timeout = 150.0
    duration = 3.5
    step_back = 0.15

    def script(self):
        oven, g = self.oven()
        if oven is None or oven.door_angle is None:
            return "the oven's door is not in view"
        front = _yaw_vec(oven.yaw)
        into = -front
        hinge_local = np.array([g.x1, g.y0, g.z0 + g.s.height / 2])
        start = oven.door_angle
        # known issue: at this radius the hand can slip behind the handle bar as the door shuts,
        # and backing off then pulls the door ajar again (smaller radii were out of reach here)
        r = g.door_len - 0.07

        def at(theta: float) -> np.ndarray:
            # the hand's side touches the door while it stands open (half the hand's width off
            # the face); near shut the finger tips do (they lie ~4 cm ahead of gripper_link)
            c, sn = math.cos(theta), math.sin(theta)
            off = g.s.door_thickness + 0.045 * sn * sn + 0.025 * c * c
            rel = np.array([sn * r + c * off, c * r - sn * off, 0.0])
            return oven_to_world(oven, g, hinge_local + rel)

        def sweep(s: float) -> sapien.Pose:
            return look_pose(at(start + s * (-0.06 - start)), into)

        first = sweep(0.0)
        pre = sapien.Pose(p=(np.asarray(first.p) + front * 0.12).tolist(), q=first.q)
        end = sweep(1.0)
        # lift the hand straight up along the shut door, over its top edge: off the handle bar if
        # the sweep slid the hand behind it (backing off straight away then pulled the door ajar)
        up = g.s.height / 2 + 0.06
        aside = sapien.Pose(p=(np.asarray(end.p) + front * 0.005 + np.array([0, 0, up])).tolist(), q=end.q)
        away = sapien.Pose(p=(np.asarray(aside.p) + front * 0.20).tolist(), q=end.q)
        self.world.ctl.finger = CLOSED
        return [
            Waypoint("base", speed=-self.step_back, duration=1.0, label="step back"),
            Waypoint("move", pose=pre, label="beside the door", chain=False, avoid=True),
            Waypoint("line", pose=first, speed=0.06, label="to the door"),
            Waypoint("arc", path=sweep, duration=self.duration, label="sweep the door shut", optional=True),
            Waypoint("line", pose=aside, speed=0.05, label="up the door, over its top", optional=True),
            Waypoint("line", pose=away, speed=0.08, label="back off", optional=True),
            *home(self.world),
            Waypoint("base", speed=self.step_back, duration=1.0, label="step in again"),
        ]

    def finish(self):
        return self.door_looks("door_close", "closed")


def _rot(pose: sapien.Pose) -> np.ndarray:
    return pose.to_transformation_matrix()[:3, :3]


class PutIn(_OvenSkill):
    """``put_in(O,V)``: carry the held object straight into the oven's cavity, let go, withdraw."""

    name = "put_in"

    def script(self):
        world = self.world
        obj = self.args[0]
        oven, g = self.oven()
        if oven is None:
            return "the oven is not in view"
        if world.holding() != obj:
            return f"not holding {obj}"
        from sim.perception import TEMPLATES

        t = TEMPLATES.get(obj)
        height = t.height if t else 0.09
        front = _yaw_vec(oven.yaw)
        centre = (g.cavity_lo + g.cavity_hi) / 2
        centre[0] = g.cavity_lo[0] + 0.55 * (g.cavity_hi[0] - g.cavity_lo[0])
        centre[2] = g.cavity_lo[2] + min(0.6 * height, 0.07) + 0.012
        fwd = pitched(-front, SIDE_PITCH)
        target = oven_to_world(oven, g, centre) - fwd * GRASP_OFFSET
        self.put_at = oven_to_world(oven, g, centre)
        at = look_pose(target, fwd)
        pre = look_pose(target + front * 0.32, fwd)
        return [
            Waypoint("move", pose=pre, label="in front of the oven"),
            Waypoint("line", pose=at, speed=0.06, gripper=OPEN, settle=10, label="into the oven"),
            Waypoint("line", pose=pre, speed=0.08, label="withdraw", optional=True),
            *home(self.world),
        ]

    def released(self) -> None:
        world = self.world
        obj, oven = self.args
        world.memory = (world.memory - {f"on({obj},{p})" for p in world.places}) | {f"in({obj},{oven})"}
        if self.put_at is not None:
            world.positions[obj] = self.put_at.copy()

    def finish(self):
        self.world.held = None
        self.released()
        return SkillStatus.SUCCESS


class TakeOut(_OvenSkill):
    """``take_out(O,V)``: reach into the cavity, grasp the object, withdraw and carry it."""

    name = "take_out"

    def script(self):
        world = self.world
        obj = self.args[0]
        oven, g = self.oven()
        if oven is None:
            return "the oven is not in view"
        from sim.perception import TEMPLATES

        t = TEMPLATES.get(obj)
        height = t.height if t else 0.09
        front = _yaw_vec(oven.yaw)
        centre = (g.cavity_lo + g.cavity_hi) / 2
        centre[0] = g.cavity_lo[0] + 0.55 * (g.cavity_hi[0] - g.cavity_lo[0])
        centre[2] = g.cavity_lo[2] + min(0.6 * height, 0.07)
        fwd = pitched(-front, SIDE_PITCH)
        target = oven_to_world(oven, g, centre) - fwd * GRASP_OFFSET
        at = look_pose(target, fwd)
        pre = look_pose(target + front * 0.32, fwd)
        up = sapien.Pose(p=(np.asarray(at.p) + [0, 0, 0.01]).tolist(), q=at.q)
        world.ctl.finger = OPEN
        return [
            Waypoint("move", pose=pre, label="in front of the oven"),
            Waypoint("line", pose=at, speed=0.05, gripper=CLOSED, settle=15, label="into the oven"),
            Waypoint("line", pose=up, speed=0.03, label="lift"),
            Waypoint("line", pose=pre, speed=0.06, label="withdraw"),
            Waypoint("move", pose=carry_pose(world), label="carry"),
        ]

    def finish(self):
        world = self.world
        if world.finger_gap() < 0.008:
            world.ctl.finger = OPEN
            return self.fail(f"take_out({self.args[0]}): the gripper closed on nothing")
        world.held = self.args[0]
        return SkillStatus.SUCCESS


MANIPULATION_SKILLS = {"grasp": Grasp, "place": Place, "open": Open, "close": Close, "put_in": PutIn,
                       "take_out": TakeOut}
