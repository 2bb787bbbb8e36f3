"""Gripper poses the arm skills are made of: looking along a direction, tilted side grasps, the carry pose."""

from __future__ import annotations

import math

import numpy as np
import sapien

from sim.robot.kinematics import look_pose

GRASP_OFFSET = 0.02  # m from gripper_link's origin forward to the middle of the finger pads
SIDE_PITCH = 0.35  # rad: side grasps tilt the hand down so the wrist clears the surface
#: gripper position in the base frame while carrying (x ahead, y left, z up; torso 0.3): to the
#: right, out of the head camera's line to what is ahead (carried straight ahead, the cup hid the
#: oven's front: its door was fitted 52 degrees open when shut)
CARRY = (0.60, -0.25, 0.95)
OPEN, CLOSED = 0.05, -0.01  # finger targets: wide open, squeezing

__all__ = ["ASIDE", "CARRY", "CLOSED", "GRASP_OFFSET", "OPEN", "SIDE_PITCH", "aside_pose", "carry_pose", "heading",
           "lerp_pose", "look_pose", "moved", "pitched", "rotation_of", "top_grasp_up"]


def heading(yaw: float) -> np.ndarray:
    """The horizontal unit vector at ``yaw``."""
    return np.array([math.cos(yaw), math.sin(yaw), 0.0])


def pitched(a: np.ndarray, pitch: float) -> np.ndarray:
    """The horizontal direction ``a`` tilted down by ``pitch``."""
    return np.array([a[0] * math.cos(pitch), a[1] * math.cos(pitch), -math.sin(pitch)])


def top_grasp_up(heading_: np.ndarray, long_axis=None) -> np.ndarray:
    """The hand's up axis (the gripper camera's side) for a top grasp: along the object's
    horizontal long axis (the fingers close across it), the sign nearer ``heading_`` (the hand's
    top away from the robot, as it reaches); ``heading_`` itself when the axis is unknown or
    (nearly) vertical."""
    a = np.asarray(heading_, float)
    if long_axis is None:
        return a
    axis = np.array([float(long_axis[0]), float(long_axis[1]), 0.0])
    n = float(np.linalg.norm(axis))
    if n < 0.5:  # (standing up: no horizontal axis to close across)
        return a
    axis /= n
    return axis if float(axis @ a) >= 0.0 else -axis


def moved(pose: sapien.Pose, by) -> sapien.Pose:
    """``pose`` translated by ``by`` (world frame), same orientation."""
    return sapien.Pose(p=(np.asarray(pose.p) + np.asarray(by, float)).tolist(), q=pose.q)


def rotation_of(pose: sapien.Pose) -> np.ndarray:
    return pose.to_transformation_matrix()[:3, :3]


def lerp_pose(a: sapien.Pose, b: sapien.Pose, s: float) -> sapien.Pose:
    """The pose a fraction ``s`` of the way from ``a`` to ``b`` (normalised quaternion blend)."""
    qa, qb = np.asarray(a.q, float), np.asarray(b.q, float)
    if np.dot(qa, qb) < 0:
        qb = -qb
    q = (1 - s) * qa + s * qb
    q /= np.linalg.norm(q)
    return sapien.Pose(p=((1 - s) * np.asarray(a.p) + s * np.asarray(b.p)).tolist(), q=q.tolist())


#: where the hand holds an object out of the head camera's view (ahead, to the side, up), base frame
ASIDE = (0.25, 0.45, 0.95)


def aside_pose(base_pose: tuple[float, float, float], side: float) -> sapien.Pose:
    """Where the hand holds an object beside the robot (``side`` > 0: on its left, else its
    right), out of the head camera's view ahead, tilted as grasped (the object upright)."""
    ahead, left, up = ASIDE
    return _held_at(base_pose, ahead, left if side > 0 else -left, up)


def carry_pose(base_pose: tuple[float, float, float]) -> sapien.Pose:
    """Where the hand holds an object while carrying it, for the base at ``base_pose`` (x, y, yaw):
    ahead of the robot, tilted as grasped (the object upright)."""
    return _held_at(base_pose, *CARRY)


def _held_at(base_pose: tuple[float, float, float], ahead: float, left: float, up: float) -> sapien.Pose:
    """The hand ``ahead``, ``left`` and ``up`` of the base at ``base_pose`` (its frame), tilted as grasped."""
    x, y, yaw = base_pose
    f = heading(yaw)
    side = np.array([-f[1], f[0], 0.0])
    p = np.array([x, y, 0.0]) + f * ahead + side * left + np.array([0, 0, up])
    return look_pose(p, pitched(f, SIDE_PITCH))
