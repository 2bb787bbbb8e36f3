"""``kejia sim snapshot [--seed N] [--out DIR]``: pictures of the simulated kitchen from every camera.

The simulator (sapien, mani_skill, the ``sim`` package) is imported inside :func:`run` only, so
the rest of the CLI works without it.
"""

from __future__ import annotations

import sys

from kejia_bt.errors import KejiaError


def add_parser(sub) -> None:
    p = sub.add_parser("sim", help="the simulated kitchen (needs the sim extra)")
    actions = p.add_subparsers(dest="sim_command", required=True)
    snap = actions.add_parser("snapshot", help="write PNGs from the head, gripper and overview cameras")
    snap.add_argument("--seed", type=int, default=0, help="episode seed (default %(default)s)")
    snap.add_argument("--out", default="snapshots", metavar="DIR", help="folder for the PNGs (default %(default)s)")
    snap.add_argument("--button-distance", type=float, default=0.10, metavar="M",
                      help="staged gripper distance from the oven's button (default %(default)s m)")
    p.set_defaults(func=run)


def _load_sim():
    try:
        import sim  # noqa: F401
        from sim import snapshot
    except ImportError as exc:
        raise KejiaError(f"the simulator is not installed ({exc}); install the project's 'sim' extra") from None
    return snapshot


def run(args) -> int:
    snapshot = _load_sim()
    try:
        paths = snapshot.snapshot(seed=args.seed, out=args.out, button_distance=args.button_distance,
                                  log=lambda msg: print(msg, file=sys.stderr))
    except RuntimeError as exc:
        if "rendering device" in str(exc):
            raise KejiaError(f"{exc}: run 'bash scripts/system.d/10-vulkan.sh' to install a Vulkan driver") from None
        raise
    for path in paths:
        print(path)
    return 0
