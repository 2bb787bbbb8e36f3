"""Colours named from pixels (sim/perception/colour.py) and perceived attributes in the dialogue layer.

The colour module needs numpy and OpenCV only; it is loaded from its file so that this unit test
imports no simulator (``import sim`` loads SAPIEN).
"""

from __future__ import annotations

import importlib.util

import cv2
import numpy as np
import pytest

from kejia_bt.errors import KejiaError
from kejia_bt.nlu import NoReferentError, NotUnderstoodError, parse_command

from .conftest import DOMAINS, FIXTURES, ROOT

_spec = importlib.util.spec_from_file_location("kejia_colour_under_test", ROOT / "sim" / "perception" / "colour.py")
colour = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(colour)

KITCHEN = DOMAINS / "kitchen.lp"
TWO_CUPS = FIXTURES / "two_cups_seen.lp"


def _picture(seed: int = 0):
    """A shaded, noisy table-coloured picture with upright 'cylinders' of several colours (each
    darker towards its edges, with a white highlight), and the mask of each."""
    rng = np.random.default_rng(seed)
    h, w = 120, 200
    img = np.empty((h, w, 3), np.float64)
    img[:] = (0.62, 0.47, 0.32)  # the table
    img *= np.linspace(0.7, 1.0, w)[None, :, None]
    things = {"red": (0.90, 0.10, 0.14), "blue": (0.15, 0.30, 0.90), "green": (0.15, 0.65, 0.15),
              "teal": (0.10, 0.70, 0.65), "pink": (0.85, 0.10, 0.60), "white": (0.92, 0.92, 0.92),
              "black": (0.08, 0.08, 0.09)}
    masks = {}
    for i, (name, rgb) in enumerate(things.items()):
        x0, y0 = 8 + 27 * i, 30
        mask = np.zeros((h, w), bool)
        mask[y0:y0 + 50, x0:x0 + 20] = True
        shade = 0.55 + 0.45 * np.cos(np.linspace(-1.3, 1.3, 20))  # a cylinder's sides: dark at the edges
        img[y0:y0 + 50, x0:x0 + 20] = np.asarray(rgb)[None, None, :] * shade[None, :, None]
        img[y0 + 5:y0 + 45, x0 + 8:x0 + 10] = 1.0  # a specular highlight
        masks[name] = mask
    img += rng.normal(0, 0.03, img.shape)
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8), masks


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_colours_of_a_synthetic_picture(seed):
    rgb, masks = _picture(seed)
    for name, mask in masks.items():
        assert colour.colour_of(rgb, mask) == name, name


def test_background_is_not_a_colour_of_the_objects():
    rgb, masks = _picture()
    table = np.zeros(rgb.shape[:2], bool)
    table[95:, :] = True
    assert colour.colour_of(rgb, table) == "orange"  # the brown table is a dark orange, not red or a cup's blue


def test_hue_bands_and_bad_input():
    assert [colour.hue_name(h) for h in (0, 9, 15, 25, 60, 90, 115, 150, 175, 180)] == [
        "red", "red", "orange", "yellow", "green", "teal", "blue", "pink", "red", "red"]
    assert colour.name_of(np.zeros((0, 3), np.uint8)) == ""
    with pytest.raises(ValueError, match="colour_of"):
        colour.colour_of(np.zeros((4, 4), np.uint8), np.zeros((4, 4), bool))


def test_a_model_in_another_colour_keeps_its_shape():
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Template:
        hue: float
        min_saturation: float
        height: float
        length: float
        width: float

    cup = Template(113, 120, 0.09, 0.07, 0.07)
    red = colour.in_colour(cup, (0.90, 0.10, 0.14))
    assert (red.height, red.length, red.width) == (0.09, 0.07, 0.07)
    assert colour.hue_name(red.hue) == "red" and red.hue > 170  # just short of 180: a red with some blue
    pixel = cv2.cvtColor(np.uint8([[[38, 76, 230]]]), cv2.COLOR_RGB2HSV)
    assert abs(colour.in_colour(cup, (0.15, 0.30, 0.90)).hue - float(pixel[0, 0, 0])) < 1


SEEN = ["colour(cup,blue)", "colour(spare_cup,red)"]


def test_perceived_colours_pick_the_cup():
    assert parse_command("pick up the red cup", KITCHEN, TWO_CUPS, attributes=SEEN).goals == ["inagent(spare_cup)"]
    assert parse_command("put the blue cup on the counter", KITCHEN, TWO_CUPS,
                         attributes=SEEN).goals == ["on(cup,counter)"]
    # the same words, the colours seen the other way round
    swapped = ["colour(cup,red)", "colour(spare_cup,blue)"]
    assert parse_command("pick up the red cup", KITCHEN, TWO_CUPS, attributes=swapped).goals == ["inagent(cup)"]


def test_without_percepts_the_instance_says_no_colour():
    with pytest.raises(NoReferentError, match="no red cup"):
        parse_command("pick up the red cup", KITCHEN, TWO_CUPS)
    with pytest.raises(NoReferentError, match="no green cup"):
        parse_command("pick up the green cup", KITCHEN, TWO_CUPS, attributes=SEEN)


def test_percepts_replace_the_instance_colours(kitchen):
    # popcorn.lp says the cup is blue; seen red, it is the red cup and no longer the blue one
    assert parse_command("pick up the red cup", *kitchen, attributes=["colour(cup,red)"]).goals == ["inagent(cup)"]
    with pytest.raises((NoReferentError, NotUnderstoodError)):
        parse_command("pick up the blue cup", *kitchen, attributes=["colour(cup,red)"])


@pytest.mark.parametrize("bad", ["colour(mug,red)", "colour(cup,red", "42", "colour"])
def test_a_bad_percept_is_one_located_line(bad):
    with pytest.raises(KejiaError, match="perceived attribute") as info:
        parse_command("pick up the cup", KITCHEN, TWO_CUPS, attributes=[bad])
    assert "\n" not in str(info.value)
