"""Collect labelled gripper-camera pictures round a target: kejia collect TARGET (needs the sim extra).

A plugin command of ``kejia`` (entry point ``collect`` of ``kejia_bt.commands``)::

    kejia collect button [--images 3000] [--out button.h5] [--radius 0.05] [--seed 0] [--tolerance 0.0025]
                  [--no-background] [--no-light] [--no-camera] [--no-gripper] [--num-envs 1] [--quiet]

Writes the HDF5 file of :mod:`sim.end_to_end.dataset` and prints its summary (pictures a
second, labels). Exit 2 on bad input, one line.
"""

from __future__ import annotations

import shlex
import sys

from kejia_bt.errors import KejiaError
from kejia_bt.inputs import number, output_file, output_problem, whole_number

TARGETS = ("button", "cup", "bottle", "pen")  # (sim.end_to_end.targets.TARGETS, without importing the simulator)


def add_parser(sub) -> None:
    p = sub.add_parser("collect", help="labelled gripper-camera pictures round a target (the end-to-end layer's data)")
    p.add_argument("target", choices=TARGETS, help="what the pictures are taken round")
    p.add_argument("--images", type=whole_number(1, 1_000_000), default=3000, metavar="N",
                   help="pictures to take (default %(default)s)")
    p.add_argument("--out", type=output_file(".h5", ".hdf5"), metavar="FILE.h5", help="the data file (default TARGET.h5)")
    p.add_argument("--radius", type=number(0.005, 0.2, "a distance in metres"), default=0.05, metavar="M",
                   help="the hand's working point at most this far in front of the target (default %(default)s m)")
    p.add_argument("--seed", type=whole_number(0, 2**31 - 1), default=0, help="seed of poses and randomisation (default %(default)s)")
    p.add_argument("--tolerance", type=number(0.0002, 0.02, "a distance in metres"), default=0.0025, metavar="M",
                   help="sideways error within which a picture's move is go (default %(default)s m)")
    p.add_argument("--image-size", type=int, choices=(64, 128), default=64, metavar="S",
                   help="pictures of S x S pixels: 64 (the small gripper camera) or 128 (the main one: twice the "
                        "detail, the network four times the work; default %(default)s)")
    p.add_argument("--fov", type=number(0.2, 2.5, "an angle in radians"), metavar="RAD",
                   help="the gripper camera's vertical field of view for the pictures (default: the target's: "
                        "1.3 for the grasps, 0.8 for the button)")
    p.add_argument("--pressed-button", action="store_true",
                   help="show the button pushed in at the contact (measured worse under pushes: off by default)")
    p.add_argument("--no-background", action="store_true", help="no background colour randomisation")
    p.add_argument("--no-light", action="store_true", help="no light randomisation")
    p.add_argument("--no-camera", action="store_true", help="no randomisation of the gripper camera's mount")
    p.add_argument("--no-gripper", action="store_true",
                   help="the hand left out of the pictures (the ablation 'without the gripper in the field of view')")
    p.add_argument("--num-envs", type=whole_number(1, 4096), default=1, metavar="N",
                   help="kitchens at once on ManiSkill's GPU backend (needs CUDA; default %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        from sim.end_to_end.collect import CollectConfig, collect
    except ImportError as exc:
        raise KejiaError(f"the simulator is not installed ({exc}); install the project's 'sim' extra") from None
    out = args.out or f"{args.target}.h5"
    problem = None if args.out else output_problem(out, (".h5",))
    if problem:
        raise KejiaError(f"the default output: {problem} (give --out)")
    config = CollectConfig(target=args.target, images=args.images, radius=args.radius, seed=args.seed,
                           randomize_background=not args.no_background, randomize_light=not args.no_light,
                           randomize_camera=not args.no_camera, show_gripper=not args.no_gripper, num_envs=args.num_envs,
                           pressed_button=args.pressed_button, tolerance=args.tolerance,
                           image_size=args.image_size, fov=args.fov)
    command = "kejia collect " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if len(sys.argv) > 2 else f"kejia collect {args.target}"
    try:
        attrs = collect(config, out, command=command, progress=not args.quiet)
    except RuntimeError as exc:
        if "rendering device" in str(exc):
            raise KejiaError(f"{exc}: run 'bash scripts/system.d/10-vulkan.sh' to install a Vulkan driver") from None
        raise
    s = attrs["collect_seconds"]
    counts = ", ".join(f"{k} {v}" for k, v in attrs["label_counts"].items())
    print(f"{args.images} pictures of the {args.target} in {s:.1f} s ({args.images / s:.0f} a second, start-up included); "
          f"labels: {counts}")
    print(out)
    return 0
