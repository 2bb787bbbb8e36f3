"""KejiaFetch: ManiSkill's Fetch with an absolute, stiff torso/head, a tuck pose and KeJia's cameras.

Differences from the stock ``fetch`` agent (see shared/FACTS.md for the measurements behind them):

* The body controller (head pan, head tilt, torso lift) takes *absolute* joint targets and is
  stiff. The stock one integrates normalised deltas, so under contact the torso sinks and never
  recovers.
* The ``tuck`` keyframe folds the arm low at the robot's side, leaving the head camera's view of
  the table clear (the stock ``rest`` pose raises the arm in front of it).
* ``head``: an RGB-D camera on ``head_camera_link`` with a Kinect-like field of view.
* ``hand``: a gripper camera behind and above the palm, tilted down so both fingers and what
  lies between them are in view, with a narrow field of view so that a 1 cm button seen from
  about 15 cm spans many pixels (the paper's macro camera); 128x128. ``hand_small``: the same
  camera at 64x64 (the end-to-end layer's input size).

Action (``pd_joint_pos``, 13-D): arm 7 absolute joint positions, gripper 1 (normalised: -1
closed .. 1 open), body 3 absolute (head pan, head tilt, torso lift), base 2 (forward speed m/s,
yaw rate rad/s). ``pd_joint_delta_pos`` is the same with arm deltas (normalised, 0.1 rad).
SAPIEN's joint order (``robot.get_qpos()``): x, y, yaw, torso, head_pan, shoulder_pan,
head_tilt, shoulder_lift, upperarm_roll, elbow_flex, forearm_roll, wrist_flex, wrist_roll,
r_finger, l_finger.
"""

from __future__ import annotations

from copy import deepcopy

import numpy as np
import sapien
from mani_skill.agents.base_agent import Keyframe
from mani_skill.agents.controllers import (
    PDBaseForwardVelControllerConfig,
    PDJointPosControllerConfig,
    PDJointPosMimicControllerConfig,
)
from mani_skill.agents.registration import register_agent
from mani_skill.agents.robots.fetch import Fetch
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils

# indices into the 15-D qpos (SAPIEN's order)
Q_BASE = [0, 1, 2]
Q_TORSO = 3
Q_HEAD = [4, 6]  # pan, tilt
Q_ARM = [5, 7, 8, 9, 10, 11, 12]
Q_FINGERS = [13, 14]

#: the arm folded low beside the body (Fetch's own tuck pose), URDF order
TUCK_ARM = np.array([1.32, 1.40, -0.20, 1.72, 0.0, 1.66, 0.0])
TUCK_ARM.setflags(write=False)  # (a planner once moved its roll joints a turn in place: every later episode began there)
TUCK_TORSO = 0.20
TUCK_HEAD = (0.0, 0.70)  # pan, tilt: looking down at a table in front


#: the base's velocity drives (N s/m, N): stiff enough that the arm's swing and a hand that meets
#: the counter do not slide the base sideways, as Fetch's wheels do not (1000/500 let it slide 7 cm
#: while the arm swung a cup over the counter)
BASE_DAMPING, BASE_FORCE = 2.0e4, 5.0e3


