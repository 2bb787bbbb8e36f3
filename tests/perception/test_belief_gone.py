"""When a look that misses an object means it is gone from where the robot believes it (no
simulator: a pinhole camera placed by hand). A miss counts only where the object would have been
found: in the picture, unhidden, near enough to fill enough pixels; and for an object never
seen, believed somewhere on a place, only with most of the place in the picture. Otherwise the
belief flickered while the robot drove: the pen 2 m away, missed in one look, was sought on the
counter, and the bottle at the end of a counter half in view was sought on the table."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("cv2", reason="the perception extra (opencv) is not installed")

from pinhole import aim, camera  # noqa: E402  (tests/perception/pinhole.py)

from sim.belief import Belief  # noqa: E402
from sim.perception import PlaceRegion  # noqa: E402

COUNTER = PlaceRegion("counter", (-1.1, 1.1), (-2.45, -1.85), 0.80)
TABLE = PlaceRegion("table", (-0.6, 0.6), (0.95, 1.65), 0.73)
PEN = np.array([0.12, 1.15, 0.74])
HEAD = 1.1


def _belief(**positions) -> Belief:
    b = Belief.__new__(Belief)  # (what the check reads: the surfaces, the positions, the hand)
    b.surfaces = [COUNTER, TABLE]
    b.positions = {k: np.asarray(v, float) for k, v in positions.items()}
    b.templates = None
    b._hand = np.array([0.0, 0.0, -5.0])
    b._apparent = {}
    return b


def _looking_at(target, back):
    """The head ``back`` m in front of ``target`` (towards -y of the table, +y of the counter), aimed at it."""
    x, y = target[0], target[1] - back if target[1] > 0 else target[1] + back
    yaw, pitch = aim((x, y, HEAD), target)
    return camera(x, y, HEAD, yaw, pitch)


@pytest.mark.parametrize("obj, back, gone", [("pen", 2.0, False), ("pen", 1.0, True), ("cup", 2.0, True)])
def test_a_miss_means_gone_only_where_the_object_would_fill_enough_pixels(obj, back, gone):
    b = _belief(**{obj: PEN})
    assert b._should_see(_looking_at(PEN, back), obj, place="table") is gone


def test_a_miss_behind_something_nearer_or_at_the_picture_s_edge_is_no_evidence():
    b = _belief(cup=PEN)
    frame = _looking_at(PEN, 1.0)
    frame.depth[:] = 0.5  # something half a metre from the camera fills the picture
    assert not b._should_see(frame, "cup", place="table")
    yaw, pitch = aim((PEN[0], PEN[1] - 1.0, HEAD), PEN)
    assert not b._should_see(camera(PEN[0], PEN[1] - 1.0, HEAD, yaw + 30.0, pitch), "cup", place="table")  # 3 % from the edge


def test_never_seen_an_object_is_missed_from_its_place_only_with_most_of_the_place_in_view():
    b = _belief()  # the bottle believed on the counter (the prior), never seen
    centre = np.array([0.0, -2.15, COUNTER.height])
    # from 1.8 m looking at the counter's right end, its left half is out of the picture: the
    # bottle may stand there
    assert not b._should_see(_looking_at(centre + [0.8, 0.0, 0.0], 1.8), "bottle", place="counter")
    # from the same place looking at its middle, most of it is in view (its ends just out)
    assert b._should_see(_looking_at(centre, 1.8), "bottle", place="counter")
    # from 3.2 m the whole counter is in the picture, and the bottle would fill enough of it
    assert b._should_see(_looking_at(centre, 3.2), "bottle", place="counter")
    # but the pen, as small, would not be found at the counter's far end from there
    assert not b._should_see(_looking_at(centre, 3.2), "pen", place="counter")


def test_an_object_seen_smaller_than_its_model_is_expected_as_small_as_it_was_seen():
    from sim.perception import Detection
    b = _belief(pen=PEN)
    far = _looking_at(PEN, 1.6)
    assert b._should_see(far, "pen", place="table")  # by the model's largest face: 51 pixels
    # seen whole from 1.3 m with 40 pixels (lying end on to the camera, half its face shows)
    near = _looking_at(PEN, 1.3)
    seen = Detection(category="pen", position=PEN.copy(), height=0.012, length=0.07, width=0.012, hue=162.0,
                     saturation=200.0, pixels=40, distance=0.5)
    b._learn_size(near, seen)
    assert not b._should_see(far, "pen", place="table")  # about 27 pixels from 1.6 m: a miss is no evidence
    assert b._should_see(_looking_at(PEN, 0.8), "pen", place="table")  # 100 from 0.8 m: it is
