"""The closed-loop press on a marker on the gripper (Table 2's baseline): the marker seen by the
head camera puts the finger tips within millimetres of where they are, and with the head camera
knocked 2 degrees off its calibration the press still heats the oven (the camera's error cancels
out of the tip-to-button difference both are seen in)."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.sim


def test_the_marker_press_heats_the_oven_with_the_head_camera_knocked(kitchen):
    import sapien

    from sim.robot.marker import TIP, GripperMarker
    from sim.trials.common import at, run_skill
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    marker = GripperMarker(kitchen)
    try:
        world.robot.marker = marker
        world.people.put_in_oven("cup")
        at(world, "counter")
        errors = []

        def check(skill) -> None:  # the tips by the marker (the true camera) against the simulator's
            if skill.phase == "approach" and len(errors) < 20:
                frame = world.robot.true_head_frame()
                rotation = world.robot.fk(world.robot.qpos()).to_transformation_matrix()[:3, :3]
                tip = marker.tip_in_camera(frame, rotation)
                raw = kitchen.agent.gripper_link.pose.raw_pose[0].cpu().numpy()
                true = (sapien.Pose(p=raw[:3], q=raw[3:]) * sapien.Pose(p=list(TIP))).p
                if tip is not None:
                    R, t = frame.extrinsic[:, :3], frame.extrinsic[:, 3]
                    errors.append(float(np.linalg.norm(R.T @ (tip - t) - true)))

        world.people.turn_camera("head", yaw_deg=2.0, pitch_deg=1.0)
        skill = world.skill("press(button)")
        skill.method = "marker"
        run_skill(world, "press(button)", 60.0, during=check, skill=skill)
        assert bool(kitchen.mechanics.heating[0] or kitchen.mechanics.done[0]), skill.failure
        assert len(errors) >= 10 and np.median(errors) < 0.003, errors
    finally:
        marker.remove()
        world.robot.marker = None
