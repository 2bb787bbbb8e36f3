"""``kejia check DOMAIN [INSTANCE]``: validate a domain against the contract of domains/README.md."""

from __future__ import annotations

import sys

from kejia_bt.planning.check import check


def add_parser(sub) -> None:
    p = sub.add_parser("check", help="validate a domain (and that an instance solves)")
    p.add_argument("domain")
    p.add_argument("instance", nargs="?")
    p.add_argument("--strict", action="store_true", help="treat clingo's warnings (undefined atoms) as errors")
    p.set_defaults(func=run)


def run(args) -> int:
    report = check(args.domain, args.instance, strict=args.strict)
    for warning in report.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if report.ok:
        print(f"OK {args.domain}{' ' + args.instance if args.instance else ''}: {report.summary}")
        return 0
    for problem in report.problems:
        print(problem, file=sys.stderr)
    print(f"{len(report.problems)} problem(s) in {args.domain}", file=sys.stderr)
    return 2
