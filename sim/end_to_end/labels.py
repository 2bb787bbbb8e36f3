"""The five moves of the end-to-end layer and the rule that labels a picture with one.

The paper's network outputs a 5-D vector ``[go, up, down, left, right]`` (Section 6.2). Each
move is a small step of the gripper in the *approach frame* of the target: ``go`` along the
approach direction (towards the target), ``up``/``down`` along the frame's up axis, ``left``/
``right`` along its left axis (left = up x forward: to the left seen from behind the gripper).

The labelling rule (the simulator plays the paper's motion-capture system: the poses are known):
the error ``e`` is the target point minus the point the gripper works with (the closed finger
tips for a press, the point between the pads for a grasp), expressed in the approach frame.
While the sideways error (up/left) is within ``tolerance``, the move that reduces the error is
``go``; otherwise it is the sideways move along the axis with the larger error, towards the
target. The rule is a pure function of poses (tests use hand-made ones).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MOVES = ("go", "up", "down", "left", "right")
GO, UP, DOWN, LEFT, RIGHT = range(5)
TOLERANCE = 0.0025  # m of sideways error within which the move is "go"


@dataclass(frozen=True)
class ApproachFrame:
    """Orthonormal axes of a target's approach: ``forward`` (towards the target), ``up``, ``left``."""

    forward: np.ndarray
    up: np.ndarray
    left: np.ndarray

    @staticmethod
    def of(forward, up_hint=(0.0, 0.0, 1.0)) -> ApproachFrame:
        """The frame whose forward axis is ``forward`` and whose up axis is ``up_hint`` made
        orthogonal to it (a vertical approach needs a horizontal hint)."""
        f = np.asarray(forward, float)
        f = f / np.linalg.norm(f)
        u = np.asarray(up_hint, float)
        u = u - f * float(u @ f)
        n = np.linalg.norm(u)
        if n < 1e-6:
            raise ValueError("the up hint is parallel to the approach direction")
        u = u / n
        return ApproachFrame(f, u, np.cross(u, f))

    def matrix(self) -> np.ndarray:
        """Rows: forward, up, left (world -> frame)."""
        return np.stack([self.forward, self.up, self.left])

    def step(self, move: int, size: float) -> np.ndarray:
        """The world displacement of ``move`` by ``size`` metres."""
        return {GO: self.forward, UP: self.up, DOWN: -self.up, LEFT: self.left, RIGHT: -self.left}[int(move)] * size


def error_in_frame(tool, target, frame: ApproachFrame) -> np.ndarray:
    """``target - tool`` as (forward, up, left) components; ``tool``/``target`` (3,) or (N, 3)."""
    return (np.asarray(target, float) - np.asarray(tool, float)) @ frame.matrix().T


def label(error, tolerance: float = TOLERANCE) -> np.ndarray | int:
    """The move that reduces an error (forward, up, left) (one (3,) or many (N, 3)): ``go`` when
    the sideways error is within ``tolerance``, else towards the target along the axis with the
    larger sideways error (up/down or left/right)."""
    e = np.asarray(error, float)
    single = e.ndim == 1
    e = np.atleast_2d(e)
    up, left = e[:, 1], e[:, 2]
    vertical = np.abs(up) >= np.abs(left)
    out = np.where(vertical, np.where(up > 0, UP, DOWN), np.where(left > 0, LEFT, RIGHT))
    out = np.where(np.maximum(np.abs(up), np.abs(left)) <= tolerance, GO, out).astype(np.int64)
    return int(out[0]) if single else out


def one_hot(moves, n: int = len(MOVES)) -> np.ndarray:
    m = np.atleast_1d(np.asarray(moves, np.int64))
    out = np.zeros((len(m), n), np.float32)
    out[np.arange(len(m)), m] = 1.0
    return out
