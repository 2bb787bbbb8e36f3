"""Executive benchmark: overhead per tick and replan latency (run by hand).

    .venv/bin/python bench/executive.py        # writes bench/results/executive.md and .json

* Overhead per tick: a compiled plan of 12 or 40 steps whose states hold 20 monitored
  (observable) fluents, run against a world whose skills take 5 ticks each and whose percept
  follows the plan; the time of one ``tick_once`` of the whole tree (guards perceive and compare
  on every tick), excluding the world's own step. No planner in the loop.
* Replan latency: the popcorn tree in the symbolic world under the case-study scenarios; from
  the guard detecting the conflict to the first tick of the grafted tree (wall clock), and the
  ticks between the disturbance and its detection.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import py_trees

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kejia_bt.bt import PlanNode  # noqa: E402
from kejia_bt.events import ConflictDetected, Disturbance, Replanned  # noqa: E402
from kejia_bt.executive import Executive  # noqa: E402
from kejia_bt.planning import Plan, PlanStep, WorldState  # noqa: E402
from kejia_bt.skills import Skill, SkillRegistry, SkillStatus  # noqa: E402
from kejia_bt.testing import ScriptedPlanner  # noqa: E402
from kejia_bt.trees import load_tree  # noqa: E402
from kejia_bt.worlds.scenario import load_scenario  # noqa: E402
from kejia_bt.worlds.symbolic import SymbolicWorld  # noqa: E402


def pct(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q * (len(values) - 1))))]


class _FollowSkill(Skill):
    def on_start(self):
        self.left = 5

    def on_step(self):
        self.left -= 1
        if self.left > 0:
            return SkillStatus.RUNNING
        self.world.state = self.world.after[self.action]
        return SkillStatus.SUCCESS


class _FollowWorld:
    """Skills take 5 ticks; on success the percept becomes the step's predicted state."""

    def __init__(self, plan: Plan) -> None:
        self.state = plan.initial
        self.after = {s.action: s.after for s in plan.steps}
        self.tick, self.dt, self.domains = 0, 0.05, ("synthetic",)
        self.skills = SkillRegistry({"act": _FollowSkill})

    @property
    def time(self):
        return self.tick * self.dt

    def perceive(self):
        return self.state

    def skill(self, action):
        return self.skills.create(action, self)

    def step(self):
        self.tick += 1

    def close(self):
        pass


def synthetic_plan(n_steps: int, n_fluents: int = 20) -> Plan:
    state = WorldState(frozenset(f"x({j})" for j in range(0, n_fluents, 2)))
    initial, steps = state, []
    for i in range(1, n_steps + 1):
        f = f"x({i % n_fluents})"
        after = state.with_changes(remove=[f]) if f in state.fluents else state.with_changes(add=[f])
        steps.append(PlanStep(i, f"act({i})", state, after))
        state = after
    return Plan(initial, tuple(steps), ())


def tick_overhead(n_steps: int, repeats: int = 20) -> list[float]:
    times: list[float] = []
    for _ in range(repeats):
        py_trees.blackboard.Blackboard.clear()
        plan = synthetic_plan(n_steps)
        observable = frozenset(f"x({j})" for j in range(20))
        planner = ScriptedPlanner([plan], observable, plan.initial)
        node = PlanNode("synthetic", "synthetic.lp")
        world = _FollowWorld(plan)
        executive = Executive(world, planners={("synthetic.lp", None): planner})
        root = py_trees.composites.Sequence("root", memory=True, children=[node])
        executive.setup(root)
        root.tick_once()  # the first tick plans and grafts: not overhead
        world.step()
        while root.status == py_trees.common.Status.RUNNING:
            start = time.perf_counter()
            root.tick_once()
            times.append(time.perf_counter() - start)
            world.step()
        assert root.status == py_trees.common.Status.SUCCESS
    return times


