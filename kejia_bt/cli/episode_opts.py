"""What ``kejia run`` records and shows of a run: ``--log`` (an episode record), ``--frames``,
``--btlog`` (Groot2's FileLogger2 file), ``--view`` (the web viewer, live) and ``--groot`` (a
live publisher Groot2 connects to)."""

from __future__ import annotations

import sys
from pathlib import Path

from kejia_bt.errors import KejiaError
from kejia_bt.inputs import number, output_file, whole_number


def add_options(p) -> None:
    p.add_argument("--frames", type=number(0.0, 100.0, "a rate in Hz", low_open=True), default=None, metavar="HZ",
                   help="camera pictures per second of world time in the --log episode (world kinds with a camera: sapien)")
    p.add_argument("--btlog", metavar="FILE.btlog", type=output_file(".btlog"),
                   help="write BehaviorTree.CPP's FileLogger2 file (opens in Groot2)")
    p.add_argument("--view", action="store_true", help="watch the run live in a web page on 127.0.0.1 (kejia view)")
    p.add_argument("--port", type=whole_number(0, 65535), default=8765, metavar="N",
                   help="--view: the port (0: any free one; default %(default)s)")
    p.add_argument("--groot", action="store_true",
                   help="publish the tree to Groot2 live (ZeroMQ REP 1667, PUB 1668; needs pyzmq)")


def header(args, kind, world, goals=(), constraints=(), facts=()) -> dict:
    """The ``Run`` line of the episode record: what ran, with the executive's options (and the
    goals, constraints and facts of ``--say``, which a replay applies again)."""
    return {
        "tree": args.tree, "world": kind.name, "seed": getattr(args, "seed", None), "scenario": args.scenario,
        "dt": float(getattr(world, "dt", 0.05)),
        "options": {"max_replans": args.max_replans, "time_limit": args.time_limit,
                    "ticks_per_action": args.ticks_per_action, "strict": bool(args.strict),
                    "goals": list(goals), "facts": list(facts),
                    "constraints": [{"rule": c.rule, "label": c.label} for c in constraints]},
    }


class Outputs:
    """The recorder and the viewers a run asked for; ``None`` of them when none was asked."""

    def __init__(self, args, kind, world, goals=(), constraints=(), facts=()) -> None:
        from kejia_bt.episode.record import EpisodeRecorder

        self.args = args
        self.server = None
        self.groot = None
        self.recorder = None
        if args.frames is not None and not args.log:
            raise KejiaError("--frames needs --log FILE.jsonl (the frames go into the episode record)")
        if args.frames is not None and kind.camera is None:
            raise KejiaError(f"--frames: the {kind.name} world has no camera (use --world sapien)")
        if not (args.log or args.btlog or args.view or args.groot):
            return
        if args.groot:
            from kejia_bt.episode.groot import GrootPublisher

            self.groot = GrootPublisher()  # the ports are taken now: a busy one is bad input, before the run
        if args.view:
            from kejia_bt.viewer.server import ViewerServer

            try:
                self.server = ViewerServer(port=args.port, live=True, title=f"kejia run {args.tree}")
            except KejiaError:
                self.close_viewers()
                raise
        self.recorder = EpisodeRecorder(args.log, header(args, kind, world, goals, constraints, facts), keep=bool(args.btlog or args.view or args.groot),
                                        camera=kind.camera if args.frames else None, frame_rate=args.frames)
        if self.server is not None:
            self.recorder.listeners.append(self.server.push)
            self.server.start()
            print(f"viewer: {self.server.url}", file=sys.stderr, flush=True)

    def attach(self, root, executive) -> None:
        if self.recorder is not None:
            self.recorder.attach(root, executive)
        if self.groot is not None:
            self.groot.attach(self.recorder)

    def tick(self, root, world) -> None:
        if self.recorder is not None:
            self.recorder.tick(root, world)

    def discard(self) -> None:
        if self.recorder is not None:
            self.recorder.discard()
        self.close_viewers()

    def close(self) -> None:
        if self.recorder is None:
            return
        self.recorder.close()
        if self.args.btlog:
            from kejia_bt.episode.btlog import write_btlog

            write_btlog(self.recorder.lines, Path(self.args.btlog))
            print(f"wrote {self.args.btlog}", file=sys.stderr)

    def close_viewers(self) -> None:
        if self.server is not None:
            self.server.stop()
            self.server = None
        if self.groot is not None:
            self.groot.close()
            self.groot = None
