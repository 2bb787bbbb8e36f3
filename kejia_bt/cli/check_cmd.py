"""``kejia check DOMAIN [INSTANCE]``: validate a domain against the contract of domains/README.md.

The lexicon beside the domain (``DOMAIN.lexicon.toml``, or ``--lexicon FILE``), when there is
one, is checked too, against the domain and the instance (without INSTANCE, the lexicon's own
``[domain] instance`` serves both checks): its
form (kejia_bt/nlu/LEXICON.md) and that its words mean fluents, actions and static atoms of the
domain. Each problem is one located line (``file:line: key: ...``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from kejia_bt.cli.common import add_ground_timeout, grounding_limits
from kejia_bt.errors import KejiaError, one_line
from kejia_bt.planning.check import check


def add_parser(sub) -> None:
    p = sub.add_parser("check", help="validate a domain (and that an instance solves)")
    p.add_argument("domain")
    p.add_argument("instance", nargs="?")
    p.add_argument("--strict", action="store_true", help="treat clingo's warnings (undefined atoms) as errors")
    add_ground_timeout(p)
    p.add_argument("--lexicon", default=None, metavar="FILE.toml",
                   help="the domain's lexicon (default: DOMAIN.lexicon.toml beside it, if there is one)")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.instance is None:  # the instance the domain's lexicon names, if any
        args.instance = _lexicon_instance(args)
    with grounding_limits(args):
        report = check(args.domain, args.instance, strict=args.strict)
    for warning in report.warnings:
        print(one_line(f"warning: {warning}"), file=sys.stderr)
    # (a domain or instance that cannot be read is one problem, not one more for the lexicon too)
    lexicon, lexicon_problems = _check_lexicon(args) if report.ok else (None, [])
    if report.ok and not lexicon_problems:
        print(f"OK {args.domain}{' ' + args.instance if args.instance else ''}: {report.summary}")
        if lexicon:
            print(f"OK {lexicon}: {lexicon_summary(args)}")
        return 0
    for problem in [*report.problems, *lexicon_problems]:
        print(one_line(problem), file=sys.stderr)
    where = f"{args.domain} and {lexicon}" if lexicon_problems else args.domain
    print(one_line(f"{len(report.problems) + len(lexicon_problems)} problem(s) in {where}"), file=sys.stderr)
    return 2


def _check_lexicon(args) -> tuple[Path | None, list[str]]:
    """The lexicon checked (None if the domain has none) and its problems."""
    from kejia_bt.nlu.lexicon import check_lexicon, lexicon_path, load_world

    path = Path(args.lexicon) if args.lexicon else lexicon_path(args.domain)
    if not path.is_file() and not args.lexicon:
        return None, []
    try:
        world = load_world(args.domain, args.instance, path)
        from kejia_bt.nlu.grammar import Language

        Language.of(world)  # the grammar it makes
    except KejiaError as exc:
        return path, [str(exc)]
    return path, check_lexicon(world)


def _lexicon_instance(args) -> str | None:
    """The ``[domain] instance`` a lexicon names (read leniently: the lexicon may be broken)."""
    import re

    from kejia_bt.nlu.lexicon import lexicon_path

    path = Path(args.lexicon) if args.lexicon else lexicon_path(args.domain)
    try:
        if not path.is_file():
            return None
    except OSError:  # (a name too long: the domain's own check says what is wrong)
        return None
    m = re.search(r'^\s*instance\s*=\s*"([^"]+)"', path.read_bytes().decode("utf-8", "replace"), re.M)
    return str(path.parent / m.group(1)) if m else None


def lexicon_summary(args) -> str:
    from kejia_bt.nlu.lexicon import lexicon_path, load_world

    world = load_world(args.domain, args.instance, args.lexicon or lexicon_path(args.domain))
    things = [e for e in world.entities.values() if e.const != "robot"]
    return (f"{len(world.lexicon.verbs)} verb meanings, {len(things)} things, "
            f"{len(world.lexicon.states) + len(world.lexicon.relations)} states and relations fit the domain")
