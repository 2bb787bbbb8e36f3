"""``press(B)``: the oven's heat button, from the head camera's view of the oven, the last
centimetres by the end-to-end layer (or open loop).

Look at the oven, put the closed gripper 10 cm in front of the perceived button (Algorithm 2's
RRT reach), then close in:

* ``method = "end_to_end"`` (the default): a line to ``servo_start`` in front of the perceived
  button, then Algorithm 3 (:class:`~sim.end_to_end.servo.Servo`): the gripper camera's
  pictures through the button's network, one move per control step, until contact; then a
  push past the contact. Its confidence guard may hand back to planning (a fresh look);
* ``method = "open_loop"`` (the paper's baseline): advance along the perceived button's axis
  until the arm meets resistance (:class:`~sim.skills.primitives.Approach`);
* ``method = "marker"`` (the paper's closed-loop baseline): the same approach, corrected every
  control step by a marker on the gripper seen by the head camera
  (:class:`~sim.skills.marker_approach.MarkerApproach`; the robot needs ``robot.marker``);
* ``method = "levine"`` (the paper's full end-to-end baseline): the end-to-end stage with
  Levine et al.'s network structure trained on the same data (weights ``button_levine``);

then back off, tuck the arm, and check the display (heating, or already done, is success).
Without the button's weights (or torch) the end-to-end method falls back to the open loop.
"""

from __future__ import annotations

import math

from kejia_bt.skills.base import SkillStatus
from sim.env.agent import TUCK_ARM
from sim.scene import oven_front, oven_to_world
from sim.skills.poses import CLOSED
from sim.skills.primitives import Approach, Joints, Line, Pause, Reach
from sim.skills.sequence import ArmSkill


class Press(ArmSkill):
    """``press(B)`` (see the module's docstring)."""

    name = "press"
    standoff = 0.10  # m in front of the button before the approach
    finger_reach = 0.035  # m from gripper_link's origin to the closed finger tips
    approach_speed = 0.03  # m/s
    contact_error = 0.01  # rad of arm joint tracking error that means contact
    timeout = 40.0
    redock = False
    #: how the last centimetres are closed: "end_to_end" (Algorithm 3 on the gripper camera),
    #: "open_loop" (along the perceived axis until resistance: the paper's baseline) or "marker"
    #: (that approach closed on a marker on the gripper: the paper's closed-loop baseline) or
    #: "levine" (the end-to-end stage with Levine et al.'s network: the full end-to-end baseline)
    method = "end_to_end"  # (bench/results/end_to_end.md: 45/45 presses, the open loop 20/45 in the same kitchens)
    servo_start = 0.04  # m in front of the perceived button where the end-to-end stage starts

    def closing(self, approach: Approach, button, front):
        """The primitives that close the last centimetres (see :attr:`method`)."""
        if self.method == "marker":  # the closed-loop baseline: a marker on the gripper, seen by the head
            from sim.skills.marker_approach import MarkerApproach

            marker = getattr(self.robot, "marker", None)
            if marker is None:
                raise ValueError("press by the marker needs a marker on the gripper (sim.robot.marker.GripperMarker)")
            return [MarkerApproach(marker, approach.point, approach.axis, "approach", start=approach.offset,
                                   reach=approach.reach, speed=approach.speed, contact_error=approach.contact_error)]
        if self.method == "levine":  # the full end-to-end baseline: Levine et al.'s network, the same data
            from sim.end_to_end.network import shipped
            from sim.end_to_end.servo import Servo, policy_for

            return [Line(approach.pose_at(self.servo_start), "closing in", speed=0.06, optional=True),
                    Servo("button", -front, "end-to-end", finish="press",
                          policy=policy_for("button", shipped("button_levine")))]
        if self.method == "end_to_end" and _weights_ready():
            from sim.end_to_end.servo import Servo

            return [Line(approach.pose_at(self.servo_start), "closing in", speed=0.06, optional=True),
                    Servo("button", -front, "end-to-end", finish="press")]
        return [approach]

    def on_start(self) -> None:
        super().on_start()
        self.robot.ctl.finger = CLOSED

    def look_target(self):
        return self.kitchen.oven_look_point(self.belief.oven)

    def script(self):
        oven = self.belief.oven
        if oven is None:
            return "the oven is not in view"
        button = oven_to_world(oven, self.kitchen.oven, self.kitchen.oven.button_point())
        approach = Approach(button, oven_front(oven), "approach", start=self.standoff, reach=self.finger_reach,
                            speed=self.approach_speed, contact_error=self.contact_error)
        standoff = approach.pose_at(self.standoff)
        return [  # (a button out of reach from here: the skill looks for another stance)
            Reach(standoff, "in front of the button", speed=0.8, chain=False, done_effort=0.02, avoid=True),
            *self.closing(approach, button, oven_front(oven)),
            Reach(standoff, "back", speed=0.5, from_readings=True, optional=True, done_effort=math.inf),
            Joints(TUCK_ARM, "tuck", speed=0.8, done_effort=math.inf),
            Pause(4, "check", look_at=self.look_target()),
        ]

    def finish(self) -> SkillStatus:
        self.belief.look()
        oven = self.belief.last_percept.oven if self.belief.last_percept else None
        display = oven.display if oven is not None else None
        if display in ("heating", "done"):  # "done": a short heating already finished
            return SkillStatus.SUCCESS
        return self.fail(f"press: the display shows {display or 'nothing'}, not heating")

    def abort(self) -> None:
        self.robot.ctl.arm_to(TUCK_ARM, speed=0.5)
        self.robot.ctl.base_v = self.robot.ctl.base_w = 0.0


def _weights_ready() -> bool:
    try:
        from sim.end_to_end.network import shipped
    except ImportError:  # no torch
        return False
    return shipped("button").is_file()
