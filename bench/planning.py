"""Planning benchmark: the ASP planner's latency, and the ASP planner against Fast Downward.

Run by hand (the tests do not run it), from the repository root::

    .venv/bin/python bench/planning.py           # the full run: about 25 minutes on 2 cores
    .venv/bin/python bench/planning.py --quick   # a smoke test: few repetitions, k <= 2 (under 2 minutes)

It writes ``bench/results/planning.md`` (the tables) and ``bench/results/planning.json`` (every
sample), ``planning_quick.*`` with ``--quick``, and prints one progress line per case:

1. popcorn: first plan (a new ``Planner`` + its first ``plan()``) and replan (``plan(state)`` on
   an existing ``Planner``), medians and p95 over 30 repetitions;
2. replans from perturbed mid-plan states (a person closed the door, moved the cup, ...), and
   random states and goals (kitchen.lp's shortest lengths against the plain domain's);
3. scaling with N extra objects and places;
4. scaling with plan length: k cups to cook and serve back, the ASP planner with and without each
   speed technique (measured in the same run, interleaved) beside Fast Downward through
   unified-planning (lama-first, and A* + LM-cut) on ``bench/fixtures/kitchen_domain.pddl``;
5. issue 15: relevance (grounding only what can matter) against the whole instance grounded, the
   grounding pool, popcorn + up to 200 extra objects, the large flat (``household_large.lp``, 50
   and 200 things), action costs and plan stability, clingo's #project and #heuristic.

Domain variants are built from ``domains/kitchen.lp`` itself: its section
"% ---- redundant constraints" is split at its "% -- (n)" lines and subsections are dropped;
"plain" drops the whole section (the domain as it was before the section). The symmetry-breaking
variant appends ``bench/fixtures/kitchen_symmetry.lp``.

Times are wall clock (what a caller waits) and CPU seconds (this process, plus Fast Downward's
child processes): other processes shared the 2-core machine, and CPU time is the steadier measure.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import re
import resource
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import clingo

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import kejia_bt.planning.planner as PLANNER_MODULE  # noqa: E402
from kejia_bt.planning import Plan, Planner, WorldState  # noqa: E402

DOMAIN = ROOT / "domains" / "kitchen.lp"
POPCORN = ROOT / "domains" / "instances" / "popcorn.lp"
FIXTURES = ROOT / "bench" / "fixtures"
PDDL_DOMAIN = FIXTURES / "kitchen_domain.pddl"
SYMMETRY = FIXTURES / "kitchen_symmetry.lp"
RESULTS = ROOT / "bench" / "results"
SECTION = "% ---- redundant constraints"
K_LIMIT = 60.0  # CPU seconds per k and planner (the machine is shared: wall clock is not steady)
WALL_CAP = 120.0  # wall-clock seconds after which a run is stopped in any case
HORIZON = 80
AHEAD = 8  # the ground_ahead the benchmark recommends


def log(text: str) -> None:
    print(text, flush=True)


def ms(x: float) -> str:
    return f"{x * 1000:.1f}"


def secs(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:.3f}" if x < 10 else f"{x:.1f}"


def median(xs: list[float]) -> float:
    return statistics.median(xs)


def p95(xs: list[float]) -> float:
    """The 95th percentile (nearest rank)."""
    s = sorted(xs)
    return s[max(0, -(-95 * len(s) // 100) - 1)]


def cpu_now() -> float:
    """CPU seconds of this process and of its finished children (Fast Downward runs as children)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


# --- domain variants ------------------------------------------------------------------------


def split_section(text: str) -> tuple[str, str, dict[str, str]]:
    """``(domain before the section, the section's preamble, {"1": subsection text, ...})``."""
    if SECTION not in text:
        raise SystemExit(f"{DOMAIN} has no section {SECTION!r}")
    head, rest = text.split(SECTION, 1)
    chunks = re.split(r"(?m)^(?=% -- \()", SECTION + rest)
    subs = {}
    for chunk in chunks[1:]:
        found = re.match(r"% -- \((\w+)\)", chunk)
        assert found, chunk[:40]
        subs[found.group(1)] = chunk
    return head, chunks[0], subs


class Variants:
    """Domain files for each technique on/off, written to a temporary folder."""

    def __init__(self) -> None:
        self.dir = Path(tempfile.mkdtemp(prefix="kejia-bench-"))
        self.text = DOMAIN.read_text()
        self.head, self.preamble, self.subs = split_section(self.text)

    def with_text(self, text: str, name: str) -> Path:
        """kitchen.lp with ``text`` appended (a #project or #heuristic variant)."""
        path = self.dir / f"kitchen_{name}.lp"
        path.write_text(self.text + "\n" + text + "\n")
        return path

    def path(
        self,
        keep: Iterable[str] | None = None,
        symmetry: bool = False,
        count_mutexes: bool = False,
        rc_from: int | None = None,
    ) -> Path:
        """kitchen.lp with only the subsections in ``keep`` (all: None), plus bench-only edits."""
        keep = sorted(self.subs if keep is None else keep)
        preamble = self.preamble
        if rc_from is not None:
            assert "rc_from(12)." in preamble
            preamble = preamble.replace("rc_from(12).", f"rc_from({rc_from}).")
        text = self.head + ((preamble + "".join(self.subs[k] for k in keep)) if keep else "")
        if symmetry:
            text += "\n" + SYMMETRY.read_text()
        if count_mutexes:  # a suggested edit of two existing rules (quadratic in places)
            for old, new in [
                (":- h(on(O,P), t), h(on(O,Q), t), P < Q.", ":- object(O), #count { P : h(on(O,P), t) } > 1."),
                (":- h(robot_at(P), t), h(robot_at(Q), t), P < Q.", ":- #count { P : h(robot_at(P), t) } > 1."),
            ]:
                assert old in text, old
                text = text.replace(old, new)
        name = "kitchen_" + ("".join(keep) or "plain") + ("_sym" if symmetry else "") + ("_cnt" if count_mutexes else "")
        name += f"_from{rc_from}" if rc_from is not None else ""
        path = self.dir / f"{name}.lp"
        path.write_text(text)
        return path


@dataclass(frozen=True)
class Setup:
    """One way to run the ASP planner: a domain variant and Planner options."""

    name: str
    domain: Path
    ground_ahead: int = 1
    distractors: bool = True  # False: the instance names only the task's objects
    config: str | None = None  # a clingo --configuration preset
    max_k: int = 99  # not run for larger k (to keep the whole run short)
    relevance: bool = True  # False: the whole instance grounded (the planner before issue 15)
    text: str = ""  # ASP added to the domain (a #project or #heuristic variant)
    pooled: bool = False  # a new Planner may take a grounding from the process's pool
    solve: tuple[tuple[str, str], ...] = ()  # clingo configuration: ("solve.project", "project"), ...

    def planner(self, instance: Path | None, extra: str = "") -> TimedPlanner:
        saved = {} if self.pooled else dict(PLANNER_MODULE._POOL)  # (a first plan grounds: the pool is
        PLANNER_MODULE._POOL.clear() if not self.pooled else None  # measured on its own, as "pooled")
        try:
            planner = TimedPlanner(self.domain, instance, extra=extra + self.text, ground_ahead=self.ground_ahead,
                                   config=self.config, relevance=self.relevance)
        finally:
            PLANNER_MODULE._POOL.update(saved)
        for key, value in self.solve:
            group, name = key.split(".")
            setattr(getattr(planner._ctl.configuration, group), name, value)
        return planner


class TimedPlanner(Planner):
    """A Planner that adds up the seconds spent grounding and solving (for the k-cups table)."""

    def __init__(self, *args, config: str | None = None, **kwargs) -> None:
        self.ground_s = 0.0
        self.solve_s = 0.0
        super().__init__(*args, **kwargs)
        if config is not None:  # a clingo preset, as --configuration would set it
            self._ctl.configuration.configuration = config  # type: ignore[union-attr]

    def _ground_to(self, horizon: int) -> None:
        start = time.perf_counter()
        super()._ground_to(horizon)
        self.ground_s += time.perf_counter() - start

    def _solve(self, assumptions, deadline, optimise: bool = False):
        start = time.perf_counter()
        try:
            return super()._solve(assumptions, deadline, optimise=optimise)
        finally:
            self.solve_s += time.perf_counter() - start


