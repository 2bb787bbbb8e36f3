"""The oven's door: ``open(V)`` and ``close(V)``, planned round the hinge of the perceived oven's model."""

from __future__ import annotations

import math

import numpy as np
import sapien

from kejia_bt.skills.base import SkillStatus
from sim.env.agent import Q_ARM
from sim.scene import oven_front, oven_to_world
from sim.skills.poses import CLOSED, GRASP_OFFSET, OPEN, lerp_pose, look_pose, moved, rotation_of
from sim.skills.primitives import Arc, Drive, Joints, Line, LookAgain, Pause, Reach
from sim.skills.reach import Unreachable, chain_start
from sim.skills.sequence import ArmSkill, home


class DoorSkill(ArmSkill):
    """Shared by open and close: the head looks at the oven; the door's hinge in the oven's frame."""

    timeout = 150.0  # world seconds: the motion planning round the door is counted in
    brake = False  # (pushing the door round, the base may give a little)
    step_back = 0.15  # m the base backs off (the arm cannot point ahead close in)

    def look_target(self):
        return self.kitchen.oven_look_point(self.belief.oven)

    def hinge(self) -> np.ndarray:
        g = self.kitchen.oven
        return np.array([g.x1, g.y0, g.z0 + g.s.height / 2])

    def door_looks(self, fluent: str, words: str) -> SkillStatus:
        """Open the fingers, look at the oven: success if the door is seen ``fluent``."""
        self.robot.ctl.finger = OPEN
        self.robot.look_at(self.look_target())
        for _ in range(2):  # (a changed door is believed when two looks in a row read it so)
            if self.belief.look().holds(f"{fluent}({self.args[0]})"):
                return SkillStatus.SUCCESS
        return self.fail(f"{self.name}({self.args[0]}): the door does not look {words}")


