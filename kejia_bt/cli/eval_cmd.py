"""``kejia eval SUITE.toml``: a suite's episodes (trees x worlds x scenarios x seeds) on Ray.

Writes ``OUT/results.jsonl`` (one record per episode, as it ends), then ``OUT/report.md``,
``OUT/report.png`` and ``OUT/summary.json``. A rerun with the same output folder skips the
episodes already recorded. The suite format: :mod:`kejia_bt.eval.suite`; generated
disturbances: :mod:`kejia_bt.eval.generate`; the workers: :mod:`kejia_bt.eval.runner`.
Exit 0 when every episode ended as expected, 1 when one did not (or crashed, hung, leaked),
2 for a bad suite file.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from kejia_bt.errors import KejiaError, one_line
from kejia_bt.inputs import whole_number


def add_parser(sub) -> None:
    p = sub.add_parser("eval", help="run a suite of episodes (trees x worlds x scenarios x seeds) on Ray")
    p.add_argument("suite", metavar="SUITE.toml")
    p.add_argument("--out", metavar="FOLDER", help="where results go (default: eval-out/ and the suite's name)")
    p.add_argument("--address", metavar="ADDR",
                   help="an existing Ray cluster: auto, or ray://HOST:PORT (default: a local one, a worker per core)")
    p.add_argument("--workers", type=whole_number(1, 4096), metavar="N",
                   help="workers of the shared pool (default: one per core)")
    p.add_argument("--retry", action="store_true", help="run again the episodes recorded as crashed or hung")
    p.add_argument("--run", action="append", metavar="NAME", dest="runs",
                   help="only the suite's [[run]] of this name (repeatable)")
    p.add_argument("--limit", type=whole_number(1, 1_000_000), metavar="N",
                   help="run only the first N episodes of the suite (a quick look)")
    p.set_defaults(func=run)


def _check_inputs(suite) -> None:
    """Every tree and scenario file of the suite read once here: a fault is one located line
    before any worker starts."""
    from kejia_bt.cli.run_cmd import _plan_nodes
    from kejia_bt.trees import load_tree
    from kejia_bt.worlds.scenario import load_scenario

    for run in suite.runs:
        for tree in run.trees:
            if not _plan_nodes(load_tree(tree)):
                raise KejiaError(f"{tree}:1: the tree has no <Plan> node: the world needs a domain")
        for scenario in run.scenarios:
            if scenario is not None:
                load_scenario(scenario)


def run(args) -> int:
    from kejia_bt.eval.suite import load_suite

    suite = load_suite(args.suite)
    if args.runs:
        names = [r.name for r in suite.runs]
        for name in args.runs:
            if name not in names:
                raise KejiaError(f"--run {one_line(name, 60)}: {args.suite} has no run of that name "
                                 f"(runs: {', '.join(names)})")
        suite.runs[:] = [r for r in suite.runs if r.name in args.runs]
    _check_inputs(suite)
    try:
        import ray  # noqa: F401
    except ImportError:
        raise KejiaError("kejia eval needs Ray: pip install -e '.[eval]'") from None
    from kejia_bt.eval.report import summary, write_report
    from kejia_bt.eval.runner import Options, evaluate

    out = Path(args.out) if args.out else Path("eval-out") / Path(args.suite).stem
    if out.exists() and not out.is_dir():
        raise KejiaError(f"--out {out}: is a file, not a folder")
    records = evaluate(suite, Options(out=out, address=args.address, workers=args.workers, retry=args.retry,
                                      limit=args.limit))
    command = "kejia eval " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if sys.argv[1:2] == ["eval"] else \
        f"kejia eval {shlex.quote(args.suite)} --out {shlex.quote(str(out))}"
    report, picture = write_report(records, out, title=f"{Path(args.suite).name}: {suite.description}".rstrip(": "),
                                   command=command)
    s = summary(records)
    print(f"{s['episodes']} episodes: {s['success']} succeeded, {s['correct']} as expected; "
          f"{s['crash']} crashed, {s['hang']} hung, {s['leak']} leaked")
    for g in s["memory_growth"]:
        print(f"memory of worker {g['pid']} ({g['run']}, {g['episodes']} episodes): "
              f"{g['early_mb']:.1f} -> {g['late_mb']:.1f} MB ({g['growth_pct']:+.2f} %; second half "
              f"{g['second_half_pct']:+.2f} %)")
    print(f"wrote {report}" + (f" and {picture}" if picture else ""))
    return 0 if s["correct"] == s["episodes"] else 1
