"""``kejia plan DOMAIN INSTANCE``: print the shortest plan with its predicted states."""

from __future__ import annotations

import json
import sys

from kejia_bt.cli.common import add_ground_timeout, constraint, fluent, grounding_limits, horizon, seconds
from kejia_bt.errors import DomainError, one_line
from kejia_bt.planning.plan import Constraint, Plan
from kejia_bt.planning.planner import DEFAULT_HORIZON, MAX_HORIZON, Planner


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan from an instance's state to its goals (or --goal ...)")
    p.add_argument("domain")
    p.add_argument("instance")
    p.add_argument("--goal", action="append", default=[], type=fluent, metavar="F",
                   help="a goal fluent (repeatable; replaces the instance's goals)")
    p.add_argument("--constraint", action="append", default=[], type=constraint, metavar="RULE",
                   help="a user constraint over step t, e.g. ':- occurs(open(oven),t).'")
    p.add_argument("--horizon", type=horizon, default=DEFAULT_HORIZON,
                   help=f"most steps to try, 1 to {MAX_HORIZON} (default %(default)s)")
    p.add_argument("--timeout", type=seconds, default=None, metavar="S", help="seconds for the search")
    p.add_argument("--strict", action="store_true", help="treat clingo's warnings (undefined atoms) as errors")
    add_ground_timeout(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)

def plan_to_json(result) -> dict:
    if isinstance(result, Plan):
        return {
            "status": result.status.value,
            "goals": list(result.goals),
            "constraints": [c.rule for c in result.constraints],
            "elapsed_s": result.elapsed,
            "initial": sorted(result.initial.fluents),
            "steps": [
                {"t": s.index, "action": s.action, "occurs": str(s), "added": sorted(s.added), "removed": sorted(s.removed), "state": sorted(s.after.fluents)}
                for s in result.steps
            ],
        }
    return {"status": result.status.value, "explanation": result.explanation, "horizon": result.horizon, "core": list(result.core), "elapsed_s": result.elapsed}

def format_plan(plan: Plan) -> str:
    lines = [f"plan: {len(plan)} steps, found in {plan.elapsed * 1000:.1f} ms", f"  s0: {' '.join(sorted(plan.initial.fluents))}"]
    for step in plan.steps:
        change = " ".join([*(f"+{f}" for f in sorted(step.added)), *(f"-{f}" for f in sorted(step.removed))])
        lines.append(f"occurs({step.action},{step.index}).")
        lines.append(f"  s{step.index}: {change or '(no change)'}")
    lines.append(f"final: {' '.join(sorted(plan.final.fluents))}")
    return "\n".join(lines)

def run(args) -> int:
    with grounding_limits(args):
        planner = Planner(args.domain, args.instance, strict=args.strict)
        for warning in planner.warnings:
            print(one_line(f"kejia plan: warning: {warning}"), file=sys.stderr)
        goals = planner.check_fluents(args.goal, "--goal") if args.goal else None
        if goals is None and not planner.goals:
            raise DomainError(f"{args.instance}:1:1: the instance has no goal(F). fact: give one, or --goal F")
        result = planner.plan(
            goals=goals,
            constraints=[Constraint(c, origin="--constraint") for c in args.constraint],
            horizon=args.horizon,
            timeout=args.timeout,
        )
    if args.json:
        print(json.dumps(plan_to_json(result), indent=2))
    elif isinstance(result, Plan):
        print(format_plan(result))
    else:
        print(result.explanation)
    return 0 if result.ok else 1
