"""``kejia view EPISODE``: the web viewer of an episode record, on 127.0.0.1 (``--export`` one file)."""

from __future__ import annotations

import sys

from kejia_bt.inputs import output_file, whole_number


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="show an episode record (kejia run --log) in a local web page")
    p.add_argument("episode", metavar="EPISODE", help="an episode record (.jsonl or .jsonl.gz)")
    p.add_argument("--port", type=whole_number(0, 65535), default=8765, metavar="N",
                   help="the port on 127.0.0.1 (0: any free one; default %(default)s)")
    p.add_argument("--export", metavar="FILE.html", type=output_file(".html"),
                   help="write one self-contained HTML file instead of serving it")
    p.add_argument("--btlog", metavar="FILE.btlog", type=output_file(".btlog"),
                   help="write the record as BehaviorTree.CPP's FileLogger2 file (Groot2) instead of serving it")
    p.set_defaults(func=run)


def run(args) -> int:
    from kejia_bt.episode.record import load_episode

    episode = load_episode(args.episode)
    if args.btlog:
        from kejia_bt.episode.btlog import write_btlog

        write_btlog(episode.lines, args.btlog)
        print(f"wrote {args.btlog}", file=sys.stderr)
        if not args.export:
            return 0
    if args.export:
        from kejia_bt.viewer.server import export_html

        export_html(episode, args.export)
        print(f"wrote {args.export}", file=sys.stderr)
        return 0
    from kejia_bt.viewer.server import ViewerServer

    server = ViewerServer(port=args.port, episode=episode, title=f"kejia view {args.episode}")
    server.start()
    print(f"viewer: {server.url}  (Ctrl-C to stop)", file=sys.stderr, flush=True)
    try:
        server.wait()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0
