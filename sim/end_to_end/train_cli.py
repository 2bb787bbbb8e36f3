"""Train the end-to-end network on a data file of kejia collect: kejia train DATA.h5 (needs the learn extra).

A plugin command of ``kejia`` (entry point ``train`` of ``kejia_bt.commands``)::

    kejia train button.h5 [--out button.pt] [--images N] [--pretrained W.pt] [--lr 1e-3] [--epochs 30]
                [--time-limit 110] [--seed 0] [--architecture kejia|levine] [--quiet]

Writes the weights (``.pt``) and their provenance (the same name, ``.json``: the command, the
data file's seed and commit, this commit, the accuracies). The learning rate is 1e-3 from
scratch, the paper's 1e-6 when fine-tuning ``--pretrained`` weights, unless ``--lr`` says.
Exit 2 on bad input (a missing or corrupt data or weights file, a bad flag), one line.
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from kejia_bt.errors import KejiaError
from kejia_bt.inputs import number, output_file, output_problem, whole_number


def add_parser(sub) -> None:
    p = sub.add_parser("train", help="train the end-to-end network on a data file of kejia collect")
    p.add_argument("data", metavar="DATA.h5", help="a data file of kejia collect")
    p.add_argument("--out", type=output_file(".pt"), metavar="W.pt", help="the weights file (default DATA with .pt)")
    p.add_argument("--images", type=whole_number(1, 100_000_000), metavar="N",
                   help="train on the data's first N pictures only (default all; the sweep of Fig. 4)")
    p.add_argument("--pretrained", metavar="W.pt", help="start from these weights (fine-tuning)")
    p.add_argument("--lr", type=number(0.0, 1.0, "a learning rate", low_open=True), metavar="RATE",
                   help="learning rate (default 1e-3, or 1e-6 with --pretrained)")
    p.add_argument("--epochs", type=whole_number(1, 10_000), default=30, help="epochs at most (default %(default)s)")
    p.add_argument("--time-limit", type=number(1.0, 86_400.0, "seconds"), default=110.0, metavar="S",
                   help="seconds of training at most (default %(default)s)")
    p.add_argument("--seed", type=whole_number(0, 2**31 - 1), default=0, help="seed of the initial weights and batches")
    p.add_argument("--architecture", choices=("kejia", "levine"), default="kejia",
                   help="the network: ours (default), or Levine et al.'s structure (Table 2's full end-to-end baseline)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        import numpy as np

        from sim.end_to_end.collect import commit
        from sim.end_to_end.dataset import read
        from sim.end_to_end.labels import MOVES
        from sim.end_to_end.network import load, save
        from sim.end_to_end.train import TrainConfig, train
    except ImportError as exc:
        raise KejiaError(f"torch or h5py is not installed ({exc}); install the project's 'learn' extra") from None
    out = args.out or str(Path(args.data).with_suffix(".pt"))
    problem = None if args.out else output_problem(out, (".pt",))
    if problem:
        raise KejiaError(f"the default output: {problem} (give --out)")
    if args.pretrained:
        load(args.pretrained)  # a bad weights file: one line before the data is read
    data = read(args.data)
    if args.images is not None:
        if args.images > len(data):
            raise KejiaError(f"{args.data}: --images {args.images}, but the file has {len(data)} pictures")
        data = data.first(args.images)
    config = TrainConfig(epochs=args.epochs, lr=args.lr, time_limit=args.time_limit, seed=args.seed,
                         pretrained=args.pretrained, architecture=args.architecture)
    net, report = train(data.images, data.depth, data.labels, data.prev_actions, data.episode, config, progress=not args.quiet)
    command = "kejia train " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if len(sys.argv) > 2 else f"kejia train {args.data}"
    meta = {"target": data.attrs["target"], "fov": data.attrs.get("fov"), "command": command, "data": {k: data.attrs[k] for k in (
        "target", "seed", "radius", "side", "contact_range", "pressed_button", "tolerance", "randomize_background", "randomize_light",
        "randomize_camera", "show_gripper", "fov", "command", "commit", "collect_seconds") if k in data.attrs} | {"file": Path(args.data).name,
        "images": len(data), "label_counts": dict(zip(MOVES, np.bincount(data.labels, minlength=len(MOVES)).tolist(),
                                                       strict=True))}, "commit": commit(),
        "pretrained": Path(args.pretrained).name if args.pretrained else None,
        "report": {k: v for k, v in report.items() if k != "history"}}
    save(net, out, meta)
    prov = Path(out).with_suffix(".json")
    prov.write_text(json.dumps(meta | {"history": report["history"]}, indent=1) + "\n")
    print(f"{report['epochs']} epochs in {report['seconds']:.0f} s on the {report['device']}: "
          f"validation accuracy {report['val_accuracy']:.1%} (best epoch {report['best_epoch']}), "
          f"training {report['train_accuracy']:.1%}")
    print(out)
    print(prov)
    return 0
