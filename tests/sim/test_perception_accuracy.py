"""Perception against ground truth over randomised scenes (issue 4's thresholds), on a subset of
the 200 scenes of ``bench/perception.py`` (same code: :mod:`sim.perception.evaluation`)."""

from __future__ import annotations

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

SEEDS = range(40)


@pytest.fixture(scope="module")
def evaluation(kitchen):
    from sim.perception import evaluation as pe

    return pe.run(kitchen, SEEDS)


def test_every_observable_fluent_right_in_98_percent_of_scenes(evaluation):
    results, summary = evaluation
    low = {f: round(d["accuracy"], 3) for f, d in summary["fluents"].items() if d["accuracy"] < 0.98}
    failures = {r.seed: r.wrong for r in results if r.wrong}
    assert not low, f"fluents below 98 %: {low}; failed scenes: {failures}"


def test_object_position_error_median_within_1_cm(evaluation):
    _, summary = evaluation
    assert summary["position_error"]["n"] >= 2.5 * len(SEEDS)  # most objects were seen and placed
    assert summary["position_error"]["median"] <= 0.01


def test_oven_pose_and_door_angle(evaluation):
    _, summary = evaluation
    assert summary["oven_found"] == len(SEEDS)
    assert summary["oven_position_error"]["p95"] < 0.01
    assert summary["oven_yaw_error"]["p95"] < 0.02
    assert summary["door_angle_error"]["median"] < 0.05


def test_scenes_vary_every_fluent(evaluation):
    """The scenes make each location, door and display fluent take both values."""
    _, summary = evaluation
    for f in ("on(cup,table)", "on(cup,counter)", "in(cup,oven)", "on(pen,counter)", "on(box,counter)",
              "on(bottle,table)", "door_open(oven)", "heating(oven)", "cooked(corn)"):
        d = summary["fluents"][f]
        assert 0 < d["true"] < d["scored"], f


def test_the_pen_s_long_axis_is_read_wherever_the_pen_is_found(evaluation):
    """A top grasp closes the fingers across the pen by the axis perception reads (measured over
    the 200 scenes of bench/perception.py: median 0.17, p95 0.51, max 2.3 degrees)."""
    import math

    _, summary = evaluation
    assert summary["axis_found"]["pen"] == summary["position_error_by_object"]["pen"]["n"] > 0
    assert summary["axis_error"]["max"] < math.radians(5.0)