def qpos_from(arm=TUCK_ARM, torso=TUCK_TORSO, head=TUCK_HEAD, fingers=0.04, base=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A full 15-D qpos in SAPIEN's order from its parts."""
    q = np.zeros(15)
    q[Q_BASE] = base
    q[Q_TORSO] = torso
    q[Q_HEAD] = head
    q[Q_ARM] = arm
    q[Q_FINGERS] = fingers
    return q


HEAD_CAMERA = "head"
HAND_CAMERA = "hand"
#: a second gripper camera on the same mount at the end-to-end layer's 64x64 (rendering it is
#: cheaper than rendering the 128x128 one and shrinking the picture); it follows the main one's
#: mount, offsets and knocks included (:meth:`sim.world.SapienWorld.hand_image`)
HAND_CAMERA_SMALL = "hand_small"
HAND_SMALL_SIZE = 64
HAND_SIZE = 128  # the main gripper camera's picture (pixels a side)


def hand_camera_uid(size: int) -> str:
    """The gripper camera that renders an end-to-end picture of ``size`` pixels a side: the
    small one at 64, the main one at 128 (the same mount and field of view: twice the detail)."""
    cameras = {HAND_SMALL_SIZE: HAND_CAMERA_SMALL, HAND_SIZE: HAND_CAMERA}
    if int(size) not in cameras:
        raise ValueError(f"no gripper camera renders {size}x{size} pictures (sizes: {', '.join(map(str, cameras))})")
    return cameras[int(size)]


# mount of the hand camera on gripper_link (x forward along the fingers, z up)
HAND_CAMERA_POS = (-0.08, 0.0, 0.10)
HAND_CAMERA_PITCH = 0.60  # rad, looking down past the palm at the finger tips
HAND_CAMERA_FOV = 0.80  # rad (vertical); the stock one is 2 rad
HEAD_CAMERA_FOV = 0.85  # rad (vertical), about a Kinect's 45 deg


def hand_camera_pose() -> sapien.Pose:
    half = HAND_CAMERA_PITCH / 2  # rotation about +y by +pitch turns the view (x) down
    return sapien.Pose(p=list(HAND_CAMERA_POS), q=[np.cos(half), 0.0, np.sin(half), 0.0])


@register_agent()
class KejiaFetch(Fetch):
    uid = "kejia_fetch"

    keyframes = dict(tuck=Keyframe(pose=sapien.Pose(), qpos=qpos_from()))

    head_stiffness = 2e4
    head_damping = 1.5e3
    torso_stiffness = 1e6
    torso_damping = 2e4

    @property
    def _sensor_configs(self):
        return [
            CameraConfig(
                uid=HEAD_CAMERA,
                pose=sapien.Pose(),
                width=320,
                height=240,
                fov=HEAD_CAMERA_FOV,
                near=0.05,
                far=20.0,
                entity_uid="head_camera_link",
            ),
            CameraConfig(
                uid=HAND_CAMERA,
                pose=hand_camera_pose(),
                width=HAND_SIZE,
                height=HAND_SIZE,
                fov=HAND_CAMERA_FOV,
                near=0.01,
                far=5.0,
                entity_uid="gripper_link",
            ),
            CameraConfig(
                uid=HAND_CAMERA_SMALL,
                pose=hand_camera_pose(),
                width=HAND_SMALL_SIZE,
                height=HAND_SMALL_SIZE,
                fov=HAND_CAMERA_FOV,
                near=0.01,
                far=5.0,
                entity_uid="gripper_link",
            ),
        ]

    @property
    def _controller_configs(self):
        arm_abs = PDJointPosControllerConfig(
            self.arm_joint_names, None, None, self.arm_stiffness, self.arm_damping, self.arm_force_limit,
            normalize_action=False,
        )
        arm_delta = PDJointPosControllerConfig(
            self.arm_joint_names, -0.1, 0.1, self.arm_stiffness, self.arm_damping, self.arm_force_limit,
            use_delta=True,
        )
        gripper = PDJointPosMimicControllerConfig(
            self.gripper_joint_names, -0.01, 0.05, self.gripper_stiffness, self.gripper_damping,
            self.gripper_force_limit, mimic={"r_gripper_finger_joint": {"joint": "l_gripper_finger_joint"}},
        )
        # body_joint_names = head_pan, head_tilt, torso_lift: absolute and stiff
        body = PDJointPosControllerConfig(
            self.body_joint_names, None, None,
            [self.head_stiffness, self.head_stiffness, self.torso_stiffness],
            [self.head_damping, self.head_damping, self.torso_damping],
            [1e3, 1e3, 1e5],
            normalize_action=False,
        )
        base = PDBaseForwardVelControllerConfig(
            self.base_joint_names, lower=[-1, -3.14], upper=[1, 3.14], damping=BASE_DAMPING, force_limit=BASE_FORCE
        )
        configs = dict(
            pd_joint_pos=dict(arm=arm_abs, gripper=gripper, body=body, base=base),
            pd_joint_delta_pos=dict(arm=arm_delta, gripper=deepcopy(gripper), body=deepcopy(body), base=deepcopy(base)),
        )
        return deepcopy(configs)

    def _after_init(self):
        super()._after_init()
        self.gripper_link = sapien_utils.get_obj_by_name(self.robot.get_links(), "gripper_link")
