"""A joint space free everywhere but a slab the straight move from START to GOAL crosses (the
motion planner's determinism tests; optionally slow, standing for a busy CPU)."""

from __future__ import annotations

import time

import numpy as np

START = np.array([-0.8, 0.0, 0.0, 0.5, 0.0, 0.5, 0.0])
GOAL = np.array([0.8, 0.0, 0.0, 0.5, 0.0, 0.5, 0.0])


class Slab:
    def __init__(self, slow: float = 0.0) -> None:
        self.slow = slow

    def is_free(self, q) -> bool:
        if self.slow:
            time.sleep(self.slow)
        q = np.asarray(q)
        return not (abs(q[0]) < 0.25 and abs(q[1]) < 0.9)

    def path_free(self, a, b, resolution=0.03, valid=None) -> bool:
        n = max(2, int(np.ceil(np.abs(b - a).max() / resolution)) + 1)
        check = valid or self.is_free
        return all(check(a + (b - a) * t) for t in np.linspace(0.0, 1.0, n))