class Open(DoorSkill):
    """``open(V)``: grasp the handle and pull it round the hinge as far as the arm can follow
    (``pull_angle``), let go, then reach behind the door's free edge and push it open from the
    inside to ``angle``; back off round the door and tuck."""

    name = "open"
    pull_angle = 0.6
    angle = 1.45
    duration = 2.5
    push_duration = 3.0

    def on_start(self) -> None:
        super().on_start()
        self.stepped_back = False  # (set by the look after the pull: see script)
        self.pulled_from = None  # the oven's percept the pull was planned from

    def script(self):
        oven, g = self.belief.oven, self.kitchen.oven
        if oven is None:
            return "the oven is not in view"
        if oven.door_angle is None:
            return "the door is not in view"
        front = oven_front(oven)
        hinge_local = self.hinge()
        rel = g.handle_point() - hinge_local
        start_angle = oven.door_angle
        if self.stepped_back and oven is self.pulled_from:  # the look after the pull did not see the
            start_angle = max(start_angle, self.pull_angle)  # door whole: where the pull left it
        to_world = lambda v: oven_to_world(oven, g, hinge_local + v) - oven_to_world(oven, g, hinge_local)  # noqa: E731

        def handle_pose(theta: float, out: float) -> sapien.Pose:
            c, s = math.cos(theta), math.sin(theta)
            r = np.array([rel[0] * c + rel[1] * s, -rel[0] * s + rel[1] * c, rel[2]])
            normal = np.array([c, -s, 0.0])  # the door's outward normal, local frame
            return look_pose(oven_to_world(oven, g, hinge_local + r + normal * out), -to_world(normal))

        def pull(s: float) -> sapien.Pose:
            return handle_pose(start_angle + s * (self.pull_angle - start_angle), GRASP_OFFSET)

        # a door already ajar past where the pull ends (a sweep that fell short, a person) is
        # swept on from its angle: pulling it by the handle would first swing it back to the pull's end
        ajar = start_angle >= self.pull_angle - 0.05
        swept_from = max(self.pull_angle, start_angle)
        self.robot.ctl.finger = OPEN
        handle: list = []
        if not ajar:
            pre = handle_pose(start_angle, GRASP_OFFSET + 0.10)
            grip = handle_pose(start_angle, GRASP_OFFSET)
            samples = [lerp_pose(pre, grip, k / 8) for k in range(9)] + [pull(k / 20) for k in range(21)]
            start = chain_start(self.robot, samples, q_from=self.stance_q())
            if start is None:
                return Unreachable("no arm motion reaches the handle and follows it round the hinge")
            end = pull(1.0)
            away = moved(end, -(rotation_of(end) @ np.array([1.0, 0, 0])) * 0.08)
            handle = [
                Joints(start[Q_ARM], "in front of the handle"),
                Line(grip, "to the handle", speed=0.05, gripper=CLOSED, settle=12),
                Arc(pull, self.duration, "pull the door", gripper=OPEN, settle=8),
                Line(away, "let go", speed=0.08, gripper=CLOSED, settle=6, optional=True),
            ]

        # the sweep: round the door's free edge to its inner side, then the hand (pointing into
        # the oven, fingers closed) swings the door open with its side, round the hinge
        into = -front
        z = hinge_local[2]

        def at_rel(x: float, y: float) -> np.ndarray:  # a point given relative to the hinge (local)
            return oven_to_world(oven, g, np.array([hinge_local[0] + x, hinge_local[1] + y, z]))

        r_sweep, half_hand = g.door_len - 0.07, 0.045

        def sweep(s: float) -> sapien.Pose:
            th = swept_from + s * (self.angle - swept_from)
            c, sn = math.cos(th), math.sin(th)
            return look_pose(at_rel(sn * r_sweep - c * half_hand, c * r_sweep + sn * half_hand), into)

        c0, s0 = math.cos(swept_from), math.sin(swept_from)
        reach = g.door_len + 0.13
        round_edge = look_pose(at_rel(s0 * reach - 0.12 * c0, c0 * reach + 0.12 * s0), into)
        # after a pull the base backs off, the hand goes aside and the skill looks again: letting
        # go of the handle, the hand dragged the door on as the base backed (kitchen 14 of
        # bench/skills.py: from 0.62 to 1.05 rad), and the way round its edge, planned for where
        # the pull had left it, swept it back shut. The script is made again from that look (the
        # door ajar: swept on from its angle); the moves after it are for the stance's check
        back = [] if self.stepped_back else [Drive(-self.step_back, "step back")]
        look = []
        if handle:
            self.pulled_from = oven
            x, y, yaw = self.stance_base()
            backed = (x - self.step_back * math.cos(yaw), y - self.step_back * math.sin(yaw), yaw)
            look = [self.hand_aside(backed, oven.position), LookAgain("look at the door again", mark="stepped_back")]
        return [
            *handle,
            *back,
            *look,
            Reach(round_edge, "round the door's edge", avoid=True),
            Line(sweep(0.0), "behind the door", speed=0.06),
            Arc(sweep, max(1.0, self.push_duration * (self.angle - swept_from) / (self.angle - self.pull_angle)),
                "sweep the door open"),
            Line(moved(sweep(1.0), front * 0.10), "away from the door", speed=0.10, optional=True),
            *home(self.stance_base()),
            Drive(self.step_back, "step in again"),
            Pause(10, "look at the door", look_at=self.look_target()),
        ]

    #: rad the door must be seen open for open(V) to have succeeded: the domain's door_open is
    #: only "not shut", but the hand needs this much to go in with the cup (put_in and take_out
    #: refuse less). The door set by hand, put_in from the counter: at 74 degrees it found no
    #: arm configuration in front of the oven in kitchens 0 and 1, at 76 it went in there, at 78
    #: in kitchens 0-2 (at 50, the verdict before, a door the sweep left at 51 degrees was
    #: "opened" and put_in then found none from 100 stances: popcorn seed 14). The sweep aims
    #: at 83 and leaves the door at 88 in kitchens 0-5
    open_enough = math.radians(77)

    def finish(self):
        status = self.door_looks("door_open", "open")
        oven = self.belief.oven
        if status is SkillStatus.SUCCESS and oven is not None and oven.door_angle is not None \
                and oven.door_angle < self.open_enough:
            self.belief.door_in_the_way()
            return self.fail(f"open({self.args[0]}): the door is seen only {math.degrees(oven.door_angle):.0f} "
                             f"degrees open")
        return status


