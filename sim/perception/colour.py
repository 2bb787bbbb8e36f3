"""The colour of a detected object, named from the head camera's pixels (numpy + OpenCV only).

An object's pixels (its sides: a cup's top is its corn) are read in HSV; the chromatic ones
(saturated and not dark) vote for a hue band, and the band most of them fall in names the
colour; when few pixels are chromatic the object is white, grey or black by its brightness.
The names are the words of the lexicons' attributes (``colour(O,C)``: blue, green, pink, teal,
red, ...), which the belief reports as static facts for the dialogue layer
(:meth:`sim.belief.Belief.attributes`): "the red cup" is then the cup seen red.
"""

from __future__ import annotations

import cv2
import numpy as np

#: hue bands in OpenCV's scale (0..180, red wraps round): (upper bound, name), in order
HUE_BANDS: tuple[tuple[float, str], ...] = (
    (10.0, "red"), (22.0, "orange"), (33.0, "yellow"), (78.0, "green"), (100.0, "teal"),
    (130.0, "blue"), (170.0, "pink"), (180.0, "red"),
)
#: a pixel is chromatic from this saturation and value on (0..255)
MIN_SATURATION = 70
MIN_VALUE = 40
#: the share of an object's pixels that must be chromatic for it to have a hue
MIN_CHROMATIC = 0.25


def hue_name(hue: float) -> str:
    """The name of a hue (OpenCV's 0..180)."""
    h = float(hue) % 180.0
    for upper, name in HUE_BANDS:
        if h < upper:
            return name
    return "red"


def name_of(hsv: np.ndarray) -> str:
    """The colour of pixels given in HSV (N, 3) uint8 (OpenCV's ranges); "" for no pixels."""
    hsv = np.asarray(hsv).reshape(-1, 3)
    if len(hsv) == 0:
        return ""
    h, s, v = (hsv[:, i].astype(np.float64) for i in range(3))
    chromatic = (s >= MIN_SATURATION) & (v >= MIN_VALUE)
    if chromatic.mean() < MIN_CHROMATIC:
        value = float(np.median(v))
        return "black" if value < 60 else "white" if value > 190 else "grey"
    votes: dict[str, int] = {}
    for hue in h[chromatic]:
        votes[hue_name(hue)] = votes.get(hue_name(hue), 0) + 1
    return max(votes, key=lambda k: (votes[k], k))


def colour_of(rgb: np.ndarray, mask: np.ndarray) -> str:
    """The colour of the pixels of an RGB picture (H, W, 3) uint8 under a boolean mask (H, W)."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or mask.shape != rgb.shape[:2]:
        raise ValueError(f"colour_of: a (H, W, 3) picture and an (H, W) mask, not {rgb.shape} and {mask.shape}")
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2HSV)
    return name_of(hsv[mask.astype(bool)])


def in_colour(template, rgb) -> object:
    """An object model of the same shape as ``template`` (a :class:`sim.perception.frame.Template`)
    in another colour (``rgb`` in 0..1): a second cup, red, that the robot knows apart from the blue one."""
    from dataclasses import replace

    pixel = np.clip(np.round(np.asarray(rgb, float)[:3] * 255), 0, 255).astype(np.uint8).reshape(1, 1, 3)
    hue = float(cv2.cvtColor(pixel, cv2.COLOR_RGB2HSV)[0, 0, 0])
    return replace(template, hue=hue)
