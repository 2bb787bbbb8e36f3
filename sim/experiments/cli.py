"""``kejia experiment NAME``: one of the paper's experiments re-run in the simulated kitchen.

A plugin command of ``kejia`` (entry point ``experiment`` of ``kejia_bt.commands``)::

    kejia experiment table2 [--quick] [--workers N] [--address auto] [--out FOLDER] [--limit N]
    kejia experiment table2 --report      (the report from the episodes recorded so far)
    kejia experiment table1 --weights     (first collects and trains the weights it runs with, when missing)
    kejia experiment --list

Runs the experiment's suite with ``kejia eval`` (its episodes' records in ``FOLDER/NAME/``,
resumed by the same command after a crash or Ctrl-C), then writes ``FOLDER/NAME.md`` (our figures
beside the paper's, the command, the seeds, the commit) and ``FOLDER/NAME.png``. FOLDER is
``bench/results/paper`` (``bench/results/paper/quick`` with ``--quick``). Exit 0 when the report
is written, 2 for a bad name or flag.
"""

from __future__ import annotations

import importlib
import shlex
import sys
from pathlib import Path

from kejia_bt.errors import KejiaError, close_matches, one_line
from kejia_bt.inputs import whole_number


def add_parser(sub) -> None:
    from sim.experiments import EXPERIMENTS

    p = sub.add_parser("experiment", help="re-run one of the paper's experiments in the simulated kitchen")
    p.add_argument("name", nargs="?", metavar="NAME", help=f"one of: {', '.join(EXPERIMENTS)}")
    p.add_argument("--quick", action="store_true", help="the reduced suite (minutes), for a check")
    p.add_argument("--workers", type=whole_number(1, 4096), metavar="N", help="workers (default: one per core)")
    p.add_argument("--address", metavar="ADDR", help="an existing Ray cluster: auto, or ray://HOST:PORT")
    p.add_argument("--out", metavar="FOLDER", help="where the report goes (default bench/results/paper, or its quick/)")
    p.add_argument("--limit", type=whole_number(1, 1_000_000), metavar="N", help="only the suite's first N episodes")
    p.add_argument("--report", action="store_true",
                   help="run nothing: write the report from the episodes already recorded (a part run)")
    p.add_argument("--weights", action="store_true",
                   help="first make the weights the experiment runs with that are missing (kejia collect, kejia train)")
    p.add_argument("--data", metavar="FOLDER", help="where --weights keeps the data it collects (default: a temporary folder)")
    p.add_argument("--list", action="store_true", help="the experiments and their suites")
    p.set_defaults(func=run)


def run(args) -> int:
    from sim.experiments import EXPERIMENTS, RESULTS
    from sim.experiments.report import Context

    if args.list or not args.name:
        for e in EXPERIMENTS.values():
            print(f"{e.name}: {e.title}\n  suite {e.suite.relative_to(RESULTS.parents[2])}, quick "
                  f"{e.quick.relative_to(RESULTS.parents[2])}")
        return 0
    if args.name not in EXPERIMENTS:
        raise KejiaError(f"no experiment {one_line(args.name, 40)!r}{close_matches(args.name, EXPERIMENTS)} "
                         f"(experiments: {', '.join(EXPERIMENTS)})")
    try:
        import ray  # noqa: F401
    except ImportError:
        raise KejiaError("kejia experiment needs Ray: pip install -e '.[eval]'") from None
    from kejia_bt.eval.runner import Options, evaluate
    from kejia_bt.eval.suite import load_suite

    exp = EXPERIMENTS[args.name]
    from sim.experiments import weights

    if args.weights:
        weights.make(exp.name, Path(args.data) if args.data else None, progress=True)
    elif not args.report and (gone := weights.missing(exp.name)):
        raise KejiaError(f"{exp.name}: {len(gone)} weights files it runs with are missing ({gone[0].out}"
                         f"{', ...' if len(gone) > 1 else ''}): add --weights to make them")
    suite_path = exp.quick if args.quick else exp.suite
    folder = Path(args.out) if args.out else (RESULTS / "quick" if args.quick else RESULTS)
    if folder.exists() and not folder.is_dir():
        raise KejiaError(f"--out {folder}: is a file, not a folder")
    suite = load_suite(suite_path)
    records_dir = folder / exp.name
    if args.report:
        from kejia_bt.eval.runner import read_results

        done = read_results(records_dir / "results.jsonl")
        records = [done[e.id] for e in suite.episodes(records_dir, Path.cwd().resolve())[:args.limit] if e.id in done]
    else:
        records = evaluate(suite, Options(out=records_dir, address=args.address, workers=args.workers, limit=args.limit))
    if not records:
        raise KejiaError(f"{exp.name}: no episode finished; nothing to report")
    command = "kejia " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["experiment"] else \
        f"kejia experiment {exp.name}" + (" --quick" if args.quick else "")
    if args.report:  # (the report names the command that ran the episodes)
        command = command.replace(" --report", "")
    ctx = Context(title=exp.title, command=command, suite=suite_path, quick=args.quick,
                  out=folder / f"{exp.name}.md", picture=folder / f"{exp.name}.png",
                  records_path=records_dir / "results.jsonl")
    from sim.experiments.report import header

    module = importlib.import_module(f"sim.experiments.{exp.module}")
    lines = header(ctx, records) + module.report(records, ctx)
    ctx.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {ctx.out} and {ctx.picture}")
    return 0
