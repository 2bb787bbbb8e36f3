"""The executive: Algorithm 1 as a loop around plan, compile and tick.

Perceive, plan, compile, tick at the control rate (one tick = one world step). When a guard
posts a replan request, perceive again, replan from the perceived state and graft the new tree
into the plan node (the running skill is cancelled; the new subtree is set up). Runs end with
success, no plan (with the planner's explanation) or gave up (the same action failed the same way
twice in a row, with its reason; the replan budget; the time limit).
Time is the world's clock; wall time is measured only for latency statistics.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import py_trees
from py_trees.common import Access, Status

from kejia_bt.bt.behaviours import StepGuard
from kejia_bt.bt.host import GuardHost, PlanHost
from kejia_bt.bt.plan_node import PlanNode
from kejia_bt.bt.requests import ReplanKind, ReplanRequest
from kejia_bt.compiler import compile_plan
from kejia_bt.errors import KejiaError, UnknownNameError
from kejia_bt.events import (
    BeliefUpdated,
    ConflictDetected,
    Done,
    Event,
    NoPlanFound,
    Outcome,
    PlanMade,
    Replanned,
    StepFinished,
    StepStarted,
)
from kejia_bt.planning.plan import Constraint, Plan
from kejia_bt.planning.planner import Planner
from kejia_bt.planning.relevance import constants_of
from kejia_bt.planning.state import WorldState
from kejia_bt.world import World


class InconsistentFacts(KejiaError):
    """The facts the user told cannot hold together under the domain's state constraints."""


@dataclass
class RunResult:
    outcome: Outcome
    reason: str
    ticks: int
    replans: int
    events: list[Event] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.outcome is Outcome.SUCCESS


def merge(belief: WorldState, percept: WorldState, observable: frozenset[str]) -> WorldState:
    """Belief updated by perception: observable fluents from the percept, the rest believed."""
    return WorldState((belief.fluents - observable) | (percept.fluents & observable))


