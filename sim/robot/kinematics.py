"""Arm inverse kinematics for KejiaFetch with SAPIEN's pinocchio model.

SAPIEN's ``compute_inverse_kinematics`` ignores joint limits and angle wrapping (shared/FACTS.md),
so :func:`solve_ik` wraps and clips the result, restarts from perturbed seeds, and accepts a
solution only after forward kinematics confirms it.
"""

from __future__ import annotations

import numpy as np
import sapien

from sim.env.agent import Q_ARM, Q_TORSO


class ArmKinematics:
    """IK/FK of the gripper link (``gripper_link``) in the world frame (the robot's root pose is
    the identity; the base's x, y, yaw are the first three joints)."""

    def __init__(self, robot, ee_link: str = "gripper_link"):
        self.robot = robot
        self.physx = robot._objs[0]
        self.model = self.physx.create_pinocchio_model()
        names = [link.name for link in self.physx.links]
        self.ee_index = next(i for i, n in enumerate(names) if n.endswith(ee_link))
        limits = np.array([j.limit[0] if j.limit.size else [-np.inf, np.inf] for j in self.physx.active_joints])
        self.lower, self.upper = limits[:, 0], limits[:, 1]

    def link_index(self, suffix: str) -> int:
        """The pinocchio model's index of the link whose name ends with ``suffix``."""
        return next(i for i, link in enumerate(self.physx.links) if link.name.endswith(suffix))

    def fk(self, qpos) -> sapien.Pose:
        self.model.compute_forward_kinematics(np.asarray(qpos, dtype=np.float64))
        return self.model.get_link_pose(self.ee_index)

    def _legal(self, q: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
        """Clip limited joints; put continuous ones within pi of ``ref`` (no 2 pi jumps that
        would send a position-controlled joint the long way round)."""
        q = q.copy()
        finite = np.isfinite(self.lower)
        wrap = ~finite
        centre = np.zeros_like(q) if ref is None else np.asarray(ref, float)
        q[wrap] = centre[wrap] + (q[wrap] - centre[wrap] + np.pi) % (2 * np.pi) - np.pi
        q[finite] = np.clip(q[finite], self.lower[finite], self.upper[finite])
        return q

    #: arm configurations (URDF order) to start IK from besides the current one: reaching
    #: forward at table/oven height, elbow up; forward and low; to the side
    SEEDS = (
        np.array([0.0, 0.3, 0.0, -1.2, 0.0, 0.9, 0.0]),
        np.array([0.0, -0.3, 0.0, 1.2, 0.0, 0.6, 0.0]),
        np.array([0.5, 0.2, 1.5, 1.2, 0.0, 0.8, 0.0]),
        np.array([-0.5, 0.2, -1.5, 1.2, 0.0, 0.8, 0.0]),
    )

    def _error(self, q, target) -> tuple[float, float]:
        pose = self.fk(q)
        dp = float(np.linalg.norm(pose.p - target.p))
        rel = _qmul(pose.q * np.array([1, -1, -1, -1]), target.q)
        return dp, float(2 * np.arccos(min(1.0, abs(rel[0]))))

    def solve(self, target: sapien.Pose, q_init, use_torso: bool = False, tries: int = 24, pos_tol: float = 0.003,
              rot_tol: float = 0.03, seed: int = 0, max_jump: float | None = None):
        """Arm (and optionally torso) joints putting the gripper at ``target``; None if none found.

        Starts from ``q_init``, then from :attr:`SEEDS`, then from random configurations; each
        result is wrapped and clipped to the joint limits and refined from there (IK that
        ignores limits, projected back, converges inside them), then checked by forward
        kinematics. Returns the full 15-D qpos (the other joints as in ``q_init``), preferring
        the solution closest to ``q_init``. With ``max_jump`` (rad), only solutions within that
        of ``q_init`` in every arm joint count, found from ``q_init`` alone (path following:
        no jump to another branch of the arm's solutions)."""
        q_init = np.asarray(q_init, dtype=np.float64)
        mask = np.zeros(len(q_init), dtype=np.int32)
        mask[Q_ARM] = 1
        if use_torso:
            mask[Q_TORSO] = 1
        starts = [q_init[Q_ARM]] + ([] if max_jump is not None else list(self.SEEDS))
        if max_jump is not None:
            tries = 1

        def arm_starts():  # the random starts drawn only when the ones before them failed
            yield from starts[:tries]
            rng = np.random.default_rng(seed)
            lo = np.where(np.isfinite(self.lower[Q_ARM]), self.lower[Q_ARM], -np.pi)
            hi = np.where(np.isfinite(self.upper[Q_ARM]), self.upper[Q_ARM], np.pi)
            for _ in range(tries - len(starts)):
                yield rng.uniform(lo, hi)

        best, best_cost = None, np.inf
        for arm in arm_starts():
            q = q_init.copy()
            q[Q_ARM] = arm
            for _round in range(3):
                q, _ok, _err = self.model.compute_inverse_kinematics(self.ee_index, target, initial_qpos=q,
                                                                     active_qmask=mask,
                                                                     max_iterations=150 if max_jump is None else 400)
                q = self._legal(np.asarray(q), ref=q_init)
                q[mask == 0] = q_init[mask == 0]
                dp, drot = self._error(q, target)
                if dp <= pos_tol and drot <= rot_tol:
                    break
            else:
                continue
            jump = np.abs(wrap_angles(q[Q_ARM] - q_init[Q_ARM]))
            if max_jump is not None and jump.max() > max_jump:
                continue
            cost = float(jump.sum())
            if cost < best_cost:
                best, best_cost = q, cost
            if best is not None and arm is starts[0]:
                break  # the current configuration's own neighbourhood: take it
            if best is not None:
                break
        return best


def wrap_angles(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def look_pose(position, forward, up=(0.0, 0.0, 1.0)) -> sapien.Pose:
    """A pose at ``position`` whose x axis points along ``forward`` and z axis as near ``up`` as can be."""
    x = np.asarray(forward, float)
    x /= np.linalg.norm(x)
    y = np.cross(np.asarray(up, float), x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, position
    return sapien.Pose(T)


for _seed in ArmKinematics.SEEDS:
    _seed.setflags(write=False)  # (shared by every solve: a caller must copy before changing one)
