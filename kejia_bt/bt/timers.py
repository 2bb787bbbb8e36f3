"""Timers on the world's clock (py_trees' own Timeout reads the wall clock)."""

from __future__ import annotations

import py_trees
from py_trees.common import Status


class WorldTimeout(py_trees.decorators.Decorator):
    """Fail the child if it runs longer than ``duration`` seconds of world time.

    Needs ``setup(world=...)``: the world whose ``time`` it reads.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration: float) -> None:
        super().__init__(name=name, child=child)
        self.duration = float(duration)
        self.world = None
        self.started = 0.0

    def setup(self, **kwargs) -> None:
        self.world = kwargs.get("world", self.world)

    def initialise(self) -> None:
        self.started = self.world.time if self.world else 0.0

    def update(self) -> Status:
        elapsed = (self.world.time if self.world else 0.0) - self.started
        if self.decorated.status == Status.RUNNING and elapsed >= self.duration:
            self.feedback_message = f"timed out after {elapsed:.1f} s (world time)"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        self.feedback_message = f"{elapsed:.1f}/{self.duration:.1f} s"
        return self.decorated.status
