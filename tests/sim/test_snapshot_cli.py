"""``kejia sim snapshot`` writes a PNG per camera."""

from __future__ import annotations

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def test_snapshot_writes_pngs(kitchen, tmp_path, capsys):
    import cv2

    from kejia_bt.cli import main

    assert main(["sim", "snapshot", "--seed", "2", "--out", str(tmp_path)]) == 0
    names = {p.stem for p in tmp_path.glob("*.png")}
    assert {"overview", "oven", "head", "head_depth", "hand", "hand_cup", "hand_button"} <= names
    head = cv2.imread(str(tmp_path / "head.png"))
    assert head.shape == (240, 320, 3) and head.std() > 10  # a picture, not a blank
    hand = cv2.imread(str(tmp_path / "hand_button.png"))
    red = (hand[..., 2] > 150) & (hand[..., 1] < 90) & (hand[..., 0] < 90)
    assert red.sum() >= 12  # the 1 cm button spans many pixels of the gripper camera
    assert str(tmp_path / "overview.png") in capsys.readouterr().out
