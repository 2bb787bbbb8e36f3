"""An upright cylinder's near half bulges from its outline's chord: a flat thing of its colour is
not it (sim.perception.surfaces.classify). The open door's green slab, 2 mm deep over 4.4 cm at
the picture's edge, was taken for the bottle on the counter (popcorn seed 37)."""

from __future__ import annotations

from sim.perception.surfaces import classify, too_flat

BOTTLE_HUE = 60.0


def test_a_flat_slab_of_the_bottle_s_colour_is_not_the_bottle():
    assert classify(BOTTLE_HUE, 150.0, 0.20, 0.044, 0.002, cut=True)[0] is None
    assert classify(80.0, 96.0, 0.141, 0.089, 0.011, cut=True)[0] is None  # the door behind the hand


def test_the_bottle_seen_whole_or_cut_by_the_picture_s_edge_still_is():
    assert classify(BOTTLE_HUE, 150.0, 0.19, 0.060, 0.030)[0] == "bottle"  # its near half
    assert classify(BOTTLE_HUE, 150.0, 0.19, 0.044, 0.006, cut=True)[0] == "bottle"  # a 4.4 cm arc: 8.8 mm deep


def test_a_sliver_too_short_to_bulge_cannot_tell():
    assert not too_flat(0.018, 0.001, 0.064)
    assert too_flat(0.044, 0.002, 0.064) and not too_flat(0.044, 0.006, 0.064)