class Executive(GuardHost, PlanHost):
    """Runs a tree in a world, replanning its plan nodes (Algorithm 1): the host of its guards
    and plan nodes.

    Args:
        world: the world to act in.
        max_replans: the replan budget for the whole run.
        time_limit: seconds of world time before giving up (None: no limit).
        max_ticks: a hard cap on ticks.
        extra_constraints: user constraints added to every plan node (from ``--say``).
        extra_goals: goals that replace the plan nodes' goals (from ``--say``).
        facts: fluents the user said hold: each plan node's prior state is the consistent state
            nearest to its instance's in which they hold (by the domain's state constraints,
            :meth:`Planner.nearest_consistent`: "the cup is on the counter" takes it off the table).
        learn_costs: feed each skill's measured success rate in this world back to the planner
            as action costs (:meth:`costs`): among the shortest plans (or within ``cost_slack``
            more steps), a replan prefers the ways that have worked.
        cost_slack: how many steps longer than the shortest a cheaper plan may be.
        stable_plans: a replan prefers, among equally good plans, the one closest to the plan
            it replaces.
    """

    def __init__(self, world: World, *, max_replans: int = 10, time_limit: float | None = None,
                 max_ticks: int = 100_000, extra_constraints: tuple[Constraint, ...] = (),
                 extra_goals: tuple[str, ...] = (), facts: tuple[str, ...] = (), strict: bool = False,
                 planners: dict | None = None, learn_costs: bool = True, cost_slack: int = 0,
                 stable_plans: bool = False) -> None:
        self.world = world
        self.max_replans = max_replans
        self.time_limit = time_limit
        self.max_ticks = max_ticks
        self.extra_constraints = tuple(extra_constraints)
        self.extra_goals = tuple(extra_goals)
        self.facts = tuple(facts)
        self.strict = strict
        self.events: list[Event] = []
        self.listeners: list[Callable[[Event], None]] = []
        self.replans = 0
        self.ticks = 0
        # (domain, instance) -> planner; tests inject ScriptedPlanners here.
        self._planners: dict[tuple[str, str | None], Planner] = dict(planners or {})
        self._priors: dict[tuple[str, str | None], WorldState | None] = {}  # with the told facts
        self._gave_up = ""
        self._no_plan = ""
        self.last_conflict: ConflictDetected | None = None
        # action -> how it failed last (its reason, numbers masked), until it succeeds: a failure
        # is information, and the same action failing the same way twice in a row ends the run
        self._failed_as: dict[str, str] = {}
        self.current_plans: dict[str, Plan] = {}
        self.learn_costs, self.cost_slack, self.stable_plans = learn_costs, cost_slack, stable_plans
        # (action, a fluent that held before it that relates it to something else, or None) ->
        # [successes, failures] of its skill in this world
        self.skill_record: dict[tuple[str, str | None], list[int]] = {}
        # reads (and clears) the replan requests the guards post under each plan node's key
        self.blackboard = py_trees.blackboard.Client(name="executive")

    # --- events ------------------------------------------------------------------------------

    def emit(self, event: Event) -> None:
        self.events.append(event)
        for listener in self.listeners:
            listener(event)

    def _stamp(self) -> dict:
        return {"tick": self.world.tick, "time": round(self.world.time, 6)}

    def on_step(self, guard: StepGuard, status: Status | None) -> None:
        """Called by guards: a step started (status None) or finished."""
        node = _plan_node_of(guard)
        name = node.name if node else ""
        if status is None:
            self.emit(StepStarted(**self._stamp(), node=name, step=guard.step.index, action=guard.step.action))
            return
        self.emit(StepFinished(**self._stamp(), node=name, step=guard.step.index, action=guard.step.action, status=status.value))
        failed = guard.request is not None and guard.request.kind == ReplanKind.ACTION_FAILED
        if status == Status.SUCCESS or (status == Status.FAILURE and failed):
            for key in _contexts(guard.step.action, guard.step.before):
                self.skill_record.setdefault(key, [0, 0])[status != Status.SUCCESS] += 1
        if status == Status.SUCCESS:
            self._failed_as.pop(guard.step.action, None)
            if node is not None:
                node.belief = guard.step.after

    def still_on_plan(self, guard: StepGuard, seen: WorldState, missing: frozenset[str], extra: frozenset[str]) -> bool:
        """Called by a guard that sees the world differ from its step's predicted state: True
        when the shortest plan from what it sees is the rest of the current plan (a change that
        does not matter to the task, e.g. a pen moved, or a percept that corrects a guess), so
        the belief is corrected and the running action goes on instead of being restarted."""
        node = _plan_node_of(guard)
        if node is None or node.plan is None:
            return False
        planner = self.planner(node)
        if not isinstance(planner, Planner):
            return False  # a scripted planner in a test: every plan call is scripted
        remaining = tuple(s.action for s in node.plan.steps if s.index >= guard.step.index)
        start = time.perf_counter()
        result = planner.plan(seen, self._goals(node, planner), (*node.constraints, *self.extra_constraints),
                              horizon=len(remaining))
        if not isinstance(result, Plan) or result.actions != remaining:
            return False
        self.emit(BeliefUpdated(**self._stamp(), node=node.name, step=guard.step.index, action=guard.step.action,
                                expected=missing, unexpected=extra, latency_s=time.perf_counter() - start))
        return True

    # --- planning ----------------------------------------------------------------------------

    def planner(self, node: PlanNode) -> Planner:
        key = (str(Path(node.domain)), str(Path(node.instance)) if node.instance else None)
        planner = self._planners.get(key)
        if planner is None:
            planner = self._planners[key] = Planner(node.domain, node.instance, strict=self.strict)
        return planner

    def prior(self, node: PlanNode) -> WorldState:
        """The state a plan node starts from: its instance's, with the told facts applied by the
        domain's own state constraints (what a fact excludes is removed)."""
        planner = self.planner(node)
        if not self.facts:
            return planner.initial
        key = (str(Path(node.domain)), str(Path(node.instance)) if node.instance else None)
        if key not in self._priors:
            told = [f for f in self.facts if f in planner.fluents]
            if not isinstance(planner, Planner):  # a scripted planner in a test
                self._priors[key] = planner.initial.with_changes(told)
            else:
                self._priors[key] = planner.nearest_consistent(planner.initial, keep=told)
        found = self._priors[key]
        if found is None:
            raise InconsistentFacts(
                f"the facts told ({', '.join(self.facts)}) cannot hold together under the state constraints of {node.domain}")
        return found

    def _goals(self, node: PlanNode, planner: Planner) -> tuple[str, ...]:
        goals = self.extra_goals or node.goals or planner.goals
        if not goals and isinstance(planner, Planner):  # nothing to plan for: a fault in the tree or instance
            raise KejiaError(f"{node.origin or node.name}: the <Plan> node has no goal= and its instance "
                             f"{node.instance or '(none)'} no goal(F). fact")
        return goals

    def costs(self) -> dict[tuple[str, str | None], int]:
        """Each recorded action's cost from its skill's success rate in this world: 0 while it
        has not failed, 2 after one failure, 4 after two (``4 log2((n+2)/(s+1)) - 4`` for s
        successes in n tries, at most 15): a grasp that failed twice from the table costs more
        than the same grasp from the counter."""
        out = {}
        for key, (ok, bad) in self.skill_record.items():
            cost = min(15, max(0, round(4 * math.log2((ok + bad + 2) / (ok + 1))) - 4))
            if cost:
                out[key] = cost
        return out

    def _plan(self, node: PlanNode, state: WorldState, replacing: Plan | None = None) -> Plan | None:
        planner = self.planner(node)
        prefs: dict = {}
        if isinstance(planner, Planner):
            if self.learn_costs and self.skill_record:
                prefs.update(costs=self.costs(), slack=self.cost_slack)
            if self.stable_plans and replacing is not None:
                prefs["stable"] = replacing.actions
        try:
            result = planner.plan(state, self._goals(node, planner), (*node.constraints, *self.extra_constraints),
                                  horizon=node.horizon, **prefs)
        except UnknownNameError as exc:  # a goal of the tree's node: located there
            if not node.origin:
                raise
            raise UnknownNameError(f"{node.origin}: {exc}") from None
        if not isinstance(result, Plan):
            self._no_plan = result.explanation
            self.emit(NoPlanFound(**self._stamp(), node=node.name, status=result.status.value, explanation=result.explanation,
                                  state=state.fluents))
            return None
        return result

    def _install(self, node: PlanNode, plan: Plan) -> None:
        planner = self.planner(node)
        node.plan = plan
        node.belief = plan.initial
        self.current_plans[node.name] = plan
        node.graft(compile_plan(plan, planner.observable, node.request_key, name=f"{node.name} ({len(plan)} steps)"))

    def expand(self, node: PlanNode) -> bool:
        """First plan of a plan node, from the domain's prior state (plus told facts)."""
        planner = self.planner(node)
        try:
            prior = node.belief or self.prior(node)
        except InconsistentFacts as exc:
            self._no_plan = str(exc)
            self.emit(NoPlanFound(**self._stamp(), node=node.name, status="inconsistent", explanation=str(exc),
                                  state=planner.initial.fluents))
            node.failed_for_good = True
            return False
        start = time.perf_counter()
        plan = self._plan(node, prior)
        if plan is None:
            node.failed_for_good = True
            return False
        self._install(node, plan)
        self.emit(PlanMade(**self._stamp(), node=node.name, actions=plan.actions, latency_s=time.perf_counter() - start))
        return True

    def replan(self, node: PlanNode) -> bool:
        """The plan node's child failed: perceive, replan, graft. False when it cannot go on."""
        request = self._take_request(node.request_key)
        if request is not None:
            event = ConflictDetected(**self._stamp(), node=node.name, step=request.step, action=request.action,
                                     kind=request.kind.value, expected=request.expected,
                                     unexpected=request.unexpected, reason=request.reason)
            self.last_conflict = event
            self.emit(event)
        else:
            request = ReplanRequest(0, "", ReplanKind.ACTION_FAILED, tick=self.world.tick, detected_at=time.perf_counter())
        if request.kind is ReplanKind.ACTION_FAILED and request.action and request.reason:
            way = failure_way(request.reason)
            if self._failed_as.get(request.action) == way:
                self._gave_up = f"{request.action} failed twice in a row the same way: {request.reason}"
                return False
            self._failed_as[request.action] = way
        if self.replans >= self.max_replans:
            self._gave_up = f"replan budget of {self.max_replans} spent"
            return False
        self.replans += 1
        planner = self.planner(node)
        belief = merge(node.belief or self.prior(node), self.world.perceive(), planner.observable)
        start = time.perf_counter()
        plan = self._plan(node, belief, replacing=node.plan)
        if plan is None:
            node.failed_for_good = True
            return False
        plan_latency = time.perf_counter() - start
        self._install(node, plan)
        node.awaiting_first_tick = (request, plan_latency)
        self.emit(PlanMade(**self._stamp(), node=node.name, actions=plan.actions, latency_s=plan_latency, reason="replan"))
        return True

    def _take_request(self, key: str) -> ReplanRequest | None:
        """The request posted under ``key`` (None if none), removed from the blackboard."""
        self.blackboard.register_key(key=key, access=Access.WRITE)  # (again after a Blackboard.clear())
        if not self.blackboard.exists(key):
            return None
        request: ReplanRequest = self.blackboard.get(key)
        self.blackboard.unset(key)
        return request

    def first_tick(self, node: PlanNode, pending: tuple[ReplanRequest, float]) -> None:
        request, plan_latency = pending
        latency = time.perf_counter() - request.detected_at
        self.emit(Replanned(**self._stamp(), node=node.name, latency_s=latency, plan_latency_s=plan_latency, steps=len(node.plan or ())))

    # --- running -----------------------------------------------------------------------------

    def setup(self, root: py_trees.behaviour.Behaviour) -> None:
        for node in root.iterate():
            node.setup(world=self.world, executive=self)
        constrain = getattr(self.world, "constrain", None)
        if constrain is not None:  # the user's constraints reach the skills too (forbidden regions)
            nodes = [n for n in root.iterate() if isinstance(n, PlanNode)]
            constrain((*(c for n in nodes for c in n.constraints), *self.extra_constraints))

    def run(self, root: py_trees.behaviour.Behaviour, on_tick: Callable[[py_trees.behaviour.Behaviour], None] | None = None) -> RunResult:
        """Tick ``root`` until it finishes or a limit is hit; one tick = one world step."""
        self.setup(root)
        outcome, reason = Outcome.FAILED, ""
        try:
            while True:
                root.tick_once()
                self.ticks += 1
                if on_tick is not None:
                    on_tick(root)
                if root.status == Status.SUCCESS:
                    outcome, reason = Outcome.SUCCESS, "the goal holds"
                    break
                if root.status == Status.FAILURE:
                    if self._gave_up:
                        outcome, reason = Outcome.GAVE_UP, self._gave_up
                    elif self._no_plan:
                        outcome, reason = Outcome.NO_PLAN, self._no_plan
                    else:
                        outcome, reason = Outcome.FAILED, _failure_reason(root)
                    break
                if self.time_limit is not None and self.world.time >= self.time_limit:
                    outcome, reason = Outcome.GAVE_UP, f"time limit of {self.time_limit:g} s (world time) reached"
                    break
                if self.ticks >= self.max_ticks:
                    outcome, reason = Outcome.GAVE_UP, f"tick limit of {self.max_ticks} reached"
                    break
                self.world.step()
        finally:
            if root.status == Status.RUNNING:
                root.stop(Status.INVALID)  # cancels the running skill
            for key, planner in list(self._planners.items()):  # their groundings serve the next task
                if isinstance(planner, Planner):
                    planner.close()
                    del self._planners[key]
        self.emit(Done(**self._stamp(), outcome=outcome, reason=reason, replans=self.replans))
        return RunResult(outcome, reason, self.ticks, self.replans, list(self.events))


