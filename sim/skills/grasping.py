"""Picking things up and putting them down: ``grasp(O)``, ``place(O,P)``, ``put_in(O,V)``, ``take_out(O,V)``.

Each looks, then plans its gripper poses from what it saw (where the object was last seen, the
perceived oven and its model) and runs them as motion primitives. Letting go tells the belief
where the object was put (``Belief.put``), so a hidden cup is not searched for.
"""

from __future__ import annotations

import math

import numpy as np

from kejia_bt.skills.base import SkillStatus
from sim.scene import oven_front, oven_to_world, positions_of
from sim.skills.door import Open
from sim.skills.poses import (
    CLOSED,
    GRASP_OFFSET,
    OPEN,
    SIDE_PITCH,
    carry_pose,
    heading,
    look_pose,
    moved,
    pitched,
    top_grasp_up,
)
from sim.skills.primitives import Line, LookAgain, Reach
from sim.skills.sequence import ArmSkill, home
from sim.skills.stance import furniture_sides

SIDE_GRASP_REACH = (0.80, 1.00)  # m from the base's centre to the object: where side grasps are best made
TOP_GRASP_REACH = (0.55, 0.80)


class Grasp(ArmSkill):
    """``grasp(O)``: a side grasp of an upright object (cup, bottle) at two thirds of its height
    or a top grasp of a flat one (pen, box), from where it was last seen; then carry it."""

    name = "grasp"
    #: an end-to-end stage (Algorithm 3 on the object's shipped weights, :mod:`sim.end_to_end`)
    #: after the approach, run only when Algorithm 2 hands over near the object: a line to
    #: ``servo_start`` in front of the grasp, the loop until contact, then the fingers close.
    #: Without a hand-over it moves nothing and the planned approach closes the hand as before
    end_to_end_stage = True
    servo_start = 0.04  # m in front of the grasp where the end-to-end loop starts

    def look_target(self):
        pos = self._where_believed()
        if pos is not None:
            return pos
        region = self.kitchen.surface(self.navigation_place())
        if region is None:
            return self.belief.positions.get(self.args[0])
        return np.array([sum(region.x) / 2, sum(region.y) / 2, region.height])  # (the place's top: look for it)

    #: m beyond the place's top an object's spot may lie and still be on it (a cup at the edge)
    on_place_margin = 0.10

    def _where_believed(self):
        """Where the object was last seen, when that is on the place the robot stands at (else
        None: it was seen elsewhere, and is believed here only by a search, or not at all)."""
        pos = self.belief.positions.get(self.args[0])
        region = self.kitchen.surface(self.navigation_place())
        if pos is None or region is None:
            return pos
        m = self.on_place_margin
        if region.x[0] - m <= pos[0] <= region.x[1] + m and region.y[0] - m <= pos[1] <= region.y[1] + m:
            return pos
        return None

    def stance_reach(self):
        t = self.template(self.args[0])
        # a side grasp comes in level, the wrist 15 cm back from the object: from nearer than
        # about 80 cm the elbow cannot fold that far; a top grasp reaches down to about 80 cm
        return SIDE_GRASP_REACH if t is None or t.round else TOP_GRASP_REACH

    def stance_sides(self):
        """The place's surface's other sides: the object may be anywhere on it, and one near
        its far edge (pushed there by a grasp that missed) is beyond the arm from every stance
        on the place's side."""
        region = self.kitchen.surface(self.navigation_place())
        if region is None:
            return []
        return furniture_sides(self.kitchen.places[self.navigation_place()], region.x, region.y)

    def end_to_end_steps(self, obj, at, fwd, up):
        """The end-to-end stage for ``obj`` (see :attr:`end_to_end_stage`), or none."""
        if not self.end_to_end_stage:
            return []
        try:
            from sim.end_to_end.network import shipped
            from sim.end_to_end.servo import Servo
            from sim.end_to_end.targets import REACH_DEPTH
        except ImportError:  # no torch
            return []
        if obj not in REACH_DEPTH or not shipped(obj).is_file():
            return []
        start = look_pose(np.asarray(at.p, float) - fwd * self.servo_start, fwd, up=up)
        # (soft: the expected move, closer to the grasp position than the most likely one's,
        # sim.trials.grasp measured it)
        return [Servo(obj, fwd, "end-to-end", up=up, start=start, after_hand_over=True, reach_depth=REACH_DEPTH[obj],
                      gripper=CLOSED, settle=15, soft=True)]

    def script(self):
        (obj,) = self.args
        pos = self._where_believed()
        if pos is None:  # (its last spot elsewhere: grasping there from here had no IK from any stance)
            return f"{obj} not seen on the {self.navigation_place()}"
        x, y, _ = self.stance_base()
        a = np.array([pos[0] - x, pos[1] - y, 0.0])
        a /= np.linalg.norm(a)
        t = self.template(obj)
        bottom = pos[2] - (t.height / 2 if t else 0.0)
        if t is not None and t.round:  # (by its model: the spare cup is the cup's shape)
            fwd = pitched(a, SIDE_PITCH)
            grasp_p = np.array([pos[0], pos[1], bottom + min(0.6 * self.height(obj), 0.07)]) - fwd * GRASP_OFFSET
            at = look_pose(grasp_p, fwd)
            # 15 cm back along the approach (4 cm higher, tried: the fingers then closed on the cup
            # lower down the diagonal, and the reach into the oven with it had no IK, kitchen 0)
            pre = look_pose(grasp_p - fwd * 0.15, fwd)
            up = np.array([0.0, 0.0, 1.0])
        else:  # from above, the hand's top along the object's long axis as seen (the fingers close
            # across it; a box, not elongated: towards the robot's heading)
            centre_z = bottom + self.height(obj, 0.03) / 2
            down = np.array([0.0, 0.0, -1.0])
            up = top_grasp_up(a, self.belief.axes.get(obj))
            at = look_pose(np.array([pos[0], pos[1], centre_z + GRASP_OFFSET]), down, up=up)
            pre = look_pose(np.array([pos[0], pos[1], centre_z + GRASP_OFFSET + 0.12]), down, up=up)
            fwd = down
        lift = moved(at, [0, 0, 0.10])
        back = moved(lift, -a * 0.12)
        self.robot.ctl.finger = OPEN
        return [
            Reach(pre, "pre-grasp", avoid=True),
            Line(at, "approach", speed=0.06, gripper=CLOSED, settle=15),
            *self.end_to_end_steps(obj, at, fwd, up),
            Line(lift, "lift", speed=0.08),
            Line(back, "back off", speed=0.10, optional=True),
            Reach(carry_pose(self.stance_base()), "carry"),
        ]

    def closed(self) -> None:
        if self.robot.finger_gap() >= 0.008:  # in the hand while it lifts and carries it (not gone from the table)
            self.robot.grasped(self.args[0])

    def finish(self):
        if self.robot.finger_gap() < 0.008:
            self.robot.ctl.finger = OPEN
            return self.fail(f"grasp({self.args[0]}): the gripper closed on nothing")
        self.robot.grasped(self.args[0])
        return SkillStatus.SUCCESS


