"""The grasp's end-to-end stage (no simulator): a hand-over of Algorithm 2 during the pre-grasp
reach jumps onto it, the loop runs to the contact and the fingers close; without a hand-over the
stage moves nothing and leaves the gripper to the planned approach."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("torch", reason="the learn extra (torch) is not installed")
sapien = pytest.importorskip("sapien", reason="the sim extra (sapien) is not installed")

from scripted_arm import Scripted, ScriptedArm  # noqa: E402  (tests/end_to_end/scripted_arm.py)

import sim.end_to_end.network as network  # noqa: E402
from sim.end_to_end.labels import GO, LEFT  # noqa: E402
from sim.end_to_end.servo import Servo  # noqa: E402
from sim.perception import PlaceRegion  # noqa: E402
from sim.skills.grasping import Grasp  # noqa: E402
from sim.skills.manipulate import Manipulate  # noqa: E402
from sim.skills.poses import CLOSED  # noqa: E402
from sim.skills.sequence import ArmSkill  # noqa: E402

CUP = np.array([0.8, 0.0, 0.8])
TABLE = PlaceRegion("table", (0.5, 1.1), (-0.4, 0.4), 0.75)  # (the cup stands on it)


def grasp(monkeypatch, tmp_path, wall=0.9, stage=True, near=np.inf):
    weights = tmp_path / "cup.pt"
    weights.write_bytes(b"")
    monkeypatch.setattr(network, "shipped", lambda target: weights if target == "cup" else tmp_path / "none.pt")
    g = Grasp.__new__(Grasp)  # (the script needs the belief, the stance and the hand only)
    g.args, g.action, g.feedback = ("cup",), "grasp(cup)", ""
    g.belief = SimpleNamespace(positions={"cup": CUP})
    g.kitchen = SimpleNamespace(surface=lambda place: TABLE if place == "table" else None)
    g.navigation_place = lambda: "table"
    g.stance_base = lambda: (0.0, 0.0, 0.0)
    g.robot = ScriptedArm(wall, near)
    g.end_to_end_log, g.guard_fired, g.hand_backs = [], [], 0
    g.end_to_end_stage = stage
    return g


def test_a_cup_last_seen_on_another_place_is_not_reached_for_from_here(monkeypatch, tmp_path):
    """Sought on the table, last seen on the counter: the grasp refuses (the next look moves the
    search on) and looks at the table's top, not at the counter."""
    g = grasp(monkeypatch, tmp_path)
    g.belief.positions["cup"] = np.array([0.2, -2.1, 0.85])
    assert g.script() == "cup not seen on the table"
    assert np.allclose(g.look_target(), [0.8, 0.0, 0.75])


def test_without_the_option_the_script_is_the_planned_grasp(monkeypatch, tmp_path):
    g = grasp(monkeypatch, tmp_path, stage=False)
    assert [s.label for s in g.script()] == ["pre-grasp", "approach", "lift", "back off", "carry"]
    g = grasp(monkeypatch, tmp_path)
    assert [s.label for s in g.script()] == ["pre-grasp", "approach", "end-to-end", "lift", "back off", "carry"]


def test_without_a_hand_over_the_stage_moves_nothing_and_leaves_the_gripper(monkeypatch, tmp_path):
    g = grasp(monkeypatch, tmp_path)
    g.steps = g.script()
    g.i = 2  # the planned approach ran (it closed the hand)
    servo = g.steps[2]
    assert isinstance(servo, Servo) and servo.gripper == CLOSED
    before = g.robot.ctl.arm_goal.copy()
    assert servo.advance(g) is True
    assert servo.skipped and servo.gripper is None and g.robot.ctl.moves == 0
    assert np.array_equal(g.robot.ctl.arm_goal, before) and g.end_to_end_log == []


@pytest.mark.parametrize("stop", ["contact", "reached"])
def test_a_hand_over_in_the_reach_goes_to_the_servo_which_closes_on_the_cup(monkeypatch, tmp_path, stop):
    # contact: a wall at x = 0.78 holds the hand back; reached: the picture's centre is nearer
    # than the reach depth from x = 0.77 on (the cup slides, no contact)
    g = grasp(monkeypatch, tmp_path, wall=0.78 if stop == "contact" else 0.9, near=0.77 if stop == "reached" else np.inf)
    steps = g.script()
    reach = Manipulate([np.zeros(7)], steps[0].pose.p, "pre-grasp")  # Algorithm 2's reach, as plan_starts makes it
    g.steps, g.i = [reach, *steps[1:]], 0
    reach.handed_over = True  # (Manipulate.advance, blocked within reach of the target)
    assert ArmSkill.end_to_end(g, CUP)
    g.i += 1  # (the runner's _next after the reach)
    servo = g.steps[g.i]
    assert isinstance(servo, Servo)
    servo.policy = Scripted([LEFT, GO, GO])
    start = servo.start
    fwd = servo.frame.forward
    assert np.allclose(np.asarray(steps[1].pose.p) - np.asarray(start.p), fwd * Grasp.servo_start)
    result = False
    for _ in range(200):
        result = servo.advance(g)
        if result is not False:
            break
        g.robot.step()
    assert result is True and not servo.skipped
    assert (servo.contact, servo.reached) == ((True, False) if stop == "contact" else (False, True))
    assert servo.gripper == CLOSED  # the runner closes the fingers now (Algorithm 3, line 14)
    assert g.robot.ctl.moves == 1  # the move to the loop's start
    record = g.end_to_end_log[-1]
    assert record["counts"]["left"] == 1 and record["last_move"] == "go"
    # the hand stopped at the wall (x = 0.78) or where the cup filled the picture (x >= 0.77),
    # having moved along the approach from the start
    g.robot.step()
    x = g.robot.true[0]
    assert (abs(x - 0.78) < 1e-9) if stop == "contact" else (0.77 <= x < 0.77 + 0.004), x
    assert x > start.p[0] + 0.02


@pytest.mark.parametrize("yaw_deg", [0.0, 40.0, 90.0, 150.0])
def test_a_pen_is_grasped_from_above_with_the_fingers_closing_across_it(monkeypatch, tmp_path, yaw_deg):
    """The top grasp turns the hand to the pen's long axis as perception saw it (either sign of
    it: the hand's top away from the robot), so the fingers close across the pen, not along it;
    a pen seen with no long axis is grasped with the hand's top towards the robot's heading."""
    g = grasp(monkeypatch, tmp_path)
    g.args, g.action = ("pen",), "grasp(pen)"
    yaw = np.radians(yaw_deg)
    axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    pen = np.array([0.8, 0.1, 0.756])
    g.belief = SimpleNamespace(positions={"pen": pen}, axes={"pen": axis})
    approach = g.script()[1]
    R = approach.pose.to_transformation_matrix()[:3, :3]
    assert np.allclose(R[:, 0], [0.0, 0.0, -1.0], atol=1e-6)  # from above
    assert abs(float(R[:, 2] @ axis)) > 0.999  # the hand's top along the pen
    assert abs(float(R[:, 1] @ axis)) < 1e-3  # the fingers (they close along y) across it
    assert float(R[:, 2] @ (pen - [0.0, 0.0, pen[2]])) >= 0.0  # its top away from the robot at (0, 0)
    g.belief.axes = {}
    R = g.script()[1].pose.to_transformation_matrix()[:3, :3]
    heading = pen[:2] / np.linalg.norm(pen[:2])
    assert np.allclose(R[:2, 2], heading, atol=1e-6)
