"""The approach closed on a marker on the gripper (Table 2's closed-loop baseline).

Like :class:`~sim.skills.primitives.Approach` (the hand along the button's axis until the arm
meets resistance), but every control step the head camera looks for the marker
(:class:`~sim.robot.marker.GripperMarker`): the finger tips' error to where they should be
now, taken in the camera's own frame (a knocked camera's extrinsic error cancels out of it)
and brought to the world by the calibrated extrinsic, corrects the commanded pose across the
axis (along it, the contact ends the move). It first holds in front of the button until the
tips are within :attr:`aligned` of the axis (or :attr:`align_s` has passed); a marker hidden
from the camera (by the arm itself) leaves the last correction as it was.
"""

from __future__ import annotations

import numpy as np
import sapien

from sim.skills.primitives import Approach


class MarkerApproach(Approach):
    gain = 0.4  # of the error corrected per sighting
    step_limit = 0.004  # m the correction may change per control step
    aligned = 0.002  # m across the axis before the approach goes on
    align_s = 3.0  # s of aligning at most

    def __init__(self, marker, point, axis, label: str = "", **options) -> None:
        super().__init__(point, axis, label, **options)
        self.marker = marker
        self.correction = np.zeros(3)
        self.sightings = self.misses = 0
        self._aligning: float | None = None  # world time the alignment started
        self._aligned = False

    def pose_at(self, offset: float) -> sapien.Pose:
        pose = super().pose_at(offset)
        return sapien.Pose(p=np.asarray(pose.p, float) + self.correction, q=pose.q)

    def _error(self, skill) -> np.ndarray | None:
        """The tips' error across the axis (world, m) as the head camera sees it, or None."""
        robot = skill.robot
        frame = robot.head_frame()
        rotation = robot.fk(robot.qpos()).to_transformation_matrix()[:3, :3]
        tip = self.marker.tip_in_camera(frame, rotation)
        if tip is None:
            self.misses += 1
            return None
        self.sightings += 1
        R, t = frame.extrinsic[:, :3], frame.extrinsic[:, 3]
        target = R @ (self.point + self.axis * max(self.offset, 0.0)) + t
        error = R.T @ (target - tip)
        return error - self.axis * float(error @ self.axis)

    def advance(self, skill):
        if self.contact is None:
            robot = skill.robot
            error = self._error(skill)
            if error is not None:
                self.correction += np.clip(self.gain * error, -self.step_limit, self.step_limit)
            if not self._aligned:
                if self._aligning is None:
                    self._aligning = robot.time
                near = error is not None and np.linalg.norm(error) <= self.aligned
                if near or robot.time - self._aligning >= self.align_s:
                    self._aligned = True
                else:  # hold in front of the button, corrected
                    if not self.command(robot):
                        return "lost IK aligning on the marker"
                    skill.feedback = (f"{skill.action}: aligning on the marker ({1000 * np.linalg.norm(error):.1f} mm)"
                                      if error is not None else f"{skill.action}: the marker is out of sight")
                    return False
        return super().advance(skill)
