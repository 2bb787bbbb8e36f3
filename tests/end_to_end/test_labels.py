"""The labelling rule and the confidence guard, on hand-made poses (no simulator, no torch)."""

from __future__ import annotations

import numpy as np
import pytest

from sim.end_to_end.guard import ConfidenceGuard
from sim.end_to_end.labels import DOWN, GO, LEFT, MOVES, RIGHT, UP, ApproachFrame, error_in_frame, label


def test_the_frame_of_a_horizontal_approach_is_forward_up_left():
    f = ApproachFrame.of([1.0, 0.0, 0.0])
    assert np.allclose(f.forward, [1, 0, 0]) and np.allclose(f.up, [0, 0, 1]) and np.allclose(f.left, [0, 1, 0])
    assert np.allclose(f.step(LEFT, 0.002), [0, 0.002, 0]) and np.allclose(f.step(DOWN, 0.002), [0, 0, -0.002])
    with pytest.raises(ValueError):
        ApproachFrame.of([0, 0, -1.0])  # straight down needs a horizontal up hint
    top = ApproachFrame.of([0, 0, -1.0], up_hint=[1.0, 0.0, 0.0])
    assert np.allclose(top.up, [1, 0, 0]) and np.allclose(top.left, np.cross([1, 0, 0], [0, 0, -1]))


@pytest.mark.parametrize(("tool", "move"), [
    ([0.96, 0.000, 1.000], GO),  # on the axis, 4 cm short: go
    ([0.96, 0.002, 0.999], GO),  # within the tolerance both ways
    ([0.97, 0.000, 0.990], UP),  # the target is 1 cm above
    ([0.97, 0.000, 1.012], DOWN),
    ([0.97, -0.010, 1.002], LEFT),  # the target is to the left (+y seen from behind, looking along +x)
    ([0.97, 0.020, 0.990], RIGHT),  # the larger sideways error wins
])
def test_the_move_that_reduces_the_error(tool, move):
    frame = ApproachFrame.of([1.0, 0.0, 0.0])
    target = np.array([1.0, 0.0, 1.0])
    assert MOVES[label(error_in_frame(tool, target, frame))] == MOVES[move]


def test_the_move_reduces_the_error_for_every_pose_and_a_turned_frame():
    rng = np.random.default_rng(3)
    forward = np.array([0.3, -0.9, -0.2])
    frame = ApproachFrame.of(forward)
    target = np.array([0.5, -2.0, 1.1])
    tools = target - frame.forward * 0.05 + rng.uniform(-0.04, 0.04, (500, 3))
    moves = label(error_in_frame(tools, target, frame))
    for tool, move in zip(tools, moves, strict=True):
        before = error_in_frame(tool, target, frame)
        after = error_in_frame(tool + frame.step(move, 0.002), target, frame)
        if move == GO:
            assert max(abs(before[1]), abs(before[2])) <= 0.0025 and after[0] < before[0]
        else:
            assert np.hypot(after[1], after[2]) < np.hypot(before[1], before[2])


def test_the_guard_fires_on_a_low_margin_on_oscillation_and_on_wandering():
    g = ConfidenceGuard(unsure_steps=3, margin=0.2)
    assert g.update(GO, 0.9) is None and g.update(UP, 0.1) is None and g.update(UP, 0.1) is None
    assert "unsure" in g.update(UP, 0.05)
    g = ConfidenceGuard(stall_steps=10)
    fired = [g.update(LEFT if k % 2 else RIGHT, 0.9) for k in range(10)]
    assert fired[:-1] == [None] * 9 and "stops shrinking" in fired[-1]
    g = ConfidenceGuard(stall_steps=10)  # going one way without progress forward is not oscillation
    assert all(g.update(LEFT, 0.9) is None for _ in range(10))
    g = ConfidenceGuard(wander=0.01, step=0.002, stall_steps=100)
    assert [g.update(UP, 0.9) for _ in range(6)][-1].startswith("the hand wandered")
