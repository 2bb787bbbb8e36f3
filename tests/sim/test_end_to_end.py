"""The end-to-end layer in the kitchen: Algorithm 3 with the shipped button weights presses the
heat button from 3 cm off it (sideways and up), and stops on the contact."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.sim


def _hold_arm_at(world, q, finger):
    """Put the arm at ``q`` (a teleport of the joints: the straight joint move from the tuck would
    sweep through the furniture), hold it there with the fingers at ``finger``, let it settle."""
    import torch

    from sim.env.agent import Q_ARM

    robot = world.robot
    world.env.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
    robot.ctl.arm, robot.ctl.arm_goal, robot.ctl.finger = q[Q_ARM].copy(), q[Q_ARM].copy(), finger
    robot.faults.reset_arm(robot.true_qpos()[Q_ARM])
    for _ in range(20):
        world.step()


def test_the_shipped_weights_press_the_button_from_a_3_cm_offset(kitchen):
    pytest.importorskip("torch")
    from sim.end_to_end.network import shipped
    from sim.end_to_end.servo import Servo, run_alone
    from sim.end_to_end.targets import spec
    from sim.navigation import teleport
    from sim.skills.poses import CLOSED
    from sim.world import SapienWorld

    assert shipped("button").is_file(), "the button's weights are committed"
    world = SapienWorld.around(kitchen, seed=0)
    world.people.put_in_oven("cup")
    teleport(world, world.places["counter"])
    robot = world.robot
    s = spec(kitchen, "button", base=robot.base_pose())
    # the finger tips 4 cm in front of the button, 2 cm to its right and 2.2 cm below: 3 cm off its axis
    tool = s.point - s.frame.forward * 0.04 - s.frame.left * 0.02 - s.frame.up * 0.022
    q = robot.ik(s.gripper_pose(tool), q_init=robot.qpos())
    assert q is not None
    _hold_arm_at(world, q, CLOSED)
    result, stage = run_alone(world, Servo("button", s.frame.forward, finish="press"))
    record = stage.end_to_end_log[-1]
    assert result is True, (result, record)
    assert record["contact"] and record["counts"]["right"] + record["counts"]["left"] >= 5, record
    for _ in range(10):
        world.step()
    m = kitchen.mechanics
    assert bool(m.heating[0] or m.done[0]), record
    assert not stage.guard_fired


def test_the_shipped_cup_weights_close_on_the_cup_from_a_3_cm_offset(kitchen):
    """Algorithm 3 for the grasp: from 4 cm in front of the cup's grasp point and 2.5 cm off its
    axis, the loop aligns and stops where the gripper camera sees the cup at its reach depth
    (the cup slides from the palm: no contact stop), the pads within 1.5 cm of the grasp point,
    the cup unmoved; the fingers then close on it."""
    pytest.importorskip("torch")
    import numpy as np

    from sim.end_to_end.labels import error_in_frame
    from sim.end_to_end.network import shipped
    from sim.end_to_end.servo import Servo, run_alone
    from sim.end_to_end.targets import REACH_DEPTH, spec
    from sim.navigation import teleport
    from sim.skills.poses import CLOSED, OPEN
    from sim.world import SapienWorld

    assert shipped("cup").is_file(), "the cup's weights are committed"
    world = SapienWorld.around(kitchen, seed=0)
    teleport(world, world.places["table"])
    robot = world.robot
    s = spec(kitchen, "cup", base=robot.base_pose())
    cup0 = kitchen.objects["cup"].pose.p[0].cpu().numpy().copy()
    tool = s.point - s.frame.forward * 0.04 + s.frame.left * 0.02 - s.frame.up * 0.015
    q = robot.ik(s.gripper_pose(tool), q_init=robot.qpos())
    assert q is not None
    q[13:15] = 0.045
    _hold_arm_at(world, q, OPEN)
    result, stage = run_alone(world, Servo("cup", s.frame.forward, gripper=CLOSED, reach_depth=REACH_DEPTH["cup"]))
    record = stage.end_to_end_log[-1]
    assert result is True, (result, record)
    assert record["reached"] and record["counts"]["right"] + record["counts"]["up"] >= 5, record
    err = error_in_frame(s.tool_point(robot.fk(robot.qpos())), s.point, s.frame)
    assert np.abs(err).max() < 0.015, err
    assert np.linalg.norm(kitchen.objects["cup"].pose.p[0].cpu().numpy()[:2] - cup0[:2]) < 0.005
    robot.ctl.finger = CLOSED
    for _ in range(30):
        world.step()
    assert robot.finger_gap() >= 0.008  # on the cup, not closed on nothing
    assert not stage.guard_fired


def test_a_gripper_camera_that_does_not_see_the_hand_pictures_the_scene_without_it(kitchen):
    """Table 1's ablation "without the gripper in the field of view": the hand's links hidden
    from the gripper camera; what lies beyond them in the picture is unchanged."""
    import numpy as np

    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    robot = world.robot
    with_hand = robot.hand_rgbd()[1].astype(float)
    robot.hand_camera_sees_gripper = False
    without = robot.hand_rgbd()[1].astype(float)
    robot.hand_camera_sees_gripper = True
    again = robot.hand_rgbd()[1].astype(float)
    changed = np.abs(with_hand - without) > 5  # mm of depth
    assert 0.01 < changed.mean() < 0.5  # the fingers (part of the picture), not the whole view
    behind = without[changed]
    assert ((behind > with_hand[changed]) | (behind == 0)).all()  # farther than the fingers were, or nothing in range
    assert np.array_equal(again, with_hand)  # shown again afterwards


def test_the_gripper_camera_takes_the_loops_pictures_at_the_weights_field_of_view(kitchen):
    """hand_rgbd(size, fov): the small camera widened for a grasp's weights, back at the
    camera's own field for the next picture that names none (the press's), the same picture as
    before; 128: the main camera, its field restored for its other users."""
    import numpy as np

    from sim.env.agent import HAND_CAMERA, HAND_CAMERA_FOV, HAND_CAMERA_SMALL, hand_camera_uid
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    robot = world.robot
    sensors = kitchen._sensors
    narrow = robot.hand_rgbd()[1].astype(float)
    wide = robot.hand_rgbd(64, 1.3)[1].astype(float)
    assert sensors[HAND_CAMERA_SMALL].camera.fovy == pytest.approx(1.3)
    assert np.abs(wide - narrow).mean() > 1.0
    assert np.array_equal(robot.hand_rgbd()[1].astype(float), narrow)
    assert sensors[HAND_CAMERA_SMALL].camera.fovy == pytest.approx(HAND_CAMERA_FOV)
    assert robot.hand_rgbd(128, 1.3)[0].shape == (128, 128, 3)
    assert sensors[HAND_CAMERA].camera.fovy == pytest.approx(HAND_CAMERA_FOV)
    assert hand_camera_uid(64) == HAND_CAMERA_SMALL and hand_camera_uid(128) == HAND_CAMERA
    with pytest.raises(ValueError, match="no gripper camera renders 96x96"):
        hand_camera_uid(96)


def test_the_shipped_pen_weights_bring_the_hand_over_the_pen_with_the_fingers_across_it():
    """The pen's top grasp (the Table 1 trial, two attempts in the kitchen of seed 5, the camera
    calibrated): the hand's up axis lies along the pen (the fingers close across it) and the loop
    ends with the pads within 5 mm of the pen's grasp point across the approach."""
    pytest.importorskip("torch")
    from sim.trials.grasp import grasp_trial

    record = grasp_trial(5, "full", "calibrated", target="pen", attempts=2)
    assert record["success"], record
    assert all(a["distance_mm"] < 5.0 and a["stop"] == "contact" for a in record["attempts"]), record["attempts"]


def test_the_pen_s_approach_frame_lies_along_the_pen(kitchen):
    """The end-to-end frame of the pen (data and scoring): down, its up axis along the pen's
    long axis (the capsule's x), the sign away from the base."""
    import numpy as np
    import sapien

    from sim.end_to_end.targets import spec

    s = spec(kitchen, "pen", base=(0.0, 0.3, 1.57))
    q = kitchen.objects["pen"].pose.q[0].cpu().numpy().astype(float)
    axis = sapien.Pose(q=q.tolist()).to_transformation_matrix()[:3, 0]
    assert np.allclose(s.frame.forward, [0.0, 0.0, -1.0])
    assert abs(float(s.frame.up @ axis)) > 0.999
    assert float(s.frame.up[:2] @ (s.point[:2] - [0.0, 0.3])) >= 0.0
