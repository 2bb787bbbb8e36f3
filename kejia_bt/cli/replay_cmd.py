"""``kejia replay EPISODE``: re-drive the executive from a recorded run; ``DIR --check``: many."""

from __future__ import annotations

import sys
from pathlib import Path

from kejia_bt.errors import KejiaError


def add_parser(sub) -> None:
    p = sub.add_parser("replay", help="re-drive the executive from an episode record (kejia run --log) and compare its decisions")
    p.add_argument("episode", metavar="EPISODE", help="an episode record (.jsonl or .jsonl.gz), or with --check a folder of them")
    p.add_argument("--check", action="store_true",
                   help="replay every record of a folder (or one file): exit 1 naming the first divergence by tick and node")
    p.add_argument("--tree", metavar="FILE", help="the tree to replay (default: the one the record names)")
    p.set_defaults(func=run)


def _episodes(path: Path, check: bool) -> list[Path]:
    if not path.exists():
        raise KejiaError(f"{path}: no such file or folder")
    if path.is_dir():
        if not check:
            raise KejiaError(f"{path}: is a folder: give one episode record, or --check to replay all in it")
        found = sorted([*path.glob("*.jsonl"), *path.glob("*.jsonl.gz")])
        if not found:
            raise KejiaError(f"{path}: no episode records (*.jsonl, *.jsonl.gz) in the folder")
        return found
    return [path]


def run(args) -> int:
    from kejia_bt.episode.record import load_episode
    from kejia_bt.episode.replay import replay

    paths = _episodes(Path(args.episode), args.check)
    episodes = [load_episode(p) for p in paths]  # all read (and checked) before any is replayed
    diverged = 0
    for episode in episodes:
        result = replay(episode, tree=args.tree)
        took = result.recorded_wall_s
        timing = f"replayed in {result.wall_s * 1000:.0f} ms" + (f", the run took {took:.2f} s" if took is not None else "")
        name = episode.path
        if result.same:
            print(f"same    {name}: {result.ticks} ticks, {result.replans} replans, {result.outcome} ({timing})")
        else:
            diverged += 1
            print(f"differs {name}: {result.divergence} ({timing})")
        sys.stdout.flush()
    if len(episodes) > 1:
        print(f"{len(episodes) - diverged} of {len(episodes)} records replayed with the same decisions")
    return 1 if diverged else 0