def sample(run: Callable[[], object], reps: int, budget: float, at_least: int = 3) -> list[tuple[float, float]]:
    """``(wall, cpu)`` of ``reps`` runs, fewer (but ``at_least``) when they exceed ``budget`` seconds."""
    out = []
    start = time.perf_counter()
    for i in range(reps):
        if i >= at_least and time.perf_counter() - start > budget:
            break
        w, c = time.perf_counter(), cpu_now()
        run()
        out.append((time.perf_counter() - w, cpu_now() - c))
    return out


# --- 1. popcorn latency -----------------------------------------------------------------------


def bench_popcorn(setups: list[Setup], reps: int) -> dict:
    out: dict = {s.name: {"first": [], "first_cpu": [], "replan": [], "replan_cpu": []} for s in setups}
    for _ in range(reps):  # interleaved, so that load from elsewhere hits every variant alike
        for s in setups:
            w, c = time.perf_counter(), cpu_now()
            planner = s.planner(POPCORN)
            plan = planner.plan()
            out[s.name]["first"].append(time.perf_counter() - w)
            out[s.name]["first_cpu"].append(cpu_now() - c)
            assert isinstance(plan, Plan), plan
            out[s.name]["length"] = len(plan)
            planner.close()
    planners = {s.name: s.planner(POPCORN) for s in setups}
    for p in planners.values():
        p.plan()
    for _ in range(reps):
        for name, p in planners.items():
            w, c = time.perf_counter(), cpu_now()
            plan = p.plan(p.initial)
            out[name]["replan"].append(time.perf_counter() - w)
            out[name]["replan_cpu"].append(cpu_now() - c)
            assert isinstance(plan, Plan)
    for s in setups:
        r = out[s.name]
        log(
            f"[popcorn] {s.name}: first plan median {ms(median(r['first']))} ms (p95 {ms(p95(r['first']))}, "
            f"cpu {ms(median(r['first_cpu']))}); replan median {ms(median(r['replan']))} ms "
            f"(p95 {ms(p95(r['replan']))}, cpu {ms(median(r['replan_cpu']))}); {r['length']} steps"
        )
    return out


# --- 2. perturbed mid-plan states --------------------------------------------------------------


def perturbations(s: WorldState) -> list[tuple[str, WorldState]]:
    """What a person may do to the popcorn world at one moment, as state changes."""
    f = s.fluents
    out: list[tuple[str, WorldState]] = []

    def change(label: str, add: Iterable[str] = (), remove: Iterable[str] = ()) -> None:
        out.append((label, s.with_changes(add, remove)))

    cup_at = [x for x in f if x.startswith(("on(cup,", "in(cup,"))]
    if "door_open(oven)" in f:
        change("closed the door", ["door_close(oven)"], ["door_open(oven)"])
    if "door_close(oven)" in f:
        change("opened the door", ["door_open(oven)"], ["door_close(oven)", "heating(oven)"])
    if "on(cup,table)" not in f:
        change("moved the cup back to the table", ["on(cup,table)", "outagent(cup)"], [*cup_at, "inagent(cup)", "heating(oven)"])
    if "in(cup,oven)" in f:
        change("took the cup out of the oven", ["on(cup,counter)"], ["in(cup,oven)", "heating(oven)"])
    if "inagent(cup)" in f:
        change("took the cup from the gripper onto the counter", ["on(cup,counter)", "outagent(cup)"], ["inagent(cup)"])
    if "on(cup,table)" in f:
        change("moved the cup to the counter", ["on(cup,counter)"], ["on(cup,table)"])
    if "heating(oven)" in f:
        change("stopped the oven", [], ["heating(oven)"])
    if "door_open(oven)" in f and "on(bottle,counter)" in f and not any(x.startswith("in(") for x in f):
        change("put the bottle into the oven", ["in(bottle,oven)"], ["on(bottle,counter)"])
    if "on(pen,table)" in f and "robot_at(table)" in f:
        change("moved the pen to the counter", ["on(pen,counter)"], ["on(pen,table)"])
    return out


def bench_perturbed(setups: list[Setup], reps: int) -> dict:
    plan = Planner(DOMAIN, POPCORN).plan()
    assert isinstance(plan, Plan)
    states = [plan.initial, *(step.after for step in plan.steps)]
    cases: list[tuple[int, str, WorldState]] = []
    seen: set[frozenset[str]] = set()
    for i, s in enumerate(states):
        for label, t in perturbations(s):
            if t.fluents not in seen:
                seen.add(t.fluents)
                cases.append((i, label, t))
    out: dict = {"plan": [step.action for step in plan.steps], "cases": []}
    planners = {s.name: s.planner(POPCORN) for s in setups}
    for p in planners.values():
        p.plan()
    times: dict[str, list[float]] = {s.name: [] for s in setups}
    for i, label, state in cases:
        lengths = {}
        for _ in range(reps):
            for name, p in planners.items():
                start = time.perf_counter()
                result = p.plan(state)
                times[name].append(time.perf_counter() - start)
                if not isinstance(result, Plan):
                    raise SystemExit(f"[perturbed] {name}: after step {i}, a person {label}: {result}")
                lengths[name] = len(result)
        if len(set(lengths.values())) != 1:
            raise SystemExit(f"[perturbed] after step {i}, a person {label}: lengths differ {lengths}")
        out["cases"].append({"after_step": i, "change": label, "length": lengths[setups[0].name]})
    lengths_all = [c["length"] for c in out["cases"]]
    for s in setups:
        t = times[s.name]
        out[s.name] = {"times": t}
        log(
            f"[perturbed] {s.name}: {len(cases)} states, all planned; replan median {ms(median(t))} ms "
            f"p95 {ms(p95(t))} ms; lengths {min(lengths_all)}..{max(lengths_all)} (median {median(lengths_all):g})"
        )
    return out


POPCORN_GOALS = (
    ["cooked(corn)", "door_open(oven)", "door_close(oven)", "robot_at(table)", "robot_at(counter)", "heating(oven)"]
    + [f"on({o},{p})" for o in ("cup", "bottle", "pen", "box") for p in ("table", "counter")]
    + [f"in({o},oven)" for o in ("cup", "bottle")]
    + ["inagent(cup)", "inagent(pen)"]
)


def bench_random(shipped: Path, plain: Path, n: int, seed: int = 7) -> dict:
    """Random reachable popcorn states (random walks), random goal sets: the same shortest lengths?"""
    a, b = Planner(shipped, POPCORN), Planner(plain, POPCORN)
    rng = random.Random(seed)
    actions = sorted(a.actions)
    lengths: list[int | str] = []
    for _ in range(n):
        state = a.initial
        for _ in range(rng.randint(0, 12)):
            for action in rng.sample(actions, len(actions)):
                after = a.apply(state, action)
                if after is not None:
                    state = after
                    break
        goals = rng.sample(POPCORN_GOALS, rng.randint(1, 3))
        ra, rb = a.plan(state, goals=goals, horizon=14), b.plan(state, goals=goals, horizon=14)
        la = len(ra) if isinstance(ra, Plan) else ra.status.value
        lb = len(rb) if isinstance(rb, Plan) else rb.status.value
        if la != lb:
            raise SystemExit(f"[random] kitchen.lp {la} but plain {lb} steps for goals {goals} from {state}")
        lengths.append(la)
    solved = [x for x in lengths if isinstance(x, int)]
    log(f"[random] {n} random states and goals: kitchen.lp and plain agree on every length "
        f"({len(solved)} plans of 0..{max(solved)} steps, {n - len(solved)} with no plan within 14)")
    return {"n": n, "lengths": lengths}