class Close(DoorSkill):
    """``close(V)``: step back, put the hand (pointing into the oven, fingers closed) against the
    open door's outer face near its free edge, sweep it round the hinge until it shuts, lift the
    hand over the door's top, back off, tuck, step in again."""

    name = "close"
    duration = 3.5
    #: rad the sweep goes past shut (the door springs back a little when the hand lifts off it);
    #: at 0.06 the hand went on pushing the shut door and slid the oven 3.5 cm back on the counter
    sweep_past = 0.02
    #: m short of the door's face the hand stops before the sweep (touching it there, the door
    #: and the oven were shoved 3.5 cm back)
    approach_gap = 0.015

    def script(self):
        oven, g = self.belief.oven, self.kitchen.oven
        if oven is None or oven.door_angle is None:
            return "the oven's door is not in view"
        front = oven_front(oven)
        into = -front
        hinge_local = self.hinge()
        start = oven.door_angle
        # known issue: at this radius the hand can slip behind the handle bar as the door shuts,
        # and backing off then pulls the door ajar again (smaller radii were out of reach here)
        r = g.door_len - 0.07

        def at(theta: float, gap: float = 0.0) -> np.ndarray:
            # the hand's side touches the door while it stands open (half the hand's width off
            # the face); near shut the finger tips do (they lie ~4 cm ahead of gripper_link)
            c, sn = math.cos(theta), math.sin(theta)
            off = g.s.door_thickness + 0.045 * sn * sn + 0.025 * c * c + gap
            rel = np.array([sn * r + c * off, c * r - sn * off, 0.0])
            return oven_to_world(oven, g, hinge_local + rel)

        def sweep(s: float) -> sapien.Pose:
            return look_pose(at(start + s * (-self.sweep_past - start)), into)

        touch = at(start, gap=self.approach_gap)
        first = look_pose(touch, into)
        # the hand comes to the door from in front of the oven; a door opened past square (the
        # open swing ends at its stop, ~109 deg) leans its face towards the oven's front, and that
        # way ran the fingers into it (no arm motion beside the door, case study scenario 6,
        # seeds 6 and 9): then it comes along the face instead, as far off it as it will touch it
        normal = at(start, gap=self.approach_gap + 0.01) - touch
        normal /= np.linalg.norm(normal)
        toward = front * 0.12
        if float(toward @ normal) < 0.0:
            toward = toward - float(toward @ normal) * normal
        end = sweep(1.0)
        # lift the hand straight up along the shut door, over its top edge: off the handle bar if
        # the sweep slid the hand behind it (backing off straight away then pulled the door ajar)
        aside = moved(end, front * 0.005 + np.array([0, 0, g.s.height / 2 + 0.06]))
        self.robot.ctl.finger = CLOSED
        return [
            Drive(-self.step_back, "step back"),
            Reach(moved(first, toward), "beside the door", chain=False, avoid=True),
            Line(first, "to the door", speed=0.06),
            Arc(sweep, self.duration, "sweep the door shut", optional=True),
            Line(aside, "up the door, over its top", speed=0.05, optional=True),
            Line(moved(aside, front * 0.20), "back off", speed=0.08, optional=True),
            *home(self.stance_base()),
            Drive(self.step_back, "step in again"),
            Pause(10, "look at the door", look_at=self.look_target()),
        ]

    def finish(self):
        return self.door_looks("door_close", "closed")