def replan_latency(repeats: int = 10):
    scenarios = ["scenario1_cup_moved.toml", "scenario3_door_closed_before_put_in.toml", "scenario4_door_opened.toml",
                 "scenario6_open_fails.toml", "disturbance_last_step.toml"]
    latencies, plan_share, detect_ticks = [], [], []
    per = {}
    for name in scenarios:
        own = []
        for _ in range(repeats):
            py_trees.blackboard.Blackboard.clear()
            root = load_tree(ROOT / "trees" / "popcorn.xml")
            node = next(n for n in root.iterate() if isinstance(n, PlanNode))
            world = SymbolicWorld(node.domain, node.instance, scenario=load_scenario(ROOT / "scenarios" / name))
            executive = Executive(world)
            disturbed: list[int] = []
            world.listeners.append(lambda e, d=disturbed: d.append(e.tick) if isinstance(e, Disturbance) else None)
            result = executive.run(root)
            assert result.ok, result.reason
            for e in result.events:
                if isinstance(e, Replanned):
                    latencies.append(e.latency_s)
                    plan_share.append(e.plan_latency_s)
                    own.append(e.latency_s)
            conflicts = [e.tick for e in result.events if isinstance(e, ConflictDetected)]
            if disturbed:
                detect_ticks.append(conflicts[0] - disturbed[0])
        per[name] = statistics.median(own)
    return latencies, plan_share, detect_ticks, per


def main() -> None:
    out = {}
    lines = ["# Executive benchmark", "", f"`.venv/bin/python bench/executive.py` on {time.strftime('%Y-%m-%d')}, this machine (2 cores).", ""]
    lines += ["## Overhead per tick (whole tree, 20 monitored fluents, skills of 5 ticks)", "",
              "| plan steps | ticks measured | median | p95 | max |", "|---|---|---|---|---|"]
    for n in (12, 40):
        print(f"tick overhead, {n} steps ...", flush=True)
        t = tick_overhead(n)
        out[f"tick_{n}"] = {"median_ms": statistics.median(t) * 1e3, "p95_ms": pct(t, 0.95) * 1e3, "max_ms": max(t) * 1e3, "n": len(t)}
        lines.append(f"| {n} | {len(t)} | {statistics.median(t) * 1e3:.3f} ms | {pct(t, 0.95) * 1e3:.3f} ms | {max(t) * 1e3:.3f} ms |")
    print("replan latency ...", flush=True)
    lat, share, detect, per = replan_latency()
    out["replan"] = {"median_ms": statistics.median(lat) * 1e3, "p95_ms": pct(lat, 0.95) * 1e3, "n": len(lat),
                     "planner_median_ms": statistics.median(share) * 1e3, "detection_ticks": sorted(set(detect)),
                     "per_scenario_median_ms": {k: v * 1e3 for k, v in per.items()}}
    lines += ["", "## Replan latency on the popcorn task (detection -> first tick of the new tree)", "",
              f"{len(lat)} replans over 5 case-study scenarios x 10 runs: median {statistics.median(lat) * 1e3:.2f} ms, "
              f"p95 {pct(lat, 0.95) * 1e3:.2f} ms (the planner's share: median {statistics.median(share) * 1e3:.2f} ms).", "",
              "| scenario | median |", "|---|---|"]
    lines += [f"| {k} | {v * 1e3:.2f} ms |" for k, v in per.items()]
    first = sum(1 for d in detect if d == 0)
    lines += ["", f"Detection: a disturbance applied by the world step that starts tick k was flagged at tree tick k (the first "
              f"tick after it appeared) in {first} of {len(detect)} disturbed runs (delays seen: {sorted(set(detect))} ticks).", "",
              "Targets: <= 1 ms per tick; p95 replan latency <= 20 ms; divergence detected on the first tick after it appears."]
    text = "\n".join(lines) + "\n"
    (ROOT / "bench" / "results" / "executive.md").write_text(text)
    (ROOT / "bench" / "results" / "executive.json").write_text(json.dumps(out, indent=2) + "\n")
    print(text)


if __name__ == "__main__":
    main()