def bench_random_relevance(n: int, seed: int = 11) -> dict:
    """Random reachable states and goals of both shipped domains: relevance against the whole
    instance grounded (the same answer every time, or the run stops)."""
    out: dict = {}
    for domain, instance, horizon in ((DOMAIN, POPCORN, 14), (HOUSEHOLD, ROOT / "domains" / "instances" / "coffee.lp", 12)):
        full, rel = Planner(domain, instance, relevance=False), Planner(domain, instance)
        rng = random.Random(seed)
        actions, fluents = sorted(full.actions), sorted(full.fluents)
        lengths: list = []
        for _ in range(n):
            state = full.initial
            for _ in range(rng.randint(0, 12)):
                for action in rng.sample(actions, len(actions)):
                    after = full.apply(state, action)
                    if after is not None:
                        state = after
                        break
            goals = rng.sample(fluents, rng.randint(1, 3))
            a, b = rel.plan(state, goals=goals, horizon=horizon), full.plan(state, goals=goals, horizon=horizon)
            la = len(a) if isinstance(a, Plan) else a.status.value
            lb = len(b) if isinstance(b, Plan) else b.status.value
            if la != lb:
                raise SystemExit(f"[random] {instance.name}: relevance {la} but the whole instance {lb}: {goals} from {state}")
            lengths.append(la)
        out[instance.name] = lengths
        solved = [x for x in lengths if isinstance(x, int)]
        log(f"[random] {instance.name}: relevance and the whole instance agree on {n} random states and goals "
            f"({len(solved)} plans of 0..{max(solved, default=0)} steps, {n - len(solved)} with none within {horizon})")
    return out


# --- 3. scaling with instance size ---------------------------------------------------------------


def extra_objects(n: int) -> str:
    return " ".join(f"object(o{i}). place(p{i}). h(on(o{i},p{i}),0). h(outagent(o{i}),0)." for i in range(1, n + 1))


def bench_scaling(setups: list[Setup], sizes: list[int], reps: int, budget: float) -> dict:
    out: dict = {}
    for n in sizes:
        extra = extra_objects(n)
        row: dict = {}
        for s in setups:

            def first(s: Setup = s, extra: str = extra) -> None:
                plan = s.planner(POPCORN, extra).plan()
                assert isinstance(plan, Plan) and len(plan) == 9, plan

            firsts = sample(first, reps, budget, at_least=2)
            p = s.planner(POPCORN, extra)
            p.plan()
            replans = sample(lambda p=p: p.plan(p.initial), reps, budget, at_least=5)
            row[s.name] = {
                "first": [w for w, _ in firsts], "first_cpu": [c for _, c in firsts],
                "replan": [w for w, _ in replans], "replan_cpu": [c for _, c in replans],
            }
            r = row[s.name]
            log(
                f"[scaling] N={n} {s.name}: first plan median {ms(median(r['first']))} ms "
                f"(cpu {ms(median(r['first_cpu']))}, {len(firsts)} runs), replan median {ms(median(r['replan']))} ms "
                f"(cpu {ms(median(r['replan_cpu']))}, p95 {ms(p95(r['replan']))}, {len(replans)} runs)"
            )
        out[n] = row
    return out


# --- 4. k cups: ASP against Fast Downward ------------------------------------------------------

DISTRACTORS = [("bottle", "counter"), ("pen", "table"), ("box", "table")]


def kcups_asp(k: int, distractors: bool = True) -> str:
    """The k-cups instance as ASP (static facts, initial state, goals)."""
    lines = [
        "place(table). place(counter). oven(oven). located(oven,counter). button(button,oven).",
        "h(robot_at(table),0). h(door_close(oven),0).",
    ]
    for i in range(1, k + 1):
        lines.append(
            f"object(c{i}). food(f{i},c{i}). h(on(c{i},table),0). h(outagent(c{i}),0). "
            f"goal(cooked(f{i})). goal(on(c{i},table))."
        )
    if distractors:
        lines += [f"object({o}). h(on({o},{p}),0). h(outagent({o}),0)." for o, p in DISTRACTORS]
    return "\n".join(lines) + "\n"


def kcups_pddl(k: int) -> str:
    """The same instance as a PDDL problem for ``kitchen_domain.pddl`` (distractors included)."""
    cups = [f"c{i}" for i in range(1, k + 1)]
    foods = [f"f{i}" for i in range(1, k + 1)]
    things = cups + [o for o, _ in DISTRACTORS]
    init = ["(located oven counter)", "(button-of button oven)", "(robot-at table)", "(door-close oven)",
            "(oven-empty oven)", "(handempty)"]
    for c, f in zip(cups, foods, strict=True):
        init += [f"(food-in {f} {c})", f"(on {c} table)", f"(outagent {c})"]
    for o, p in DISTRACTORS:
        init += [f"(nofood {o})", f"(on {o} {p})", f"(outagent {o})"]
    goal = [f"(cooked {f})" for f in foods] + [f"(on {c} table)" for c in cups]
    nl = "\n    "
    return (
        f"; generated by bench/planning.py: {k} cup(s) to cook and serve back on the table\n"
        f"(define (problem kitchen-cups-{k}) (:domain kitchen)\n"
        f"  (:objects table counter - location oven - appliance button - switch\n"
        f"    {' '.join(things)} - item {' '.join(foods)} - foodstuff)\n"
        f"  (:init{nl}{nl.join(init)})\n"
        f"  (:goal (and {' '.join(goal)})))\n"
    )


def kcups_goals(k: int) -> list[str]:
    return [f"cooked(f{i})" for i in range(1, k + 1)] + [f"on(c{i},table)" for i in range(1, k + 1)]


def run_asp(setup: Setup, k: int, seed: int | None = None) -> dict:
    w, c = time.perf_counter(), cpu_now()
    planner = setup.planner(None, kcups_asp(k, setup.distractors))
    if seed is not None:
        planner._ctl.configuration.solver.seed = str(seed)  # type: ignore[union-attr]
        planner._ctl.configuration.solver.rand_freq = "0.02"  # type: ignore[union-attr]
    result = planner.plan(horizon=HORIZON, timeout=max(0.1, WALL_CAP - (time.perf_counter() - w)))
    cpu = cpu_now() - c
    ok = isinstance(result, Plan) and cpu <= K_LIMIT
    status = "solved" if ok else ("over the CPU limit" if isinstance(result, Plan) else result.status.value)
    return {
        "time": time.perf_counter() - w,
        "cpu": cpu,
        "ground": planner.ground_s,
        "solve": planner.solve_s,
        "length": len(result) if ok else None,
        "status": status,
        "plan": [s.action for s in result.steps] if ok else None,
        "optimal": ok,  # every shorter horizon was proved unsatisfiable
    }


class FastDownward:
    """Fast Downward through unified-planning: ``fast-downward`` (lama-first) and ``fast-downward-opt``."""

    ENGINES = {
        "FD lama-first": ("fast-downward", {"fast_downward_alias": "lama-first"}),
        "FD A*+LM-cut": ("fast-downward-opt", {}),  # its search configuration is astar(lmcut())
    }

    def __init__(self) -> None:
        import unified_planning.shortcuts as up

        up.get_environment().credits_stream = None
        self.up = up

    def problem(self, k: int):
        from unified_planning.io import PDDLReader
        from unified_planning.model.metrics import MinimizeSequentialPlanLength

        path = FIXTURES / f"kitchen_cups_{k}.pddl"
        path.write_text(kcups_pddl(k))
        problem = PDDLReader().parse_problem(str(PDDL_DOMAIN), str(path))
        problem.add_quality_metric(MinimizeSequentialPlanLength())  # so that statuses say "optimally"
        return problem

    def run(self, label: str, problem) -> dict:
        engine, params = self.ENGINES[label]
        with self.up.OneshotPlanner(name=engine, params=params) as planner:
            w, c = time.perf_counter(), cpu_now()
            result = planner.solve(problem, timeout=WALL_CAP)
            wall, cpu = time.perf_counter() - w, cpu_now() - c
        fd_time = None
        for message in result.log_messages or []:
            found = re.findall(r"Planner time: ([0-9.]+)s", message.message)
            if found:
                fd_time = float(found[-1])
        plan = result.plan
        status = result.status.name
        if cpu > K_LIMIT and status.startswith("SOLVED"):
            status = "over the CPU limit"
        return {
            "time": wall,
            "cpu": cpu,
            "fd_time": fd_time,
            "length": len(plan.actions) if plan is not None and status.startswith("SOLVED") else None,
            "status": status,
            "plan": [str(a) for a in plan.actions] if plan is not None else None,
            "optimal": status == "SOLVED_OPTIMALLY",
        }


def fd_action_to_asp(text: str) -> str:
    """``navigate(table, counter)`` (a UP action instance) as the kitchen.lp action."""
    name, args = re.match(r"([\w-]+)\((.*)\)", text).groups()  # type: ignore[union-attr]
    a = [x.strip() for x in args.split(",")]
    return {
        "navigate": f"navigate({a[1]})",
        "grasp": f"grasp({a[0]})",
        "place": f"place({a[0]},{a[1]})",
        "open": f"open({a[0]})",
        "close": f"close({a[0]})",
        "put_in": f"put_in({a[0]},{a[1]})",
        "take_out": f"take_out({a[0]},{a[1]})",
        "press": f"press({a[0]})",
    }.get(name, f"wait({a[0]})")


