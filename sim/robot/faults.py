"""Hardware faults of the simulated robot: what makes its model of itself wrong.

The paper's robot lives with "slight looseness and misalignment on hardware, especially on the
structure of the robot's arm and the pre-calibrated position of sensors" (Section 3). Here
those are a state between the robot's software and the simulated body:

* **joint offsets** (a calibration error of the arm model): a joint's encoder reads ``offset``
  less than the joint's true angle, so the joint settles at ``target + offset`` while the robot
  believes it is at ``target``;
* **backlash** (gear clearance): the joint's output follows the motor only once the motor has
  taken up the clearance, so after a reversal the output lags by up to half of it; the encoder
  sits on the motor side and does not see the lag;
* **camera turns** (a knocked camera): the camera's mount turns, but the robot keeps computing
  with the calibrated extrinsic, so everything it sees is displaced;
* **sensor noise**: Gaussian noise on depth (metres), colour (0-255 units) and laser ranges.

:class:`Faults` applies them: :meth:`command` turns the arm targets the controllers want into
what the joints' drives receive, :meth:`sense` turns the true arm joint angles into what the
encoders report, :meth:`frame` and :meth:`scan` turn true sensor readings into what the robot
gets. With no fault set each is the identity.
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: the arm's joints in ``Q_ARM`` order (sim.env.agent)
ARM_JOINTS = ("shoulder_pan", "shoulder_lift", "upperarm_roll", "elbow_flex", "forearm_roll", "wrist_flex", "wrist_roll")

# SAPIEN's camera frame (x forward, y left, z up) -> OpenCV's (x right, y down, z forward)
_SAPIEN_TO_CV = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def joint_index(name: str) -> int:
    """Index of an arm joint in ``Q_ARM`` order; accepts ``"shoulder_pan"`` or ``"shoulder_pan_joint"``."""
    base = name.removesuffix("_joint")
    if base not in ARM_JOINTS:
        from kejia_bt.errors import KejiaError, close_matches

        raise KejiaError(f"no arm joint {name!r}{close_matches(base, ARM_JOINTS)} (joints: {', '.join(ARM_JOINTS)})")
    return ARM_JOINTS.index(base)


def rotation(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """Rotation matrix about x (roll), then y (pitch), then z (yaw), radians: ``Rz @ Ry @ Rx``."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclasses.dataclass
class Faults:
    """The robot's hardware faults now (all zero: a perfectly calibrated robot)."""

    arm_offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(len(ARM_JOINTS)))
    backlash: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(len(ARM_JOINTS)))
    #: camera uid -> rotation (3x3, in the camera's SAPIEN frame) of the mount since calibration
    camera_turn: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    depth_noise: float = 0.0  # m, standard deviation
    rgb_noise: float = 0.0  # 0-255 units
    laser_noise: float = 0.0  # m
    gripper_jammed: bool = False  # the fingers stay open whatever is commanded
    seed: int = 0

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self._motor: np.ndarray | None = None  # motor side of each gear (what the encoder reads)
        self._output: np.ndarray | None = None  # output side (what the drive target becomes)

    # ---- the arm --------------------------------------------------------------------------------
    def command(self, target: np.ndarray) -> np.ndarray:
        """The drive targets that the arm's joint ``target`` (what the robot wants) become."""
        target = np.asarray(target, float)
        self._motor = target.copy()
        if self._output is None:
            self._output = target.copy()
        half = self.backlash / 2
        # the output moves only when the motor pushes it from one side of the clearance
        self._output = np.clip(self._output, target - half, target + half)
        return self._output + self.arm_offset

    def sense(self, q_true: np.ndarray) -> np.ndarray:
        """What the arm's encoders report for the true joint angles ``q_true``."""
        q = np.asarray(q_true, float) - self.arm_offset
        if self._motor is not None and self._output is not None:
            q = q + (self._motor - self._output)
        return q

    def turn_arm(self, shift: np.ndarray) -> None:
        """The joints' coordinates were shifted by whole turns (:meth:`sim.robot.robot.Robot._unwind`):
        both sides of each gear go with them."""
        if self._motor is not None:
            self._motor = self._motor + shift
        if self._output is not None:
            self._output = self._output + shift

    def reset_arm(self, q_true: np.ndarray) -> None:
        """Forget the gears' history (the arm is at ``q_true`` with no lag)."""
        self._motor = self._output = np.asarray(q_true, float) - self.arm_offset

    @property
    def arm_faulty(self) -> bool:
        return bool(np.any(self.arm_offset) or np.any(self.backlash))

    # ---- the senses -------------------------------------------------------------------------------
    def turn_camera(self, uid: str, turn: np.ndarray) -> None:
        self.camera_turn[uid] = turn @ self.camera_turn.get(uid, np.eye(3))

    def believed_extrinsic(self, uid: str, extrinsic: np.ndarray) -> np.ndarray:
        """The calibrated (3x4, OpenCV) extrinsic the robot computes with, from the true one.

        With the camera's true pose ``T = T_cal R`` (``R`` the turn in the camera's frame), the
        robot's is ``T_cal = T R^-1``, so its extrinsic ``C T_cal^-1 = (C R C^-1) C T^-1``.
        """
        turn = self.camera_turn.get(uid)
        if turn is None:
            return extrinsic
        correction = _SAPIEN_TO_CV @ turn @ _SAPIEN_TO_CV.T
        return correction @ np.asarray(extrinsic, float)

    def frame(self, uid: str, frame):
        """The head frame the robot gets: its calibrated extrinsic, noisy depth and colour."""
        if uid not in self.camera_turn and not self.depth_noise and not self.rgb_noise:
            return frame
        rgb, depth = frame.rgb, frame.depth
        if self.rgb_noise:
            noisy = rgb.astype(np.float32) + self.rng.normal(0.0, self.rgb_noise, rgb.shape).astype(np.float32)
            rgb = np.clip(noisy, 0, 255).astype(np.uint8)
        if self.depth_noise:
            valid = depth > 0
            depth = depth + self.rng.normal(0.0, self.depth_noise, depth.shape).astype(np.float32) * valid
            depth = np.where(valid, np.maximum(depth, 1e-3), 0.0).astype(np.float32)
        return dataclasses.replace(frame, rgb=rgb, depth=depth, extrinsic=self.believed_extrinsic(uid, frame.extrinsic))

    def image(self, rgb: np.ndarray) -> np.ndarray:
        """A colour image with the colour noise (the gripper camera)."""
        if not self.rgb_noise:
            return rgb
        noisy = rgb.astype(np.float32) + self.rng.normal(0.0, self.rgb_noise, rgb.shape).astype(np.float32)
        return np.clip(noisy, 0, 255).astype(np.uint8)

    def scan(self, scan):
        """A laser sweep with range noise (no returns stay none)."""
        if not self.laser_noise:
            return scan
        ranges = np.asarray(scan.ranges, float)
        finite = np.isfinite(ranges)
        noisy = np.where(finite, ranges + self.rng.normal(0.0, self.laser_noise, ranges.shape), ranges)
        return dataclasses.replace(scan, ranges=noisy)
