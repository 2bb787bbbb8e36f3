"""Running a scenario file in the simulated kitchen: its initial differences, its disturbances when
they are due, its scripted failures while their action runs.

Timing follows :meth:`kejia_bt.worlds.scenario.Scenario.due`: a disturbance at a tick, or during
an action (after some of its ticks, or once the running skill reaches a stage: its ``phase``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from kejia_bt.events import Disturbance as DisturbanceEvent
from kejia_bt.skills.base import Skill
from kejia_bt.worlds.scenario import Scenario
from sim.people.acts import People
from sim.people.scenario import FAILURES, acts_for, fluent_acts


class ScenarioDriver:
    """Acts a scenario out through :class:`~sim.people.acts.People`.

    Args:
        scenario: the scenario (already checked: :func:`sim.people.scenario.check_scenario`).
        people: who act.
        places: the kitchen's places (fluent changes name them).
        listeners: called with each :class:`kejia_bt.events.Disturbance` (the world's list).
    """

    def __init__(self, scenario: Scenario, people: People, places, listeners: list[Callable]) -> None:
        self.scenario = scenario
        self.people = people
        self.robot = people.robot
        self.places = places
        self.listeners = listeners
        self._running_ticks: dict[int, int] = {}
        self._undo_failure: Callable[[], None] | None = None

    def set_up(self) -> None:
        """The ``[initial]`` differences, set up before the robot looks (no hand: set directly)."""
        for act, params in fluent_acts(self.scenario.initial_add, self.scenario.initial_remove, self.places):
            if act in ("open_door", "close_door"):
                self.people.set_door(math.radians(80.0) if act == "open_door" else 0.0)
            else:
                self.people.perform(act, params)
            self.robot.settle(3)

    def step(self, running: Skill | None) -> None:
        """Before a control step: what is due now, given the skill running (if any)."""
        if running is not None:
            key = id(running)
            self._running_ticks = {key: self._running_ticks.get(key, 0) + 1}
            elapsed = self._running_ticks[key]
            if elapsed == 1:
                self._failure_starts(running.action)
        else:
            self._running_ticks = {}
            elapsed = 0
            if self._undo_failure is not None:  # the action a failure was scripted for is over
                self._undo_failure()
                self._undo_failure = None
        action = running.action if running is not None else None
        stage = (running.phase or None) if running is not None else None  # (a skill without stages has none)
        for d in self.scenario.due(self.robot.tick, action, elapsed, stage):
            self.disturb(d.say, acts_for(d, self.places), d.add, d.remove)

    def disturb(self, say: str, acts=(), add=(), remove=()) -> None:
        """A person acts now: ``acts`` are (name, params) pairs of :class:`~sim.people.acts.People`;
        ``add`` and ``remove`` the fluents the act is meant to change (reported in the event)."""
        for act, params in acts:
            self.people.perform(act, params)
        event = DisturbanceEvent(self.robot.tick, self.robot.time, say, frozenset(add), frozenset(remove))
        for listener in self.listeners:
            listener(event)

    def _failure_starts(self, action: str) -> None:
        """A scripted failure (:data:`sim.people.scenario.FAILURES`), acted out while the action
        runs: a person holds the door against open/close, the fingers jam during a grasp."""
        reason = self.scenario.fail_now(action)
        if reason is None:
            return
        act, params = FAILURES[action.split("(")[0]]
        self.disturb(reason, [(act, params)])
        people = self.people
        self._undo_failure = people.release_door if act == "hold_door" else lambda: people.jam_gripper(False)