def valid_in_asp(planner: Planner, actions: list[str], goals: list[str]) -> bool:
    """Replay a plan through kitchen.lp's own transition function."""
    state: WorldState | None = planner.initial
    for action in actions:
        state = planner.apply(state, action)  # type: ignore[arg-type]
        if state is None:
            return False
    return all(state.holds(g) for g in goals)  # type: ignore[union-attr]


def valid_in_pddl(fd: FastDownward, problem, plan: Plan) -> bool:
    """Translate an ASP plan into PDDL action instances and check it with unified-planning's validator."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    where = {"oven": "counter"}
    oven_of = {"button": "oven"}
    steps = []
    for step in plan.steps:
        term = clingo.parse_term(step.action)
        name, args = term.name, [str(a) for a in term.arguments]
        before = step.before.fluents
        if name == "navigate":
            params = [next(f[9:-1] for f in before if f.startswith("robot_at(")), args[0]]
        elif name == "grasp":
            params = [args[0], next(f[len(args[0]) + 4 : -1] for f in before if f.startswith(f"on({args[0]},"))]
        elif name in ("open", "close"):
            params = [args[0], where[args[0]]]
        elif name in ("put_in", "take_out"):
            params = [*args, where[args[1]]]
        elif name == "press":
            params = [args[0], oven_of[args[0]], where[oven_of[args[0]]]]
        elif name == "wait":
            inside = [f[3:].split(",")[0] for f in before if f.startswith("in(") and f.endswith(f",{args[0]})")]
            if not inside:
                name, params = "wait-empty", [args[0]]
            elif re.fullmatch(r"c\d+", inside[0]):
                name, params = "wait-cook", [args[0], inside[0], "f" + inside[0][1:]]
            else:
                name, params = "wait-nofood", [args[0], inside[0]]
        else:
            params = args
        steps.append(ActionInstance(problem.action(name), tuple(problem.object(p) for p in params)))
    with fd.up.PlanValidator(name="sequential_plan_validator") as validator:
        return validator.validate(problem, SequentialPlan(steps)).status.name == "VALID"


def kcups_setups(variants: Variants, quick: bool = False) -> list[Setup]:
    plain = variants.path([])
    project = variants.with_text("#project occurs/2.", "project")
    heuristic = variants.with_text(
        "#program check(t).\n#heuristic h(F,t) : goal(F). [1,true]\n"
        "#program step(t).\n#heuristic occurs(A,t) : action(A). [1,false]", "heuristic")
    all_setups = [
        Setup("plain (the domain before)", plain, max_k=5),
        Setup("plain + (1) invariants", variants.path(["1"]), max_k=5),
        Setup("plain + (2) lower bound", variants.path(["2"]), max_k=5),
        Setup("kitchen.lp = plain + (1) + (2)", DOMAIN),
        Setup("plain + (3) symmetry", variants.path([], symmetry=True), max_k=5),
        Setup("kitchen.lp + (3) symmetry", variants.path(None, symmetry=True), max_k=5),
        Setup("plain, relevant objects only", plain, distractors=False, max_k=4),
        Setup("kitchen.lp, relevant objects only", DOMAIN, distractors=False, max_k=5),
        Setup(f"plain, ground_ahead={AHEAD}", plain, ground_ahead=AHEAD, max_k=4),
        Setup("kitchen.lp, ground_ahead=4", DOMAIN, ground_ahead=4),
        Setup(f"kitchen.lp, ground_ahead={AHEAD}", DOMAIN, ground_ahead=AHEAD),
        Setup(f"kitchen.lp, ground_ahead={AHEAD}, whole instance grounded", DOMAIN, ground_ahead=AHEAD, relevance=False),
        Setup(f"kitchen.lp, ground_ahead={AHEAD}, #project occurs/2", project, ground_ahead=AHEAD,
              solve=(("solve.project", "project"),)),
        Setup(f"kitchen.lp, ground_ahead={AHEAD}, #heuristic (goals true, no action) --heuristic=Domain", heuristic,
              ground_ahead=AHEAD, solve=(("solver.heuristic", "Domain"),)),
        Setup(f"kitchen.lp, ground_ahead={AHEAD}, --configuration=tweety", DOMAIN, ground_ahead=AHEAD, config="tweety", max_k=5),
        Setup(f"kitchen.lp, ground_ahead={AHEAD}, --configuration=crafty", DOMAIN, ground_ahead=AHEAD, config="crafty", max_k=5),
    ]
    if quick:
        keep = {"plain (the domain before)", "kitchen.lp = plain + (1) + (2)", f"kitchen.lp, ground_ahead={AHEAD}",
                f"kitchen.lp, ground_ahead={AHEAD}, whole instance grounded"}
        return [x for x in all_setups if x.name in keep]
    return all_setups


def summarise(rs: list[dict]) -> dict:
    solved = all(r["length"] is not None for r in rs)
    out = {
        "runs": rs,
        "time": median([r["time"] for r in rs]) if solved else None,
        "cpu": median([r["cpu"] for r in rs]) if solved else None,
        "length": rs[0]["length"],
        "status": rs[0]["status"],
        "optimal": rs[0]["optimal"],
    }
    for key in ("ground", "solve", "fd_time"):
        values = [r[key] for r in rs if r.get(key) is not None]
        if values:
            out[key] = median(values)
    return out


def bench_kcups(ks: list[int], setups: list[Setup], reps: int, fast: float) -> dict:
    fd = FastDownward()
    names = [s.name for s in setups]
    out: dict = {"asp": {n: {} for n in names}, "fd": {n: {} for n in FastDownward.ENGINES}, "cross_check": {}}
    dropped: set[str] = set()  # timed out at a smaller k
    for k in ks:
        problem = fd.problem(k)
        runs: dict[str, list[dict]] = {}
        for rep in range(reps):  # interleaved repetitions
            for label in FastDownward.ENGINES:
                if label in dropped or (rep and runs[label][0]["time"] > fast):
                    continue
                r = fd.run(label, problem)
                runs.setdefault(label, []).append(r)
                log(f"[k={k}] {label} rep {rep + 1}: {r['status']} {r['length']} steps in {secs(r['time'])} s "
                    f"(cpu {secs(r['cpu'])} s, FD's own planner time {secs(r['fd_time'])} s)")
            for s in setups:
                if s.name in dropped or k > s.max_k or (rep and runs[s.name][0]["time"] > fast):
                    continue
                r = run_asp(s, k)
                runs.setdefault(s.name, []).append(r)
                log(f"[k={k}] ASP {s.name} rep {rep + 1}: {r['status']} {r['length']} steps in {secs(r['time'])} s "
                    f"(cpu {secs(r['cpu'])} s; ground {secs(r['ground'])} s, solve {secs(r['solve'])} s)")
        for name, rs in runs.items():
            summary = summarise(rs)
            (out["fd"] if name in FastDownward.ENGINES else out["asp"])[name][k] = summary
            if summary["time"] is None:
                dropped.add(name)
                log(f"[k={k}] {name}: no plan within {K_LIMIT:.0f} CPU seconds; not run for larger k")
        # Every ASP variant's shortest length must equal FD A*+LM-cut's optimum, and the plans
        # must be valid in the other encoding.
        optimum = out["fd"]["FD A*+LM-cut"].get(k, {}).get("length")
        for name in names:
            n = out["asp"][name].get(k, {}).get("length")
            if n is not None and optimum is not None and n != optimum:
                raise SystemExit(f"k={k}: ASP {name} gives {n} steps, FD A*+LM-cut {optimum}")
        check = Planner(DOMAIN, None, extra=kcups_asp(k), ground_ahead=AHEAD)
        cross: dict = {}
        for label in FastDownward.ENGINES:
            plan = runs[label][0]["plan"] if label in runs else None
            if plan is not None:
                cross[f"{label} plan valid in kitchen.lp"] = valid_in_asp(
                    check, [fd_action_to_asp(a) for a in plan], kcups_goals(k)
                )
        asp_plan = check.plan(horizon=HORIZON, timeout=K_LIMIT)
        if isinstance(asp_plan, Plan):
            cross["ASP plan valid in kitchen_domain.pddl"] = valid_in_pddl(fd, problem, asp_plan)
        out["cross_check"][k] = cross
        log(f"[k={k}] cross-check: {cross}")
        if not all(v for key, v in cross.items() if "lama" not in key):  # (lama-first may press an empty
            raise SystemExit(f"k={k}: the PDDL and ASP encodings disagree: {cross}")  # oven: the PDDL allows it)
    return out


def bench_seeds(setups: list[Setup], k: int, seeds: int) -> dict:
    """The same k with clasp's random seeds (and 2 % random decisions): are the times heavy-tailed?"""
    out: dict = {}
    for s in setups:
        rs = [run_asp(s, k, seed=seed) for seed in range(1, seeds + 1)]
        out[s.name] = rs
        cpus = [r["cpu"] for r in rs]
        log(f"[seeds] k={k} {s.name}: cpu {' '.join(secs(c) for c in cpus)} s (median {secs(median(cpus))})")
        assert len({r["length"] for r in rs}) == 1, [r["length"] for r in rs]
    return out


