"""A head camera placed by hand for the belief's tests (no simulator): a pinhole, its picture
blank, the depth at 1 m everywhere (nothing nearer hides anything beyond it, see ``depth``)."""

from __future__ import annotations

import math

import numpy as np

from sim.perception import Frame

W, H = 320, 240


def camera(x, y, z, yaw_deg, pitch_deg=25.0, depth=None) -> Frame:
    """A camera at (x, y, z) looking along ``yaw_deg``, tilted down by ``pitch_deg``, a 60
    degree horizontal field of view; ``depth`` (m) everywhere (default 0: no return)."""
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_deg)
    forward = np.array([math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), -math.sin(pitch)])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    down = np.cross(forward, right)
    R = np.stack([right, down, forward])
    f = W / 2 / math.tan(math.radians(60) / 2)
    K = np.array([[f, 0.0, W / 2], [0.0, f, H / 2], [0.0, 0.0, 1.0]])
    return Frame(rgb=np.zeros((H, W, 3), np.uint8), depth=np.full((H, W), 0.0 if depth is None else depth, np.float32),
                 intrinsic=K, extrinsic=np.hstack([R, (-R @ np.array([x, y, z]))[:, None]]))


def aim(camera_xyz, target_xyz) -> tuple[float, float]:
    """The yaw and pitch (degrees) that look from ``camera_xyz`` at ``target_xyz``."""
    (x, y, z), (tx, ty, tz) = camera_xyz, target_xyz
    return math.degrees(math.atan2(ty - y, tx - x)), math.degrees(math.atan2(z - tz, math.hypot(tx - x, ty - y)))
