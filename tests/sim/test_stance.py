"""Where to stand (sim/skills/stance.py) and sightings weighed by how well they were seen
(sim/belief.py's Sightings): the logic on hand-made cases, no simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("sapien", reason="the sim extra is not installed")

from kejia_bt.navigation.geometry import Pose2D  # noqa: E402
from sim.belief import Sightings  # noqa: E402
from sim.skills.stance import ALONG, Attempts, candidate_stances, choose_stance, same_stance  # noqa: E402

PLACE = Pose2D(1.0, 2.0, math.pi / 2)  # facing +y


def test_the_place_itself_comes_first_then_stances_nearer_to_it():
    stances = list(candidate_stances(PLACE))
    assert stances[0] == pytest.approx((1.0, 2.0, math.pi / 2))
    dist = [math.hypot(x - PLACE.x, y - PLACE.y) for x, y, _ in stances]
    assert max(dist) <= max(ALONG) + 0.21
    # along the furniture (x here, the place faces +y) before far back from it
    first_moves = [s for s in stances[1:6]]
    assert all(abs(s[1] - PLACE.y) < 1e-9 or abs(s[0] - PLACE.x) < 1e-9 for s in first_moves)
    assert len(set(stances)) == len(stances)


def test_a_stance_may_turn_to_face_the_target():
    target = (1.5, 2.6)
    turned = [s for s in candidate_stances(PLACE, target) if not any(
        abs(s[2] - (PLACE.theta + u)) < 1e-9 for u in (0.0, 0.25, -0.25))]
    assert turned, "some stances face the target"
    x, y, yaw = turned[0]
    assert yaw == pytest.approx(math.atan2(target[1] - y, target[0] - x))


def test_choose_stance_takes_the_nearest_that_passes_on_free_ground_and_not_tried():
    checked = []

    def check(robot, steps, base):
        checked.append(base)
        return None if base[0] > PLACE.x + 0.15 else "no IK solution for the handle"  # only to the right

    def free(x, y):
        return x < PLACE.x + 0.25  # a wall beyond 25 cm to the right

    stance, tested = choose_stance(lambda base: ["a move"], None, PLACE, free, check=check)
    assert stance is not None and stance[0] == pytest.approx(PLACE.x + 0.2) and stance[1] == pytest.approx(PLACE.y)
    assert tested == len(checked) - 2  # the one taken is checked nudged back and forth too
    assert all(free(b[0], b[1]) for b in checked[:-2])
    # that stance failed before: the next attempt differs
    again, _ = choose_stance(lambda base: ["a move"], None, PLACE, free, check=check, avoid=[stance])
    assert again is not None and not same_stance(again, stance)


def test_choose_stance_gives_up_within_its_budget():
    stance, tested = choose_stance(lambda base: ["a move"], None, PLACE, lambda x, y: True,
                                   check=lambda r, s, b: "out of reach", most=5)
    assert stance is None and tested == 5
    unreachable, tested = choose_stance(lambda base: "nothing to grasp", None, PLACE, lambda x, y: True,
                                        check=lambda r, s, b: None, most=3)
    assert unreachable is None and tested == 3


def test_attempts_remember_where_an_action_failed():
    attempts = Attempts()
    attempts.record("open(oven)", (1.0, 2.0, 0.0), "no arm motion reaches the handle")
    assert attempts.failed_from("open(oven)", (1.02, 2.01, 0.03)) == "no arm motion reaches the handle"
    assert attempts.failed_from("open(oven)", (1.2, 2.0, 0.0)) is None
    assert attempts.failed_from("close(oven)", (1.0, 2.0, 0.0)) is None
    assert attempts.tried("open(oven)") == [(1.0, 2.0, 0.0)]


def test_a_worse_sighting_elsewhere_is_doubted_until_a_good_one_confirms_it():
    s = Sightings(ratio=0.5)
    mem = {"on(cup,table)"}
    assert [f for f, _ in s.weigh([("cup", "on(cup,table)", 2000.0, "near")], mem)] == ["on(cup,table)"]
    # far away at the edge of the picture: put on the counter by mistake
    assert s.weigh([("cup", "on(cup,counter)", 300.0, "far")], mem) == [] and s.doubted == 1
    # seen well on the counter: it was moved
    assert [f for f, _ in s.weigh([("cup", "on(cup,counter)", 1500.0, "near")], mem)] == ["on(cup,counter)"]
    assert s.get("cup") == ("on(cup,counter)", 1500.0)


def test_the_best_of_several_detections_of_one_kind_counts():
    s = Sightings()
    out = s.weigh([("bottle", "on(bottle,counter)", 150.0, "a distractor"), ("bottle", "on(bottle,table)", 900.0, "it")], set())
    assert out == [("on(bottle,table)", "it")]


def test_a_remembered_place_seen_empty_lets_a_poor_sighting_elsewhere_count():
    s = Sightings()
    s.weigh([("pen", "on(pen,table)", 1000.0, None)], {"on(pen,table)"})
    # the look found the table empty of it: the memory no longer holds on(pen,table)
    assert [f for f, _ in s.weigh([("pen", "on(pen,counter)", 100.0, None)], set())] == ["on(pen,counter)"]


def test_by_default_a_sighting_elsewhere_must_be_better_than_the_remembered_one():
    s = Sightings()
    s.weigh([("bottle", "on(bottle,counter)", 600.0, None)], set())
    mem = {"on(bottle,counter)"}
    assert s.weigh([("bottle", "on(bottle,table)", 600.0, None)], mem) == []  # as good: not enough
    assert s.weigh([("bottle", "on(bottle,table)", 800.0, None)], mem) != []


def test_a_poor_sighting_far_from_the_remembered_spot_on_the_same_place_is_doubted():
    from types import SimpleNamespace as At
    s = Sightings()
    mem = {"on(bottle,counter)"}
    s.weigh([("bottle", "on(bottle,counter)", 450.0, At(position=np.array([-0.51, -2.13, 0.9])))], mem)
    # the open door's green slab, 70 cm along the counter, taken for the bottle
    door = At(position=np.array([0.2, -1.94, 0.87]))
    assert s.weigh([("bottle", "on(bottle,counter)", 465.0, door)], mem) == [] and s.doubted == 1
    # near the remembered spot: the same sighting, held as the best so far
    assert s.weigh([("bottle", "on(bottle,counter)", 300.0, At(position=np.array([-0.48, -2.12, 0.9])))], mem) != []
    assert s.get("bottle") == ("on(bottle,counter)", 450.0)
    s.forget("bottle")  # its spot seen empty: it moved
    assert s.weigh([("bottle", "on(bottle,counter)", 465.0, door)], mem) != []


def test_where_the_robot_put_something_is_held_against_poor_sightings():
    s = Sightings()
    s.put("cup", "in(cup,oven)", 4000.0)
    assert s.weigh([("cup", "on(cup,table)", 1500.0, None)], {"in(cup,oven)"}) == []
    s.forget("cup")  # grasped again
    assert s.weigh([("cup", "on(cup,table)", 10.0, None)], set()) != []


def test_for_a_target_far_along_the_furniture_stances_opposite_it_come_first():
    target = (0.1, 2.7)  # 0.9 m along the counter from the place (the place faces +y: along is -x)
    stances = list(candidate_stances(PLACE, target))
    assert stances[0] == pytest.approx((1.0, 2.0, math.pi / 2))  # the place itself
    assert abs(stances[1][0] - 0.1) < 0.05  # then opposite the target


def test_a_surface_seen_only_in_crumbs_is_no_plane_and_no_crash():
    import numpy as np

    from sim.perception.surfaces import horizontal_planes

    h, w = 120, 160
    pts = np.full((h, w, 3), np.nan)
    for r in range(0, h - 8, 12):  # 8x8 patches at 0.8 m, 64 pixels each, apart
        for c in range(0, w - 8, 12):
            pts[r:r + 8, c:c + 8] = [c * 0.01, r * 0.01, 0.8]
    normals = np.zeros((h, w, 3))
    normals[..., 2] = 1.0
    assert horizontal_planes(None, pts, normals=normals) == []


def test_the_other_sides_of_a_surface_are_as_far_from_it_as_the_place_and_face_it():
    from sim.skills.stance import furniture_sides

    # a table x -0.6..0.6, y 0.95..1.65; the place 50 cm in front of its -y side, facing +y
    place = Pose2D(0.0, 0.45, math.pi / 2)
    sides = furniture_sides(place, (-0.6, 0.6), (0.95, 1.65))
    assert len(sides) == 3
    got = {(round(p.x, 3), round(p.y, 3)): p.theta for p in sides}
    assert set(got) == {(1.1, 1.3), (-1.1, 1.3), (0.0, 2.15)}
    for (x, y), theta in got.items():  # each faces the table's centre
        assert math.cos(theta) * (0.0 - x) + math.sin(theta) * (1.3 - y) > 0


def test_a_target_beyond_reach_from_the_place_s_side_is_sought_from_another_side():
    from sim.skills.stance import furniture_sides

    place = Pose2D(0.0, 0.45, math.pi / 2)
    sides = furniture_sides(place, (-0.6, 0.6), (0.95, 1.65))
    target, reach = (0.0, 1.6), (0.80, 1.00)  # at the far edge: 1.15 m from the place
    near_side = list(candidate_stances(place, target, reach))
    both = list(candidate_stances(place, target, reach, sides))
    assert both[0] == near_side[0]  # the place itself first
    assert set(near_side) < set(both)  # (nothing of the place's own side is lost)

    def dist(b):
        return math.hypot(target[0] - b[0], target[1] - b[1])

    assert min(dist(b) for b in near_side) > reach[1] + 0.05  # (the nearest: 8 cm nearer the table than the place)
    first = next(i for i, b in enumerate(both) if b[1] > 0.6)  # round the table
    assert first < 20 and dist(both[first]) < min(dist(b) for b in near_side)
    # a target within reach of the place's side: its stances there still come first
    easy = (0.0, 1.3)
    ordered = list(candidate_stances(place, easy, reach, sides))
    assert all(b[1] < 0.6 for b in ordered[:10])


def test_choose_stance_says_why_the_stances_it_tested_would_not_do():
    from collections import Counter

    from sim.skills.stance import reasons_in_words

    reasons: Counter = Counter()

    def check(robot, steps, base):
        return "no IK solution along approach" if base[0] < PLACE.x + 0.25 else "every arm configuration collides"

    stance, tested = choose_stance(lambda base: ["a move"], None, PLACE, lambda x, y: True, check=check, most=8,
                                   reasons=reasons)
    assert stance is None and sum(reasons.values()) == tested == 8
    assert reasons_in_words(reasons).startswith("no IK solution along approach (")
    # a stance that works only to the millimetre is no stance, and that is said too
    exact = Counter()
    stance, _ = choose_stance(lambda base: ["a move"], None, PLACE, lambda x, y: True, most=3, reasons=exact,
                              check=lambda r, s, b: None if abs(b[0] - PLACE.x) < 1e-9 and abs(b[1] - PLACE.y) < 1e-9
                              else "out of reach")
    assert stance is None and any("to spare" in why for why in exact)