# --- 5. household scale (issue 15) -------------------------------------------------------------

HOUSEHOLD = ROOT / "domains" / "household.lp"
LARGE = ROOT / "domains" / "instances" / "household_large.lp"
LARGE_200 = ROOT / "domains" / "instances" / "household_large_200.lp"


def fresh_first_plan(domain: Path, instance: Path | None, extra: str, reps: int) -> list[tuple[float, float]]:
    """``(wall, cpu)`` of a new Planner + plan() in a fresh interpreter each (after the imports):
    the cold first plan, nothing cached."""
    code = (
        "import sys, time; sys.path.insert(0, sys.argv[1]); "
        "from kejia_bt.planning import Planner; "
        "w, c = time.perf_counter(), time.process_time(); "
        "p = Planner(sys.argv[2], sys.argv[3] or None, extra=sys.argv[4]); r = p.plan(); "
        "print(time.perf_counter() - w, time.process_time() - c, len(r))"
    )
    import subprocess

    out = []
    for _ in range(reps):
        done = subprocess.run([sys.executable, "-c", code, str(ROOT), str(domain), str(instance or ""), extra],
                              capture_output=True, text=True, check=True)
        wall, cpu, _ = done.stdout.split()
        out.append((float(wall), float(cpu)))
    return out


def bench_scale(sizes: list[int], reps: int, budget: float, full_max: int) -> dict:
    """Popcorn + N extra objects on N extra places: relevance against the whole instance grounded,
    and the replans a person causes (an irrelevant object moved; one handed to the robot, which
    widens the grounding)."""
    out: dict = {}
    for n in sizes:
        extra = extra_objects(n)
        moved_state = handed_state = None
        row: dict = {}
        for label, relevance in (("relevance", True), ("whole instance", False)):
            if not relevance and n > full_max:
                continue
            setup = Setup(label, DOMAIN, relevance=relevance)
            lengths: dict = {}

            def first(setup: Setup = setup, extra: str = extra) -> None:
                planner = setup.planner(POPCORN, extra)
                plan = planner.plan()
                assert isinstance(plan, Plan) and len(plan) == 9, plan
                planner.close()

            firsts = sample(first, reps, budget, at_least=2)
            pooled = Setup(label, DOMAIN, relevance=relevance, pooled=True)
            first(pooled)
            pooled_firsts = sample(lambda pooled=pooled: first(pooled), reps, budget, at_least=2) if relevance else []
            p = setup.planner(POPCORN, extra)
            p.plan()
            replans = sample(lambda p=p: p.plan(p.initial), reps, budget, at_least=5)
            moved_state = p.initial.with_changes(["on(o1,table)"], ["on(o1,p1)"])  # a person moves a thing
            o = f"o{min(2, n)}"
            handed_state = p.initial.with_changes([f"inagent({o})"], [f"on({o},p{min(2, n)})", f"outagent({o})"])  # hands one
            moved = sample(lambda p=p, s=moved_state, n=lengths: n.__setitem__("moved", len(p.plan(s))), reps, budget,
                           at_least=3)
            widen: list[tuple[float, float]] = []
            for _ in range(max(2, reps // 3)):
                q = setup.planner(POPCORN, extra)
                q.plan()
                w, c = time.perf_counter(), cpu_now()
                lengths["handed"] = len(q.plan(handed_state))
                widen.append((time.perf_counter() - w, cpu_now() - c))
                lengths["rebuilds"] = getattr(q, "rebuilds", 0)
                q.close()
            row[label] = {
                "first": [w for w, _ in firsts], "first_cpu": [c for _, c in firsts],
                "pooled": [w for w, _ in pooled_firsts], "pooled_cpu": [c for _, c in pooled_firsts],
                "replan": [w for w, _ in replans], "replan_cpu": [c for _, c in replans],
                "moved": [w for w, _ in moved], "moved_cpu": [c for _, c in moved],
                "widen": [w for w, _ in widen], "widen_cpu": [c for _, c in widen],
                "lengths": lengths, "dropped": len(getattr(p, "_dropped", ())),
            }
            r = row[label]
            log(f"[scale] N={n} {label}: first {ms(median(r['first']))} ms (cpu {ms(median(r['first_cpu']))}), "
                f"replan {ms(median(r['replan']))} ms (cpu {ms(median(r['replan_cpu']))}), moved {ms(median(r['moved']))}, "
                f"handed (widening) {ms(median(r['widen']))} ms; lengths {lengths}; {r['dropped']} constants left out")
        if "whole instance" in row:
            a, b = row["relevance"]["lengths"], row["whole instance"]["lengths"]
            if (a["moved"], a["handed"]) != (b["moved"], b["handed"]):
                raise SystemExit(f"[scale] N={n}: relevance {a} but the whole instance {b}")
        out[n] = row
    return out


def large_goals(planner: Planner, k: int, seed: int = 15) -> list[list[str]]:
    rng = random.Random(seed)
    objects = [o for (o,) in planner.static("object", 1)]
    places = [p for (p,) in planner.static("place", 1)]
    goals = [list(planner.goals)]
    for i in range(k):
        o = rng.choice(objects)
        goals.append([f"delivered({o})"] if i % 2 == 0 else [f"on({o},{rng.choice(places)})"])
    return goals


def bench_large(instances: list[Path], reps: int, tasks: int, budget: float, whole: tuple[str, ...] = ()) -> dict:
    """The large flat: first plans (cold in a fresh process, and in this one), replans, a person
    moving a thing the task does not touch, and tasks for random things, each compared with the
    whole instance grounded."""
    out: dict = {}
    for instance in instances:
        name = instance.name
        row: dict = {}
        cold = fresh_first_plan(HOUSEHOLD, instance, "", max(1, reps // 3))
        row["cold"] = [w for w, _ in cold]
        row["cold_cpu"] = [c for _, c in cold]
        for label, relevance in (("relevance", True), ("whole instance", False)):
            if not relevance and name not in whole:
                continue
            setup = Setup(label, HOUSEHOLD, relevance=relevance)

            def first(setup: Setup = setup, instance=instance) -> None:
                planner = setup.planner(instance)
                assert isinstance(planner.plan(horizon=30), Plan)
                planner.close()

            firsts = sample(first, reps, budget, at_least=2)
            p = setup.planner(instance)
            plan = p.plan(horizon=30)
            assert isinstance(plan, Plan)
            replans = sample(lambda p=p: p.plan(p.initial, horizon=30), reps, budget, at_least=3)
            mid = plan.steps[len(plan.steps) // 2].before
            bystander = next(f for f in sorted(mid.fluents) if f.startswith("on(") and "phone1" not in f)
            thing = bystander[3:].split(",")[0]
            moved_state = mid.with_changes([f"on({thing},sofa)"], [bystander])
            moved = sample(lambda p=p, s=moved_state: p.plan(s, horizon=30), reps, budget, at_least=3)
            lengths, times = [], []
            for goals in large_goals(p, tasks):
                w = time.perf_counter()
                r = p.plan(goals=goals, horizon=30)
                times.append(time.perf_counter() - w)
                lengths.append(len(r) if isinstance(r, Plan) else r.status.value)
            row[label] = {
                "first": [w for w, _ in firsts], "first_cpu": [c for _, c in firsts],
                "replan": [w for w, _ in replans], "replan_cpu": [c for _, c in replans],
                "moved": [w for w, _ in moved], "tasks": times, "lengths": lengths, "length": len(plan),
                "dropped": len(getattr(p, "_dropped", ())),
            }
            r = row[label]
            log(f"[large] {name} {label}: first {ms(median(r['first']))} ms (cpu {ms(median(r['first_cpu']))}), "
                f"replan {ms(median(r['replan']))} ms, a bystander moved {ms(median(r['moved']))} ms, "
                f"{len(times)} tasks median {ms(median(times))} ms, lengths {lengths}")
        if "whole instance" in row and row["relevance"]["lengths"] != row["whole instance"]["lengths"]:
            raise SystemExit(f"[large] {name}: lengths differ {row['relevance']['lengths']} {row['whole instance']['lengths']}")
        log(f"[large] {name}: cold first plan (a fresh process) median {ms(median(row['cold']))} ms "
            f"(cpu {ms(median(row['cold_cpu']))})")
        out[name] = row
    return out


def bench_preferences(reps: int) -> dict:
    """What costs and stability cost: popcorn replans with and without them; the coffee delivery
    with a cost on the bedroom and slack."""
    out: dict = {}
    p = Planner(DOMAIN, POPCORN)
    p.plan()
    prev = p.plan()
    cases = {
        "popcorn, no preference": {},
        "popcorn, cost place(cup,counter)=3": {"costs": {"place(cup,counter)": 3}},
        "popcorn, cost (grasp(cup), on(cup,counter))=5": {"costs": {("grasp(cup)", "on(cup,counter)"): 5}},
        "popcorn, stable to the last plan": {"stable": prev.actions},  # type: ignore[union-attr]
    }
    for label, kwargs in cases.items():
        p.plan(**kwargs)
        t = sample(lambda kwargs=kwargs: p.plan(**kwargs), reps, 5.0, at_least=5)
        plan = p.plan(**kwargs)
        out[label] = {"replan": [w for w, _ in t], "actions": list(plan.actions)}  # type: ignore[union-attr]
    q = Planner(HOUSEHOLD, ROOT / "domains" / "instances" / "coffee.lp")
    for label, kwargs in {"coffee, no preference": {}, "coffee, cost move(bedroom)=5": {"costs": {"move(bedroom)": 5}},
                          "coffee, cost move(bedroom)=5, slack 3": {"costs": {"move(bedroom)": 5}, "slack": 3}}.items():
        q.plan(**kwargs)
        t = sample(lambda kwargs=kwargs: q.plan(**kwargs), reps, 5.0, at_least=5)
        plan = q.plan(**kwargs)
        out[label] = {"replan": [w for w, _ in t], "actions": list(plan.actions)}  # type: ignore[union-attr]
    for label, r in out.items():
        log(f"[preferences] {label}: median {ms(median(r['replan']))} ms, {len(r['actions'])} steps: {' '.join(r['actions'])}")
    return out


# --- report -------------------------------------------------------------------------------------


def machine() -> dict:
    import importlib.metadata as md

    def version(name: str) -> str:
        try:
            return md.version(name)
        except md.PackageNotFoundError:
            return "?"

    return {
        "python": platform.python_version(),
        "clingo": clingo.__version__,
        "unified-planning": version("unified-planning"),
        "up-fast-downward": version("up-fast-downward"),
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "load_average_start": os.getloadavg(),
    }


def cell(r: dict | None, ref: dict | None, key: str = "time") -> str:
    if r is None:
        return "not run"
    if r[key] is None:
        return f"{r['status']}"
    if ref and ref.get(key):
        return f"{secs(r[key])} ({r[key] / ref[key]:.2f})"
    return secs(r[key])


def report(data: dict) -> str:
    m = data["machine"]
    L = [
        "# Planning benchmark",
        "",
        f"Reproduce: `{data['command']}` from the repository root (whole run: {data['total_s'] / 60:.1f} min). "
        f"{m['cpus']} CPUs, {m['platform']}, Python {m['python']}, clingo {m['clingo']}, "
        f"unified-planning {m['unified-planning']}, up-fast-downward {m['up-fast-downward']}. "
        f"Load average {m['load_average_start'][0]:.1f} at the start, {m['load_average_end'][0]:.1f} at the end: "
        "other work shared the machine, so wall-clock times are inflated and noisy. The rows of each table "
        "were measured interleaved (each under the same load); CPU seconds (this process plus Fast Downward's "
        "child processes) are the steadier measure.",
        "",
        "ASP setups: **kitchen.lp** is the shipped domain, with its new section \"redundant constraints\": "
        "(1) state invariants, (2) an admissible lower bound on the steps still needed. **plain** is kitchen.lp "
        "without that section (the domain before it). The section is grounded from horizon 12 on "
        "(`rc_from(12)`); **rc_from(1)** grounds it at every step. **ground_ahead=n** is the new opt-in "
        "`Planner` option (n steps per ground call; default 1, as before). **(3) symmetry** "
        "(bench/fixtures/kitchen_symmetry.lp), **relevant objects only** (the instance without the "
        "distractors), clingo presets and the **count mutexes** edit of two existing rules are measured, not shipped.",
        "",
    ]
    pop = data["popcorn"]
    L += [
        f"## 1. Popcorn: first plan and replan ({data['popcorn_reps']} repetitions each)",
        "",
        "First plan = `Planner(\"domains/kitchen.lp\", \"domains/instances/popcorn.lp\")` + `plan()`; replan = "
        "`plan(state)` on an existing Planner (here from the initial state: the same search without the "
        "construction and grounding). Targets: first plan <= 20 ms, replan <= 3 ms (medians).",
        "",
        "| setup | steps | first plan ms: median | p95 | cpu median | replan ms: median | p95 | cpu median |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in pop.items():
        L.append(
            f"| {name} | {r['length']} | {ms(median(r['first']))} | {ms(p95(r['first']))} | {ms(median(r['first_cpu']))} | "
            f"{ms(median(r['replan']))} | {ms(p95(r['replan']))} | {ms(median(r['replan_cpu']))} |"
        )
    per = data["perturbed"]
    lengths = [c["length"] for c in per["cases"]]
    L += [
        "",
        f"## 2. Replans from {len(per['cases'])} perturbed mid-plan states",
        "",
        f"The popcorn plan ({', '.join(per['plan'])}); each state along it changed by what a person might do "
        f"(`WorldState.with_changes`), {data['perturbed_reps']} replans each on one existing Planner per setup. "
        f"Every one gave a Plan, of the same length in every setup: {min(lengths)} to {max(lengths)} steps "
        f"(median {median(lengths):g}).",
        "",
        "| setup | replans | median ms | p95 ms | max ms |",
        "|---|---|---|---|---|",
    ]
    for name in data["small"]:
        t = per[name]["times"]
        L.append(f"| {name} | {len(t)} | {ms(median(t))} | {ms(p95(t))} | {ms(max(t))} |")
    L += ["", "| after step | a person ... | plan length |", "|---|---|---|"]
    L += [f"| {c['after_step']} | {c['change']} | {c['length']} |" for c in per["cases"]]
    rnd = data["random"]
    solved = [x for x in rnd["lengths"] if isinstance(x, int)]
    L += [
        "",
        f"Soundness spot check: {rnd['n']} random reachable popcorn states (random walks through `Planner.apply`) "
        f"with 1-3 random goals each (door, robot, objects' places, cooked, heating, held): kitchen.lp and plain "
        f"gave the same answer every time ({len(solved)} shortest plans of 0 to {max(solved)} steps, "
        f"{rnd['n'] - len(solved)} \"no plan within 14 steps\").",
        "",
    ]
    sc = data["scaling"]
    names = data["scaling_setups"]
    L += [
        "## 3. Scaling with instance size (popcorn + N extra objects on N extra places)",
        "",
        "`Planner(domain, popcorn, extra=\"object(o1). place(p1). h(on(o1,p1),0). h(outagent(o1),0). ...\")`; "
        "the plan stays 9 steps. Medians (ms) of up to "
        f"{data['scaling_reps']} runs (fewer where a case passed {data['scaling_budget']:.0f} s). Target: N = 50 replan <= 50 ms.",
        "",
        "| N | " + " | ".join(f"{n}: first | replan (cpu)" for n in names) + " |",
        "|---|" + "---|---|" * len(names),
    ]
    for n, row in sc.items():
        L.append(
            f"| {n} | "
            + " | ".join(
                f"{ms(median(row[s]['first']))} | {ms(median(row[s]['replan']))} ({ms(median(row[s]['replan_cpu']))})"
                for s in names
            )
            + " |"
        )
    kc = data["kcups"]
    ks = data["ks"]
    fd_opt, lama = kc["fd"]["FD A*+LM-cut"], kc["fd"]["FD lama-first"]
    best = data["recommended"]
    L += [
        "",
        "## 4. Scaling with plan length: k cups to cook and serve back on the table",
        "",
        "Instance: the robot at the table; cups c1..ck (food f1..fk), a pen and a box on the table, a bottle on "
        "the counter; the oven (capacity 1, door closed) at the counter. Goals cooked(fi), on(ci,table). "
        "Fast Downward runs through unified-planning (`OneshotPlanner(name=\"fast-downward\", "
        "params={\"fast_downward_alias\": \"lama-first\"})` and `OneshotPlanner(name=\"fast-downward-opt\")`, "
        "whose search is `astar(lmcut())`) on `bench/fixtures/kitchen_domain.pddl` with "
        "`bench/fixtures/kitchen_cups_<k>.pddl`. ASP: a new Planner + `plan(horizon=60)`. "
        f"Limit: {K_LIMIT:.0f} CPU seconds per k and planner (and {WALL_CAP:.0f} s of wall clock in any case: the "
        "machine was shared, so a wall-clock limit would have measured the load); one that exceeds it is not "
        "run for larger k. Medians of up "
        f"to {data['kcups_reps']} interleaved runs (one run where the first took over {data['kcups_fast']:.0f} s).",
        "",
        "### Summary (seconds: wall / CPU; ratio = ASP / FD A*+LM-cut, on CPU)",
        "",
        f"| k | shortest | FD lama-first (length) | FD A*+LM-cut [FD's own time] | ASP plain | ASP kitchen.lp | ASP {best} | ratio kitchen.lp | ratio {best} |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    ship = kc["asp"]["kitchen.lp = plain + (1) + (2)"]
    plain = kc["asp"]["plain (the domain before)"]
    rec = kc["asp"][best]

    def wc(r: dict | None) -> str:
        if not r:
            return "not run"
        if r["time"] is None:
            return r["status"]
        return f"{secs(r['time'])} / {secs(r['cpu'])}"

    def ratio(r: dict | None, o: dict | None) -> str:
        return f"{r['cpu'] / o['cpu']:.2f}" if r and o and r.get("cpu") and o.get("cpu") else "-"

    for k in ks:
        o, la = fd_opt.get(k), lama.get(k)
        shortest = (ship.get(k) or {}).get("length") or (o or {}).get("length")
        lama_txt = "-"
        if la:
            note = "" if la["length"] == shortest else ", not optimal"
            lama_txt = f"{wc(la)} ({la['length']}{note})"
        opt_txt = f"{wc(o)} [{secs(o.get('fd_time'))}]" if o else "-"
        L.append(
            f"| {k} | {shortest} | {lama_txt} | {opt_txt} | {wc(plain.get(k))} | {wc(ship.get(k))} | {wc(rec.get(k))} | "
            f"{ratio(ship.get(k), o)} | {ratio(rec.get(k), o)} |"
        )
    L += [
        "",
        "Optimality: every ASP length is proved shortest (each shorter horizon was unsatisfiable) and equals FD "
        "A*+LM-cut's, whose status is SOLVED_OPTIMALLY; lama-first's status is SOLVED_SATISFICING, its lengths "
        "are marked where they exceed the optimum. Cross-checks per k: both FD plans replayed through "
        "kitchen.lp's own transition function (`Planner.apply`) reach the goals, and the ASP plan is VALID for "
        "unified-planning's sequential plan validator on the PDDL encoding (lama-first's plans press the button of an "
        "empty oven, which the PDDL allows and kitchen.lp's rule \"the oven heats only with food inside\" does not: "
        "they fail the replay, which stops the run only for the optimal plans): "
        + "; ".join(f"k={k}: {'all valid' if all(v.values()) else v}" for k, v in kc["cross_check"].items())
        + ".",
        "",
        "### What each technique bought (CPU seconds; in brackets the ratio to plain at the same k)",
        "",
        "| ASP setup | " + " | ".join(f"k={k}" for k in ks) + " |",
        "|---|" + "---|" * len(ks),
    ]
    for name, rows in kc["asp"].items():
        L.append(f"| {name} | " + " | ".join(cell(rows.get(k), plain.get(k), "cpu") for k in ks) + " |")
    L += [
        "| FD A*+LM-cut | " + " | ".join(cell(fd_opt.get(k), plain.get(k), "cpu") for k in ks) + " |",
        "| FD lama-first | " + " | ".join(cell(lama.get(k), plain.get(k), "cpu") for k in ks) + " |",
        "",
        "Wall-clock seconds of the same runs:",
        "",
        "| ASP setup | " + " | ".join(f"k={k}" for k in ks) + " |",
        "|---|" + "---|" * len(ks),
    ]
    for name, rows in kc["asp"].items():
        L.append(f"| {name} | " + " | ".join(cell(rows.get(k), None) for k in ks) + " |")
    L += [
        "| FD A*+LM-cut | " + " | ".join(cell(fd_opt.get(k), None) for k in ks) + " |",
        "| FD lama-first | " + " | ".join(cell(lama.get(k), None) for k in ks) + " |",
        "",
        "Where the ASP time goes (wall seconds grounding / solving / total; the rest is Python and parsing):",
        "",
        "| ASP setup | " + " | ".join(f"k={k}" for k in ks) + " |",
        "|---|" + "---|" * len(ks),
    ]
    for name in ("plain (the domain before)", "kitchen.lp = plain + (1) + (2)", best):
        rows = kc["asp"][name]
        L.append(
            f"| {name} | "
            + " | ".join(
                f"{secs(r['ground'])} / {secs(r['solve'])} / {secs(r['time'])}" if r and r["time"] else "-"
                for r in (rows.get(k) for k in ks)
            )
            + " |"
        )
    sd = data.get("seeds") or {}
    L += [] if not sd else [
        "",
        f"### Robustness: k = {data['seeds_k']} with {data['seeds_n']} random seeds (clasp `--seed=i --rand-freq=0.02`), CPU seconds",
        "",
        "| ASP setup | runs | median | max |",
        "|---|---|---|---|",
    ]
    for name, rs in sd.items():
        cpus = [r["cpu"] for r in rs]
        L.append(f"| {name} | {' '.join(secs(c) for c in cpus)} | {secs(median(cpus))} | {secs(max(cpus))} |")
    L += ["", ""]
    L += report_issue15(data)
    return "\n".join(L)


def _m(xs: list[float]) -> str:
    return ms(median(xs)) if xs else "-"


def report_issue15(data: dict) -> list[str]:
    """The tables of issue 15 (relevance, the grounding pool, household scale, preferences)."""
    cold = data["popcorn_cold"]
    pop = data["popcorn"]
    L = [
        "## 5. The planner at household scale (issue 15)",
        "",
        "The figures before issue 15 are in `bench/results/planning_before_issue15.md` (the run of the same "
        "benchmark before it); the rows \"whole instance grounded\" above and below re-measure that planner "
        "(`Planner(..., relevance=False)`) in this run. **relevance** (the default now) grounds only the "
        "constants that can matter (`kejia_bt/planning/relevance.py`); **pool**: a new Planner of the same files "
        "takes the grounding a closed one left (`Planner.close`, the executive at the end of a run).",
        "",
        "### Popcorn: first plan (targets: first plan <= 20 ms, replan <= 3 ms)",
        "",
        "| how | first plan ms: median | cpu median |",
        "|---|---|---|",
        f"| a fresh process (after the imports; nothing cached) | {_m(cold['first'])} | {_m(cold['first_cpu'])} |",
    ]
    for name, r in pop.items():
        L.append(f"| {name} (in this process) | {_m(r['first'])} | {_m(r['first_cpu'])} |")
    L += ["", "Replans: table 1 above (cpu median per setup).", ""]
    rr = data["random_relevance"]
    L += ["### Soundness: relevance against the whole instance grounded", ""]
    for inst, lengths in rr.items():
        solved = [x for x in lengths if isinstance(x, int)]
        L.append(f"- {inst}: {len(lengths)} random reachable states with 1-3 random goals: the same answer every time "
                 f"({len(solved)} shortest plans of 0 to {max(solved, default=0)} steps, {len(lengths) - len(solved)} with none "
                 "within the horizon).")
    L += ["- Table 2 (perturbed popcorn states): every setup, relevance and whole instance, gave the same length "
          "(the run stops otherwise).",
          "- Every case of the tables below that ran with the whole instance too gave the same lengths (checked in the run).",
          ""]
    sc = data["scale"]
    L += [
        "### Popcorn + N extra objects on N extra places (targets: N = 50 replan <= 50 ms; N = 200 first plan <= 1 s, "
        "replan <= 100 ms)",
        "",
        "first = a new Planner + plan() in this process (pool emptied: it grounds); pooled = the same taking a grounding "
        "from the pool; replan = plan(state) from the initial state; moved = a person moved o1 (irrelevant) onto the "
        "table; handed = a person handed the robot o2 (it becomes relevant: the grounding widens, one rebuild). "
        "Milliseconds, medians; cpu in brackets.",
        "",
        "| N | left out | relevance: first | pooled | replan | moved | handed (widening) | whole instance: first | replan | moved | handed |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, row in sc.items():
        r = row["relevance"]
        w = row.get("whole instance")
        cells = [f"{_m(r['first'])} ({_m(r['first_cpu'])})", _m(r["pooled"]), f"{_m(r['replan'])} ({_m(r['replan_cpu'])})",
                 _m(r["moved"]), f"{_m(r['widen'])} ({_m(r['widen_cpu'])})"]
        wc = ([f"{_m(w['first'])} ({_m(w['first_cpu'])})", f"{_m(w['replan'])} ({_m(w['replan_cpu'])})", _m(w["moved"]),
               _m(w["widen"])] if w else ["not run (grounding grows with N^3)"] * 4)
        L.append(f"| {n} | {r['dropped']} | " + " | ".join(cells) + " | " + " | ".join(wc) + " |")
    lg = data["large"]
    L += [
        "",
        "### The large flat: household.lp with household_large.lp (50 things) and household_large_200.lp (200)",
        "",
        "first = a new Planner + plan() of the default task (bring the phone from the study, 8 steps); replan from the "
        "initial state; bystander = a person moved a thing the task does not touch, mid-plan; tasks = plans for random "
        "things (deliver one, or put one on a place) on the same Planner. Milliseconds, medians.",
        "",
        "| instance | setup | left out | cold first (fresh process) | first (cpu) | replan (cpu) | bystander moved | tasks | task lengths |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for inst, row in lg.items():
        for label in ("relevance", "whole instance"):
            if label not in row:
                L.append(f"| {inst} | {label} | not run in this mode | | | | | | |")
                continue
            r = row[label]
            coldc = f"{_m(row['cold'])} ({_m(row['cold_cpu'])})" if label == "relevance" else "-"
            L.append(f"| {inst} | {label} | {r['dropped']} | {coldc} | {_m(r['first'])} ({_m(r['first_cpu'])}) | "
                     f"{_m(r['replan'])} ({_m(r['replan_cpu'])}) | {_m(r['moved'])} | {_m(r['tasks'])} | "
                     f"{' '.join(map(str, r['lengths']))} |")
    pr = data["preferences"]
    L += [
        "",
        "### Preferences: action costs (after the shortest length) and plan stability",
        "",
        "Replans from the initial state on one Planner (milliseconds, medians), and the plan chosen.",
        "",
        "| case | replan ms | steps | plan |",
        "|---|---|---|---|",
    ]
    for label, r in pr.items():
        L.append(f"| {label} | {_m(r['replan'])} | {len(r['actions'])} | {' '.join(r['actions'])} |")
    L += ["", ""]
    return L


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="few repetitions and cases, k <= 2 (under 2 minutes)")
    quick = parser.parse_args().quick
    t0 = time.perf_counter()
    variants = Variants()
    plain = variants.path([])
    small = [
        Setup("kitchen.lp", DOMAIN),
        Setup("kitchen.lp, whole instance grounded (before issue 15)", DOMAIN, relevance=False),
        Setup("kitchen.lp, grounding from the pool", DOMAIN, pooled=True),
        Setup("plain", plain),
        Setup(f"kitchen.lp, ground_ahead={AHEAD}", DOMAIN, ground_ahead=AHEAD),
        Setup("kitchen.lp with rc_from(1)", variants.path(rc_from=1)),
    ]
    if quick:
        small = small[:4]
    data: dict = {
        "command": ".venv/bin/python bench/planning.py" + (" --quick" if quick else ""),
        "machine": machine(),
        "small": [s.name for s in small],
        "recommended": f"kitchen.lp, ground_ahead={AHEAD}",
        "popcorn_reps": 5 if quick else 30,
        "perturbed_reps": 1 if quick else 3,
        "scaling_reps": 3 if quick else 10,
        "scaling_budget": 2.0 if quick else 4.0,
        "ks": [1, 2] if quick else [1, 2, 3, 4, 5, 6],
        "kcups_reps": 1 if quick else 3,
        "kcups_fast": 5.0,
        "seeds_k": 3 if quick else 5,
        "seeds_n": 2 if quick else 5,
    }
    data["popcorn"] = bench_popcorn(small, data["popcorn_reps"])
    cold = fresh_first_plan(DOMAIN, POPCORN, "", 2 if quick else 10)
    data["popcorn_cold"] = {"first": [w for w, _ in cold], "first_cpu": [c for _, c in cold]}
    log(f"[popcorn] kitchen.lp in a fresh process: first plan median {ms(median(data['popcorn_cold']['first']))} ms "
        f"(cpu {ms(median(data['popcorn_cold']['first_cpu']))})")
    data["perturbed"] = bench_perturbed(small, data["perturbed_reps"])
    data["random"] = bench_random(DOMAIN, plain, 10 if quick else 60)
    data["random_relevance"] = bench_random_relevance(10 if quick else 60)
    scaling = small[:2] if quick else [small[0], small[1], small[3], small[4],
                                       Setup("plain, count mutexes (suggested edit)", variants.path([], count_mutexes=True))]
    data["scaling_setups"] = [s.name for s in scaling]
    data["scaling"] = bench_scaling(scaling, [1, 10] if quick else [1, 5, 10, 20, 50], data["scaling_reps"],
                                    data["scaling_budget"])
    data["scale_sizes"] = [10, 50, 200] if quick else [1, 10, 20, 50, 100, 200]
    data["scale"] = bench_scale(data["scale_sizes"], 3 if quick else 10, 1.0 if quick else 6.0, 10 if quick else 50)
    data["large"] = bench_large([LARGE, LARGE_200], 3 if quick else 10, 4 if quick else 12, 2.0 if quick else 6.0,
                                whole=(LARGE.name,) if quick else (LARGE.name, LARGE_200.name))
    data["preferences"] = bench_preferences(5 if quick else 20)
    setups = kcups_setups(variants, quick)
    data["kcups"] = bench_kcups(data["ks"], setups, data["kcups_reps"], data["kcups_fast"])
    by_name = {s.name: s for s in setups}
    if not quick:
        data["seeds"] = bench_seeds(
            [
                Setup(f"plain + (2) lower bound, ground_ahead={AHEAD}", variants.path(["2"]), ground_ahead=AHEAD),
                by_name["kitchen.lp = plain + (1) + (2)"],
                by_name[data["recommended"]],
            ],
            data["seeds_k"], data["seeds_n"],
        )
    data["machine"]["load_average_end"] = os.getloadavg()
    data["total_s"] = time.perf_counter() - t0
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = "planning_quick" if quick else "planning"
    for s in setups:  # the JSON keeps every sample, but not the plans' texts
        for rows in (data["kcups"]["asp"].get(s.name, {}),):
            for summary in rows.values():
                for r in summary["runs"][1:]:
                    r.pop("plan", None)
    (RESULTS / f"{stem}.json").write_text(json.dumps(data, indent=1, default=str))
    (RESULTS / f"{stem}.md").write_text(report(data))
    log(f"wrote {RESULTS / (stem + '.md')} and {stem}.json in {data['total_s']:.0f} s")


if __name__ == "__main__":
    main()