def failure_way(reason: str) -> str:
    """How a skill failed, for telling a repeated failure from a new one: its reason with the
    numbers masked ("the arm is blocked (0.31 rad)" and "(0.28 rad)" are the same way)."""
    return re.sub(r"[-+]?\d+(?:\.\d+)?", "#", reason.strip().lower())


def _contexts(action: str, before: WorldState) -> list[tuple[str, str | None]]:
    """The keys a skill's outcome is recorded under: the action with each fluent that held before
    it and relates one of its arguments to something else (``grasp(cup)`` with ``on(cup,table)``),
    or the action alone when none does."""
    mine = constants_of(action)
    keys: list[tuple[str, str | None]] = [(action, f) for f in sorted(before.fluents)
                                          if (names := constants_of(f)) & mine and names - mine]
    return keys or [(action, None)]


def _plan_node_of(node: py_trees.behaviour.Behaviour) -> PlanNode | None:
    parent = node.parent
    while parent is not None and not isinstance(parent, PlanNode):
        parent = parent.parent
    return parent


def _failure_reason(root: py_trees.behaviour.Behaviour) -> str:
    for node in root.iterate():
        if node.status == Status.FAILURE and not node.children:
            return f"{node.name} failed{': ' + node.feedback_message if node.feedback_message else ''}"
    return f"{root.name} failed"