class Place(ArmSkill):
    """``place(O,P)``: put the held object down on place P on a free spot (by what the robot
    perceived, clear of the oven's door) in front of the robot, and let go."""

    name = "place"

    def look_target(self):
        """The surface ahead, where the free spot will be looked for (and what stands by it: the oven)."""
        region = self.kitchen.surface(self.args[1])
        if region is None:
            return None
        x, y, yaw = self.robot.base_pose()
        f = heading(yaw)
        return np.array([x + 0.7 * f[0], y + 0.7 * f[1], region.height])

    def script(self):
        obj, place = self.args
        if self.robot.holding() != obj:
            return f"not holding {obj}"
        region = self.kitchen.surface(place)
        if region is None:
            return f"no place {place} where objects can stand"
        x, y, yaw = self.stance_base()
        f = heading(yaw)
        oven = self.belief.oven
        oven_xy = oven.position[:2] if oven is not None else self.kitchen.oven_home
        oven_yaw = oven.yaw if oven is not None else None
        try:  # a free spot, off the oven and out of its door's swing (straight ahead at the counter is its front)
            spot = self.kitchen.free_spot(place, self.kitchen.places[place], positions_of(self.belief.positions, obj),
                                          oven_xy, oven_yaw)
            target = np.array([*spot, 0.0])
        except LookupError:
            target = np.array([x, y, 0.0]) + f * 0.70
            target[0] = float(np.clip(target[0], region.x[0] + 0.1, region.x[1] - 0.1))
            target[1] = float(np.clip(target[1], region.y[0] + 0.1, region.y[1] - 0.1))
        height = self.height(obj)
        z = region.height + min(0.6 * height, 0.07) + 0.01
        self.put_at = np.array([target[0], target[1], region.height + height / 2])
        fwd = pitched(f, SIDE_PITCH)
        at = look_pose(np.array([target[0], target[1], z]) - fwd * GRASP_OFFSET, fwd)
        return [
            Reach(moved(at, [0, 0, 0.08]), "above the spot", avoid=True),
            Line(at, "lower", speed=0.05, gripper=OPEN, settle=10),
            Line(moved(at, -f * 0.15), "back off", speed=0.08),
            *home(self.stance_base()),
        ]

    def released(self) -> None:
        obj, place = self.args
        self.belief.put(obj, f"on({obj},{place})", self.put_at)

    def finish(self):
        self.robot.let_go()
        self.released()
        return SkillStatus.SUCCESS


