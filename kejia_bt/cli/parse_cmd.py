"""``kejia parse "SENTENCE" --domain DOMAIN [--instance INSTANCE] [--json]``: a command in ASP.

Prints goals as ``goal(F).``, constraints as rules over step ``t`` and facts as ``h(F,0).``, each
with the span of the clause it came from (as an ASP comment, so the output is a program), then
the paraphrase. Facts replace what they exclude by the domain's own state constraints: a comment
line says what they change in the instance's prior state ("-on(cup,table) +on(cup,counter)").
A command that is not understood, or facts that cannot hold together, print one line and exit 2.
"""

from __future__ import annotations

import json


def add_parser(sub) -> None:
    p = sub.add_parser("parse", help="understand an English command: goals, constraints and facts in ASP")
    p.add_argument("sentence", help='the command, e.g. "heat the popcorn, but don\'t put the cup on the counter"')
    p.add_argument("--domain", required=True, help="the domain file (its words are in DOMAIN.lexicon.toml beside it)")
    p.add_argument("--instance", default=None, help="the instance whose things are meant (default: the lexicon's)")
    p.add_argument("--lexicon", default=None, help="the lexicon (default: DOMAIN.lexicon.toml beside the domain)")
    p.add_argument("--json", action="store_true", help="print the command as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from kejia_bt.nlu import load_world, parse_command
    from kejia_bt.planning.state import WorldState

    command = parse_command(args.sentence, args.domain, args.instance, lexicon=args.lexicon)
    removed: list[str] = []
    added: list[str] = []
    if command.facts:  # what they exclude goes, by the domain's own state constraints
        world = load_world(args.domain, args.instance, args.lexicon)
        removed, added = command.changes(WorldState(world.initial))
    if args.json:
        data = command.to_json()
        if command.facts:
            data["state_change"] = {"removed": removed, "added": added}
        print(json.dumps(data, indent=2))
        return 0
    print(command.to_asp())
    if command.facts:
        change = " ".join([*(f"-{f}" for f in removed), *(f"+{f}" for f in added)])
        print(f"% the facts change the prior state: {change or 'nothing (it holds already)'}")
    print(f"% {command.paraphrase}")
    return 0
