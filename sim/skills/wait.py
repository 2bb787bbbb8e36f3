"""``wait(V)``: watch the oven's display until it stops heating."""

from __future__ import annotations

from kejia_bt.skills.base import SkillStatus
from sim.skills.base import SimSkill


class Wait(SimSkill):
    """``wait(V)``: look at the oven and watch its display (every ``look_every`` ticks) until it
    stops heating; fails if the display is out of view or still heating after ``timeout``."""

    name = "wait"
    timeout = 120.0
    look_every = 10  # ticks between looks at the display

    max_misses = 5  # looks in a row without the display (the arm passing in front, a bad frame) before it fails

    def on_start(self) -> None:
        self.ticks = 0
        self.misses = 0
        self.phase = "watch"
        self.robot.look_at(self.kitchen.oven_look_point(self.belief.oven))

    def on_step(self) -> SkillStatus:
        self.ticks += 1
        if self.overdue():
            return self.fail(f"wait: still heating after {self.timeout:.0f} s")
        if self.ticks % self.look_every:
            return SkillStatus.RUNNING
        state = self.belief.look()
        oven = self.belief.last_percept.oven if self.belief.last_percept else None
        if oven is None or oven.display is None:
            self.misses += 1
            if self.misses >= self.max_misses:
                return self.fail(f"wait: the oven's display is not in view ({self.misses} looks in a row)")
            self.robot.look_at(self.kitchen.oven_look_point(self.belief.oven))  # (point the head again)
            return SkillStatus.RUNNING
        self.misses = 0
        self.feedback = f"waiting: display {oven.display}, {self.robot.time - self.started:.1f} s"
        if not state.holds(f"heating({self.args[0]})"):
            return SkillStatus.SUCCESS
        return SkillStatus.RUNNING