class _IntoOven(ArmSkill):
    """Shared by put_in and take_out: the oven is where the head looks, the cavity's centre."""

    #: rad: a door seen open less than this is in the way (it swings out to 80 degrees; open(V)
    #: succeeds only from here)
    door_open_enough = Open.open_enough

    def on_start(self) -> None:
        super().on_start()
        self.view_cleared = False

    def clear_view(self) -> list | None:
        """The oven not yet seen whole (what the hand holds before it, the door beside it): the
        moves that take the hand aside, away from the oven's side of the picture, and look again;
        once a run (None after that, or when the belief's oven is from a clear look). The door at
        80 degrees, read past a carried cup, was 0 (kitchen 49 of bench/skills.py), and put_in
        refused a door "in the way"."""
        if self.view_cleared or self.belief.oven_well_seen:
            return None
        self.view_cleared = True
        return [self.hand_aside(self.robot.base_pose(), self.belief.oven.position), LookAgain("look at the oven again")]

    def door_in_the_way(self) -> str | None:
        """Why the hand cannot go in, by what the look saw of the door (a person, or the robot's
        own arm on the way, may have pushed it to)."""
        angle = self.belief.oven.door_angle
        if angle is not None and angle < self.door_open_enough:
            self.belief.door_in_the_way()
            return f"the {self.args[1]}'s door is seen {math.degrees(angle):.0f} degrees open: in the way"
        return None

    #: m in front of the cavity the hand starts its straight move in, and how far it stands off
    #: to the side away from the hinge (an open door swings out on the hinge's side: a door read
    #: 6 degrees short of its 80 put the gripper in it, in the model)
    standoff = 0.32
    aside = 0.05

    def pre_pose(self, target, front, fwd):
        oven = self.belief.oven
        away = np.array([-math.sin(oven.yaw), math.cos(oven.yaw), 0.0])  # the oven's local +y: from the hinge
        return look_pose(target + front * self.standoff + away * self.aside, fwd)

    def look_target(self):
        return self.kitchen.oven_look_point(self.belief.oven)

    def cavity_point(self, obj: str, lift: float) -> np.ndarray:
        g = self.kitchen.oven
        centre = (g.cavity_lo + g.cavity_hi) / 2
        centre[0] = g.cavity_lo[0] + 0.55 * (g.cavity_hi[0] - g.cavity_lo[0])
        centre[2] = g.cavity_lo[2] + min(0.6 * self.height(obj), 0.07) + lift
        return centre


