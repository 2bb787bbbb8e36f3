"""A changed door is believed at the first look that reads it far from the closed angle (a person
swung it open: the case study's scenario 4), and only at the second look in a row near the
threshold, where the angle's reading error (~0.05 rad) flips a shut door's reading."""

from __future__ import annotations

import math
from types import SimpleNamespace

from sim.belief import Belief

CLOSED_ANGLE = 0.05
OPEN, SHUT = {"door_open(oven)"}, {"door_close(oven)"}


def _belief(memory: set[str]) -> Belief:
    b = Belief.__new__(Belief)  # (what the door rule reads: the oven's model and the pending read)
    b.oven_model = SimpleNamespace(s=SimpleNamespace(closed_angle=CLOSED_ANGLE))
    b._door_pending = set()
    b.memory = set(memory)
    return b


def test_a_door_swung_open_is_believed_at_the_first_look():
    b = _belief(SHUT)
    assert b._door_believed(OPEN, math.radians(40), b.memory)
    assert b._door_pending == set()


def test_a_reading_near_the_closed_angle_waits_for_the_next_look():
    b = _belief(SHUT)
    assert not b._door_believed(OPEN, CLOSED_ANGLE + 0.03, b.memory)  # ajar: read once
    assert b._door_pending == OPEN
    assert b._door_believed(OPEN, CLOSED_ANGLE + 0.02, b.memory)  # read so again: believed
    b = _belief(OPEN)
    assert not b._door_believed(SHUT, 0.0, b.memory)  # a shut reading is always near the threshold
    assert b._door_believed(OPEN, 1.2, b.memory) and b._door_pending == set()  # as believed: the shut read dropped
    assert not b._door_believed(SHUT, 0.01, b.memory)
    assert b._door_believed(SHUT, 0.0, b.memory)


def test_a_reading_as_believed_is_taken_and_clears_what_was_pending():
    b = _belief(OPEN)
    b._door_pending = SHUT
    assert b._door_believed(OPEN, 1.0, b.memory)
    assert b._door_pending == set()
