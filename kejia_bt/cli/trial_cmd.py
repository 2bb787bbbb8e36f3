"""``kejia trial KIND``: one trial (a skill, by a method, under a condition) run here alone, as
``kejia eval`` runs it in a worker: to replay an episode of a trial suite, or try a method.

    kejia trial press --method open_loop --condition pushed --seed 3 --param start_within_m=2

Prints the outcome, the reason and the trial's measurements; exit 0 when it succeeded, 1 when
not, 2 for a bad kind, method, condition or parameter.
"""

from __future__ import annotations

import json
import time

from kejia_bt.errors import KejiaError, one_line, quoted
from kejia_bt.inputs import whole_number


def add_parser(sub) -> None:
    p = sub.add_parser("trial", help="run one trial (a skill by a method under a condition) here, as kejia eval does")
    p.add_argument("kind", metavar="KIND", help="a trial kind (kejia trial --list names them)", nargs="?")
    p.add_argument("--method", help="default: the kind's first")
    p.add_argument("--condition", help="default: the kind's first")
    p.add_argument("--seed", type=whole_number(0, 2**31 - 1), default=0)
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="a parameter of the kind (repeatable)")
    p.add_argument("--list", action="store_true", help="the trial kinds, their methods, conditions and parameters")
    p.add_argument("--json", action="store_true", help="the whole record as JSON")
    p.set_defaults(func=run)


def _value(name: str, text: str, default):
    if isinstance(default, bool):
        if text.lower() in ("true", "1", "yes"):
            return True
        if text.lower() in ("false", "0", "no"):
            return False
        raise KejiaError(f"--param {name}={one_line(text, 40)}: expected true or false")
    if isinstance(default, (int, float)):
        try:
            value = float(text)
        except ValueError:
            raise KejiaError(f"--param {name}={one_line(text, 40)}: expected a number") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise KejiaError(f"--param {name}={one_line(text, 40)}: expected a finite number")
        return int(value) if isinstance(default, int) and value.is_integer() else value
    return text


def run(args) -> int:
    from kejia_bt.eval.trials import trial_kind, trial_names

    if args.list or not args.kind:
        names = trial_names()
        if not names:
            print("no trial kinds installed")
        for name in names:
            kind = trial_kind(name)
            params = ", ".join(f"{k}={v}" for k, v in kind.params.items()) or "none"
            print(f"{name}: {kind.description}\n  methods: {', '.join(kind.methods)}\n"
                  f"  conditions: {', '.join(kind.conditions)}\n  parameters: {params}")
        return 0
    kind = trial_kind(args.kind)
    method = args.method or kind.methods[0]
    condition = args.condition or kind.conditions[0]
    if method not in kind.methods:
        raise KejiaError(f"--method {one_line(method, 40)}: the {kind.name} trial's methods are {', '.join(kind.methods)}")
    if condition not in kind.conditions:
        raise KejiaError(f"--condition {one_line(condition, 40)}: the {kind.name} trial's conditions are "
                         f"{', '.join(kind.conditions)}")
    params = dict(kind.params)
    for item in args.param:
        name, eq, text = item.partition("=")
        if not eq:
            raise KejiaError(f"--param {one_line(item, 40)}: expected NAME=VALUE")
        if name not in kind.params:
            raise KejiaError(f"--param {quoted(name, 40)}: the {kind.name} trial has no such parameter "
                             f"(it has: {', '.join(kind.params) or 'none'})")
        params[name] = _value(name, text, kind.params[name])
    start = time.perf_counter()
    out = kind.run(seed=args.seed, method=method, condition=condition, **params)
    out.setdefault("wall_s", round(time.perf_counter() - start, 2))
    if args.json:
        print(json.dumps(out, indent=1, default=str))
    else:
        verdict = "success" if out.get("success") else f"failed: {out.get('reason', '')}"
        extra = {k: v for k, v in out.items() if k not in ("success", "reason") and not isinstance(v, (list, dict))}
        print(f"{kind.name} {method} {condition} seed {args.seed}: {verdict}")
        print("  " + ", ".join(f"{k} {v}" for k, v in extra.items()))
    return 0 if out.get("success") else 1
