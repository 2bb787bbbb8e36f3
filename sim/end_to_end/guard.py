"""The confidence guard of the end-to-end layer: when to stop trusting the network.

The paper's Algorithm 3 runs until contact whatever the network says. Here the loop backs off
and hands back to RRT planning with a fresh percept (:meth:`sim.skills.sequence.ArmSkill.hand_back`)
when

* the network is unsure: the margin between its best two moves' probabilities stays below
  ``margin`` for ``unsure_steps`` steps in a row;
* the error stops shrinking: in the last ``stall_steps`` moves none went forward and the
  sideways moves cancel out (the hand oscillates round a target it cannot close on);
* the hand has wandered sideways more than ``wander`` from where the layer took over (the target
  is not where the network thinks: beyond the range it was trained on).

Pure (no torch, no simulator): :meth:`ConfidenceGuard.update` takes the move and its margin and
returns the reason to fire, or None.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from sim.end_to_end.labels import DOWN, GO, LEFT, RIGHT, UP


@dataclass
class ConfidenceGuard:
    margin: float = 0.10
    unsure_steps: int = 8
    stall_steps: int = 30
    wander: float = 0.06  # m sideways from the start
    step: float = 0.002  # m of one sideways move (to measure the wander)
    history: deque = field(default_factory=lambda: deque(maxlen=400))
    unsure: int = 0
    side: np.ndarray = field(default_factory=lambda: np.zeros(2))  # (up, left) moved so far, m

    def update(self, move: int, margin: float) -> str | None:
        self.history.append(int(move))
        self.unsure = self.unsure + 1 if margin < self.margin else 0
        self.side += {UP: (1, 0), DOWN: (-1, 0), LEFT: (0, 1), RIGHT: (0, -1)}.get(int(move), (0, 0))
        if self.unsure >= self.unsure_steps:
            return f"the network is unsure (margin below {self.margin:.2f} for {self.unsure} steps)"
        recent = list(self.history)[-self.stall_steps:]
        if len(recent) == self.stall_steps and GO not in recent:
            up = sum((m == UP) - (m == DOWN) for m in recent)
            left = sum((m == LEFT) - (m == RIGHT) for m in recent)
            if abs(up) <= 2 and abs(left) <= 2:
                return f"the error stops shrinking (no move forward in {self.stall_steps} steps, the sideways ones cancel)"
        if float(np.abs(self.side).max()) * self.step > self.wander:
            return f"the hand wandered {float(np.abs(self.side).max()) * self.step * 100:.0f} cm sideways (beyond the trained range)"
        return None