class PutIn(_IntoOven):
    """``put_in(O,V)``: carry the held object straight into the oven's cavity, let go, withdraw."""

    name = "put_in"
    aside = 0.0  # (with the cup held, 5 cm aside left the line into the oven out of reach at its end)

    def script(self):
        obj = self.args[0]
        oven = self.belief.oven
        if oven is None:
            return "the oven is not in view"
        if self.robot.holding() != obj:
            return f"not holding {obj}"
        clear = self.clear_view()
        if clear:
            return clear
        shut = self.door_in_the_way()
        if shut:
            return shut
        front = oven_front(oven)
        centre = self.cavity_point(obj, lift=0.012)
        fwd = pitched(-front, SIDE_PITCH)
        target = oven_to_world(oven, self.kitchen.oven, centre) - fwd * GRASP_OFFSET
        self.put_at = oven_to_world(oven, self.kitchen.oven, centre)
        at = look_pose(target, fwd)
        pre = self.pre_pose(target, front, fwd)
        return [
            Reach(pre, "in front of the oven", avoid=True),
            Line(at, "into the oven", speed=0.06, gripper=OPEN, settle=10, clear=True),
            Line(pre, "withdraw", speed=0.08, optional=True),
            *home(self.stance_base()),
        ]

    def released(self) -> None:
        obj, oven = self.args
        self.belief.put(obj, f"in({obj},{oven})", self.put_at)

    def finish(self):
        self.robot.let_go()
        self.released()
        obj, oven = self.args
        self.robot.look_at(self.look_target())
        if not self.belief.look().holds(f"in({obj},{oven})"):  # judged by what the robot sees
            return self.fail(f"put_in({obj},{oven}): the {obj} is not seen in the {oven}")
        return SkillStatus.SUCCESS


class TakeOut(_IntoOven):
    """``take_out(O,V)``: reach into the cavity, grasp the object, withdraw and carry it."""

    name = "take_out"

    def script(self):
        obj = self.args[0]
        oven = self.belief.oven
        if oven is None:
            return "the oven is not in view"
        shut = self.door_in_the_way()
        if shut:
            return shut
        front = oven_front(oven)
        fwd = pitched(-front, SIDE_PITCH)
        target = oven_to_world(oven, self.kitchen.oven, self.cavity_point(obj, lift=0.0)) - fwd * GRASP_OFFSET
        at = look_pose(target, fwd)
        pre = self.pre_pose(target, front, fwd)
        self.robot.ctl.finger = OPEN
        return [
            Reach(pre, "in front of the oven", avoid=True),
            Line(at, "into the oven", speed=0.05, gripper=CLOSED, settle=15, clear=True),
            Line(moved(at, [0, 0, 0.01]), "lift", speed=0.03),
            Line(pre, "withdraw", speed=0.06),
            Reach(carry_pose(self.stance_base()), "carry"),
        ]

    def unmodelled(self) -> list[str]:
        return [*super().unmodelled(), self.args[0]]  # (the hand closes round it)

    def closed(self) -> None:
        if self.robot.finger_gap() >= 0.008:
            self.robot.grasped(self.args[0])

    def finish(self):
        if self.robot.finger_gap() < 0.008:
            self.robot.ctl.finger = OPEN
            return self.fail(f"take_out({self.args[0]}): the gripper closed on nothing")
        self.robot.grasped(self.args[0])
        return SkillStatus.SUCCESS
