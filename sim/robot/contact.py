"""Contact felt on every physics step: the arm's drives pushing beyond what the motion needs.

The paper's robot feels a collision as "excessive joint current". Here a drive's effort is its
PD law, stiffness x (target - position) - damping x velocity (clipped at the force limit), so the
drive error ``target - position`` is the effort over the stiffness. A motion commanded at the
controllers' speed limit lags its target by the damping's share and the step of target since the
last control step, and more where the drive saturates: a long fast move, a reversal of a joint
along a path (the shoulder lagged 0.25 rad while it swung at 0.87 rad/s, tucking after put_in).
What the motion does not explain is an error beyond the limit on a joint that has (nearly)
stopped: a blocked arm's error grows on every physics step while its target goes on and the
joint stands still.

:class:`ContactSense` reads the drive error after every physics step (the env's
``_after_simulation_step``, :meth:`sim.env.kitchen.KejiaKitchenEnv.substep_hooks`) while a skill
has armed it for the control step (:meth:`arm`, with the error it expects at most). A step
beyond it is felt (:attr:`felt`): the drives are held where the joints are for the rest of the
control step, and the robot's controllers stop there (:meth:`sim.robot.robot.Robot.actuate`), so
the arm does not go on pushing for the rest of the tick before the skill decides what to do.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim.robot.controllers import Controllers, wrap


@dataclass(frozen=True)
class Felt:
    """A contact felt: in which control step (``tick``) and physics step of it, on which arm
    joint (0-6, URDF order), with how much drive error (rad; the effort is this x stiffness)."""

    tick: int
    substep: int
    joint: int
    error: float


class ContactSense:
    """Feels the arm's drive errors after every physics step while armed.

    Args:
        read: () -> (joint positions, drive targets, joint velocities) of the 7 arm joints (rad,
            rad/s), the drives' truth.
        hold: (positions) -> None: set the arm's drive targets (to hold the joints where they are).
    """

    #: a joint moving faster than this share of the commanded speed is not blocked, whatever its lag
    moving_share = 0.5

    def __init__(self, read: Callable[[], tuple[np.ndarray, np.ndarray]], hold: Callable[[np.ndarray], None]) -> None:
        self._read = read
        self._hold = hold
        self.limit: float | None = None
        self.speed: float | None = None
        self.felt: Felt | None = None
        self.tick = 0  # the control step now being simulated
        self._substep = 0
        self.peak = 0.0  # the largest drive error of the last armed control step

    def arm(self, limit: float | None, speed: float | None = None) -> None:
        """Feel the next control step for a drive error beyond ``limit`` rad (None: do not) on
        a joint moving slower than :attr:`moving_share` of ``speed`` rad/s (the controllers'
        speed limit; None: on any joint)."""
        self.limit, self.speed = limit, speed

    def begin(self, tick: int) -> None:
        """A control step begins (the robot's): its physics steps count from 1."""
        self.tick, self._substep, self.peak = tick, 0, 0.0

    def end(self) -> None:
        """The control step is over: the sense disarms (a skill arms it for each step it wants felt)."""
        self.limit = None

    def substep(self) -> None:
        """After one physics step: read the drive errors; beyond the limit, felt, and held there."""
        self._substep += 1
        if self.limit is None or self.felt_in(self.tick):
            return
        q, target, qd = self._read()
        err = np.asarray(target, float) - np.asarray(q, float)
        for j in Controllers.CONTINUOUS:
            err[j] = wrap(float(err[j]))
        self.peak = max(self.peak, float(np.abs(err).max()))
        beyond = np.abs(err) > self.limit
        if self.speed is not None:
            beyond &= np.abs(np.asarray(qd, float)) < self.moving_share * self.speed
        if beyond.any():
            j = int(np.argmax(np.where(beyond, np.abs(err), -1.0)))
            self.felt = Felt(self.tick, self._substep, j, float(err[j]))
            self._hold(np.asarray(q, float))

    def felt_in(self, tick: int) -> bool:
        """Whether a contact was felt during control step ``tick``."""
        return self.felt is not None and self.felt.tick == tick
