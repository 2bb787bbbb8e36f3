"""Where ``kejia collect`` puts the hand: in front of the target (never through it), over the
region the servo moves through, every move labelled."""

from __future__ import annotations

import numpy as np

from sim.end_to_end.collect import CollectConfig, draw_offset
from sim.end_to_end.labels import GO, MOVES, ApproachFrame, error_in_frame, label


def test_the_hand_is_put_short_of_the_target_within_the_servos_range():
    c = CollectConfig()
    rng = np.random.default_rng(0)
    offsets = np.array([draw_offset(rng, c) for _ in range(4000)])
    # the error's forward part: the target ahead of the working point, but for the pictures at
    # the contact (the finger tips on the button, pushing it in)
    contact = offsets[:, 0] < 0.002
    assert (offsets[:, 0] >= -c.contact_range).all() and 0.05 < contact.mean() < 0.15
    assert (label(offsets[contact], c.tolerance) == GO).mean() > 0.4  # pushing on is mostly "go" there
    assert offsets[:, 0].max() <= c.radius and np.linalg.norm(offsets[:, 1:], axis=1).max() <= c.side + 1e-12
    # the servo's start (4 cm in front, 3 cm off the axis) lies inside what is drawn, not at its edge
    start = (offsets[:, 0] > 0.03) & (offsets[:, 0] < 0.05) & (np.linalg.norm(offsets[:, 1:], axis=1) > 0.025)
    assert start.sum() > 100
    counts = np.bincount(label(offsets, c.tolerance), minlength=len(MOVES))
    assert (counts > 0.1 * len(offsets)).all(), dict(zip(MOVES, counts.tolist(), strict=True))


def test_a_drawn_offset_puts_the_working_point_in_front_of_the_target_in_the_world():
    """The collector's tool = target - frame^T offset: the error read back is the offset, and the
    tool lies on the side the approach comes from."""
    c = CollectConfig()
    rng = np.random.default_rng(1)
    frame = ApproachFrame.of([0.2, -0.95, -0.1])
    target = np.array([0.16, -1.92, 0.9])
    for _ in range(200):
        offset = draw_offset(rng, c)
        tool = target - frame.matrix().T @ offset
        err = error_in_frame(tool, target, frame)
        assert np.allclose(err, offset)
        assert np.isclose(float((target - tool) @ frame.forward), offset[0])  # going forward closes on it
        if label(err, c.tolerance) == GO:
            assert np.linalg.norm(target - (tool + frame.forward * err[0])) <= np.sqrt(2) * c.tolerance + 1e-9


def test_an_object_far_along_the_furniture_is_collected_from_a_stance_opposite_it():
    import math

    from sim.end_to_end.collect import NEARER, REACH_FROM_PLACE, stance_near

    counter = (0.32, -1.1, -math.pi / 2)  # facing -y
    assert np.allclose(stance_near(counter, (0.0, -1.9)), counter)  # within reach: the place itself
    base = stance_near(counter, (-0.59, -2.14))  # the bottle: 1.38 m away, 0.91 m along the counter
    assert np.allclose(base, (-0.59, -1.1 - NEARER, -math.pi / 2))
    assert math.hypot(base[0] + 0.59, base[1] + 2.14) < REACH_FROM_PLACE


def test_the_pictures_show_the_fingers_as_the_skill_holds_them_while_the_loop_runs():
    """A grasp's loop runs with the fingers open (OPEN: at the joints' end, 5 cm), the press's
    closed (CLOSED squeezes past 0: they stand at 0); the pictures must show the same opening
    (at 4.5 cm instead of 5, the bottle's network aimed 1.8-3.5 mm low in the kitchen)."""
    from sim.end_to_end.collect import FINGER_RANGE, finger_opening
    from sim.skills.poses import CLOSED, OPEN

    assert finger_opening(OPEN) == FINGER_RANGE[1] == OPEN
    assert finger_opening(CLOSED) == FINGER_RANGE[0] == 0.0
    assert finger_opening(0.02) == 0.02


def test_each_target_has_a_field_of_view_the_grasps_wider_than_the_press():
    from sim.end_to_end.targets import FIELD_OF_VIEW, TARGETS
    from sim.env.agent import HAND_CAMERA_FOV

    assert set(FIELD_OF_VIEW) == set(TARGETS)
    assert FIELD_OF_VIEW["button"] == HAND_CAMERA_FOV
    assert all(FIELD_OF_VIEW[t] > HAND_CAMERA_FOV for t in ("cup", "bottle", "pen"))
