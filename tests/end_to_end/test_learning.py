"""The data file's schema, a tiny training run on a separable toy set, the weights files, and
the CLI's answers to bad input (no simulator)."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learn extra (torch) is not installed")
h5py = pytest.importorskip("h5py", reason="the learn extra (h5py) is not installed")

from sim.end_to_end import dataset  # noqa: E402
from sim.end_to_end.labels import MOVES  # noqa: E402


def toy(n: int = 250, seed: int = 0, size: int = 64):
    """Pictures whose move is where a bright square sits (one place per move), on noise."""
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, len(MOVES), n)
    images = rng.integers(0, 60, (n, size, size, 3)).astype(np.uint8)
    corners = [(24, 24), (4, 24), (44, 24), (24, 4), (24, 44)]
    for i, m in enumerate(labels):
        r, c = corners[m]
        images[i, r:r + 14, c:c + 14] = 230
    depth = np.full((n, size, size), 200, np.uint16)
    cols = {"images": images, "depth": depth, "labels": labels.astype(np.int8), "prev_actions": rng.integers(0, 5, n).astype(np.int8),
            "error": rng.normal(0, 0.01, (n, 3)), "gripper_pose": np.tile([0, 0, 1, 1, 0, 0, 0], (n, 1)),
            "target_point": np.zeros((n, 3)), "camera_mount": np.zeros((n, 6)), "light": np.ones((n, 3)),
            "background": np.zeros((n, 3)), "episode": np.arange(n) // 25}
    attrs = {"target": "button", "moves": list(MOVES), "seed": seed, "radius": 0.05, "tolerance": 0.0025,
             "image_size": size, "randomize_background": True, "randomize_light": True, "randomize_camera": False,
             "command": "test", "commit": "", "created": "now"}
    return cols, attrs


def test_the_data_file_round_trips_with_its_schema(tmp_path):
    cols, attrs = toy(40)
    path = tmp_path / "d.h5"
    dataset.write(path, cols, attrs)
    s = dataset.read(path)
    assert len(s) == 40 and s.images.shape == (40, 64, 64, 3) and s.images.dtype == np.uint8
    assert set(s.columns) == set(dataset.COLUMNS) and not s.attrs["randomize_camera"] and s.attrs["randomize_light"]
    assert s.attrs["moves"] == list(MOVES) and s.attrs["format"] == dataset.FORMAT
    assert np.array_equal(s.labels, cols["labels"])
    with h5py.File(path, "r") as f:
        for name, (dtype, _shape) in dataset.COLUMNS.items():
            assert f[name].dtype == np.dtype(dtype), name


def test_a_bad_data_file_is_one_located_line(tmp_path):
    cols, attrs = toy(10)
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    with pytest.raises(dataset.DataError, match="junk.h5: not an HDF5 data file"):
        dataset.read(junk)
    with pytest.raises(dataset.DataError, match="no such data file"):
        dataset.read(tmp_path / "missing.h5")
    path = tmp_path / "d.h5"
    dataset.write(path, cols, attrs)
    with h5py.File(path, "a") as f:
        del f["labels"]
    with pytest.raises(dataset.DataError, match=r"d.h5: dataset /labels missing"):
        dataset.read(path)
    dataset.write(path, cols | {"labels": np.full(10, 7, np.int8)}, attrs)
    with pytest.raises(dataset.DataError, match=r"/labels\[0\] is 7"):
        dataset.read(path)


def test_a_tiny_training_run_learns_a_separable_toy_set(tmp_path):
    from sim.end_to_end.network import Policy, load, save
    from sim.end_to_end.train import TrainConfig, train

    cols, _ = toy(250)
    net, report = train(cols["images"], cols["depth"], cols["labels"], cols["prev_actions"], cols["episode"],
                        TrainConfig(epochs=8, time_limit=60), progress=False)
    assert report["val_accuracy"] >= 0.9, report
    test, _ = toy(60, seed=1)
    path = tmp_path / "w.pt"
    save(net, path, {"target": "button"})
    policy = Policy(*load(path))
    moves = [policy.decide(img, d, 0)[0] for img, d in zip(test["images"], test["depth"], strict=True)]
    assert np.mean(np.array(moves) == test["labels"]) >= 0.9
    assert 0.0 <= policy.decide(test["images"][0], test["depth"][0], 0)[1] <= 1.0


def test_the_levine_baseline_trains_and_its_weights_load_as_its_own_structure(tmp_path):
    """Table 2's full end-to-end baseline: Levine et al.'s structure, trained by the same code
    (on colour alone: the toy's squares are bright in every channel; 32x32 pictures to keep the
    deep network quick), well above chance (0.2; measured 0.82), saved and loaded back as that
    structure, not ours."""
    from sim.end_to_end.network import LevineNet, Policy, load, save
    from sim.end_to_end.train import TrainConfig, train

    cols, _ = toy(250, size=32)
    net, report = train(cols["images"], cols["depth"], cols["labels"], cols["prev_actions"], cols["episode"],
                        TrainConfig(epochs=15, time_limit=120, architecture="levine"), progress=False)
    assert isinstance(net, LevineNet) and report["val_accuracy"] >= 0.5, report
    path = tmp_path / "levine.pt"
    save(net, path, {"target": "button"})
    loaded, meta = load(path)
    assert isinstance(loaded, LevineNet) and meta["architecture"] == "levine" and loaded.image_size == 32
    test, _ = toy(60, seed=1, size=32)
    policy = Policy(loaded, meta)
    moves = [policy.decide(img, d, 0)[0] for img, d in zip(test["images"], test["depth"], strict=True)]
    assert np.mean(np.array(moves) == test["labels"]) >= 0.5


def test_the_cli_answers_bad_input_with_one_line_and_exit_2(tmp_path, capsys):
    from kejia_bt.cli import main

    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"\x89HDF-ish")
    toy_file = tmp_path / "toy.h5"
    dataset.write(toy_file, *toy(250))
    for argv, words in ((["train", str(tmp_path / "none.h5")], "no such data file"),
                        (["train", str(junk)], "not an HDF5 data file"),
                        (["train", str(junk), "--lr", "0"], "argument --lr"),
                        (["train", str(junk), "--pretrained", str(junk)], "not a weights file"),
                        (["collect", "oven"], "invalid choice"),
                        (["collect", "button", "--images", "0"], "argument --images"),
                        (["collect", "button", "--out", str(tmp_path / "no" / "x.h5")], "does not exist"),
                        (["train", str(toy_file), "--images", "500"], "--images 500, but the file has 250 pictures")):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own errors
            code = exc.code
        assert code == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0] and "Traceback" not in err[0], (argv, err)


def test_training_on_the_first_pictures_of_a_file_keeps_their_order_and_says_how_many(tmp_path, capsys):
    """kejia train --images N (Fig. 4's sweep): the first N pictures, whole kitchens first; the
    provenance counts N."""
    import json

    from kejia_bt.cli import main

    data = tmp_path / "toy.h5"
    dataset.write(data, *toy(250))
    first = dataset.read(data).first(100)
    assert len(first) == 100 and first.episode.max() == 3 and first.attrs["target"] == "button"
    out = tmp_path / "w.pt"
    assert main(["train", str(data), "--images", "100", "--epochs", "1", "--out", str(out), "--quiet"]) == 0
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["data"]["images"] == 100 and meta["report"]["train_images"] + meta["report"]["val_images"] == 100


def test_the_weights_keep_the_field_of_view_their_pictures_were_taken_with(tmp_path):
    """The end-to-end loop renders its pictures as its weights were trained (the grasps' wide
    field, the press's narrow one): the data's ``fov`` is the weights' ``meta["fov"]``; data
    without one (made before it was recorded) leaves it to the camera's own (None)."""
    from kejia_bt.cli import main
    from sim.end_to_end.network import load

    cols, attrs = toy(50)
    wide, plain = tmp_path / "wide.h5", tmp_path / "plain.h5"
    dataset.write(wide, cols, attrs | {"fov": 1.3})
    dataset.write(plain, cols, attrs)
    for data in (wide, plain):
        assert main(["train", str(data), "--epochs", "1", "--out", str(data.with_suffix(".pt")), "--quiet"]) == 0
    assert load(wide.with_suffix(".pt"))[1]["fov"] == pytest.approx(1.3)
    assert load(plain.with_suffix(".pt"))[1]["fov"] is None


def test_the_blind_guess_s_loss_is_what_the_previous_move_alone_tells():
    from sim.end_to_end.train import previous_move_loss

    prev = np.repeat(np.arange(5), 40)
    assert previous_move_loss(prev, prev, np.ones(5)) == pytest.approx(0.0, abs=1e-9)  # the label is the previous move
    labels = np.tile(np.arange(5), 40)  # every label as often after every previous move
    assert previous_move_loss(prev, labels, np.ones(5)) == pytest.approx(np.log(5))


def test_a_start_that_learns_nothing_from_the_pictures_starts_again_from_the_next_seed():
    """Pictures that say nothing (noise, labels drawn at random): every start levels off at the
    blind guess's loss, training starts again ``restarts`` times and the report says so."""
    from sim.end_to_end.train import TrainConfig, train

    cols, _attrs = toy(100)
    rng = np.random.default_rng(1)
    cols["images"] = rng.integers(0, 255, cols["images"].shape).astype(np.uint8)
    cols["labels"] = rng.integers(0, 5, 100).astype(np.int8)
    _net, report = train(cols["images"], cols["depth"], cols["labels"], cols["prev_actions"], cols["episode"],
                         TrainConfig(epochs=8, stuck_shown=150, restarts=2, seed=5), progress=False)
    assert report["restarts"] == 2 and report["seed"] == 7
    assert report["epochs"] == 8  # (the last start runs to the end)
