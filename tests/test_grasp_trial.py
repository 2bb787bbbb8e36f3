"""The grasp trial's pure parts (no simulator): the quality levels of the paper's Table 1, where
a start is drawn, and which weights a method runs with."""

from __future__ import annotations

import numpy as np
import pytest

from sim.trials.grasp import draw_start, level, weights_for


@pytest.mark.parametrize(("mm", "name"), [(0.0, "perfect"), (1.99, "perfect"), (2.0, "good"), (3.5, "not bad"),
                                          (4.99, "pass"), (5.0, "fail"), (40.0, "fail"), (None, "fail")])
def test_a_final_distance_gets_the_paper_s_quality_level(mm, name):
    assert level(mm) == name


def test_a_start_within_a_radius_lies_in_front_of_the_target_and_in_the_trained_range():
    rng = np.random.default_rng(0)
    v = np.array([draw_start(rng, 0.05, side=0.035) for _ in range(2000)])
    assert (np.linalg.norm(v, axis=1) <= 0.05 + 1e-12).all()
    assert (v[:, 0] >= 0.005).all()  # in front (the target minus the working point, along the approach)
    assert (np.hypot(v[:, 1], v[:, 2]) <= 0.035 + 1e-12).all()
    assert v[:, 0].max() > 0.045 and np.abs(v[:, 1:]).max() > 0.03  # the whole region is drawn from


def test_a_start_at_a_distance_is_that_far_and_ahead():
    rng = np.random.default_rng(1)
    v = np.array([draw_start(rng, 0.05, exactly=0.08) for _ in range(500)])
    assert np.allclose(np.linalg.norm(v, axis=1), 0.08)
    assert (v[:, 0] >= 0.2 * 0.08 - 1e-12).all()


def test_a_method_without_its_weights_says_how_to_make_them():
    with pytest.raises(FileNotFoundError, match=r"no weights pen_no_such_method\.pt .*kejia experiment table1\|fig4\|fig5 --weights"):
        weights_for("pen", "no_such_method")
