"""Collision-free arm motion: RRT-Connect (OMPL) in the arm's joint space, against the live scene.

The planner runs a little at a time, so a skill that calls it keeps to one control step's worth
of work per tick: :meth:`ArmMotionPlanner.step` grows the two trees by a number of collision
checks (not seconds: the same seed then gives the same trees and path however loaded the machine
is) and returns; RRT-Connect keeps its trees between calls. Once a path is found it is shortened
(OMPL's vertex reduction and shortcutting, a fixed number of tries) and densified to joint steps
of at most ``max_step`` rad, which the arm's controllers then follow.

States are checked by :class:`sim.robot.collision.ArmCollisionChecker` (PhysX contacts in the scene as it
is now, with a margin) and motions at a resolution of ``resolution`` rad: OMPL's default (1 % of
the space's extent, ~0.13 rad for this arm) misses thin things like the oven door
(shared/FACTS.md).
"""

from __future__ import annotations

import os
import time
import weakref
import zlib

import numpy as np
from ompl import base as ob

from sim.robot.collision import ArmCollisionChecker
from sim.robot.collision_model import ArmCollisionModel

# Fetch's arm joint limits, Q_ARM order; the roll joints have none (one turn around the start)
LOWER = np.array([-1.6056, -1.221, -np.pi, -2.251, -np.pi, -2.16, -np.pi])
UPPER = np.array([1.6056, 1.518, np.pi, 2.251, np.pi, 2.16, np.pi])
ROLLS = (2, 4, 6)


class ArmMotionPlanner:
    """Plan an arm motion from ``start`` to any of ``goals`` (7-joint configurations).

    Args:
        checker: the collision checker of the scene (its margin is kept).
        start, goals: arm configurations; goals that are in collision are dropped.
        resolution: rad between checked states along an edge while searching.
        max_step: rad between the configurations of the returned path.
        fine: rad between the states the found path is checked at before it is returned (the
            search's coarser checks can step over a corner; such a path is searched again with
            a third of the resolution, twice at most).
        planner: the OMPL geometric planner's class name (``RRTConnect``, ``RRTstar``, ``LBKPIECE1``, ...).
    """

    def __init__(self, checker: ArmCollisionChecker | ArmCollisionModel, start, goals, resolution: float = 0.03,
                 max_step: float = 0.05, fine: float = 0.01, planner: str = "RRTConnect") -> None:
        seed_ompl()
        self.checker = checker
        self.batched = isinstance(checker, ArmCollisionModel)  # an edge in one call: a motion validator
        self.simplify_rounds = 3  # vertex reductions and shortcuts once a path is found
        self.planner_name = planner
        self.resolution, self.fine = resolution, fine
        self.start = np.array(start, dtype=float)
        self.max_step = max_step
        lower, upper = LOWER.copy(), UPPER.copy()
        for j in ROLLS:  # no limits: a turn either way from where the joint is
            lower[j], upper[j] = self.start[j] - np.pi, self.start[j] + np.pi
        self._limits = (lower, upper)
        goals = [np.array(g, dtype=float) for g in goals]  # (copies: the roll goals are moved below, and a goal may be TUCK_ARM itself)
        for j in ROLLS:  # a roll goal a turn away from the start: the equivalent within reach
            for g in goals:
                g[j] = self.start[j] + (g[j] - self.start[j] + np.pi) % (2 * np.pi) - np.pi
        self.goals = [g for g in goals if self._inside(g) and checker.is_free(g)]
        # a start a little past a joint's limit (a contact or a push bent the joint beyond it,
        # the encoder reads it so): the search space reaches it, else OMPL skips the start as
        # out of bounds on every slice of the search and the skill waits out its time (put_in,
        # popcorn seed 38: 60 s); the goals stay within the limits
        self.lower, self.upper = np.minimum(lower, self.start), np.maximum(upper, self.start)
        self.failure = ""
        self.path: list[np.ndarray] | None = None
        self.straight = False  # the path is the straight joint move (it was free)
        self.repairs = 0  # searches again with a finer resolution
        self.planning_s = 0.0
        self.simplified = False
        self.work = 0  # collision checks made (states, and edges in one batched call each): the search's clock
        self._ss = self._keep = self._validator = self._space = None  # OMPL's problem while searching (see release)
        self._reseed = False
        if not self.goals:
            hits = {f"{c.a}-{c.b}" for g in goals if self._inside(g) for c in checker.contacts(g)} \
                if hasattr(checker, "contacts") else set()
            self.failure = "every goal configuration collides with the scene" + (f" ({', '.join(sorted(hits))})" if hits
                                                                               else " or is out of the joint limits")
            return
        # an arm that starts in touch with something (it just put a cup down, a push left it
        # against the door) may move within ``escape`` rad of where it is to get free
        self.escaping = not checker.is_free(self.start)
        t0 = time.perf_counter()
        for g in self.goals:  # the straight move, when it is free, needs no search
            if self._segment_free(self.start, g, fine):
                self.path = _densify([self.start, g], max_step)
                self.straight = True
                break
        self.planning_s = time.perf_counter() - t0
        if self.path is not None:
            return
        self._setup()

    def _setup(self) -> None:
        from ompl import geometric as og

        self.release()  # (a search again, finer: the last one's problem goes first)
        lower, upper = self.lower, self.upper
        self.simplified = False
        space = ob.RealVectorStateSpace(7)
        bounds = ob.RealVectorBounds(7)
        for j in range(7):
            bounds.setLow(j, float(lower[j]))
            bounds.setHigh(j, float(upper[j]))
        space.setBounds(bounds)
        self._space = space
        ss = og.SimpleSetup(space)
        # (the callbacks reach the planner by weak references: OMPL's objects holding it strongly
        # made cycles through C++ that Python's collector cannot break: every planner a skill
        # dropped stayed alive, with its trees, to the end of the process)
        me = weakref.proxy(self)
        ss.setStateValidityChecker(lambda s: me._valid(np.array([s[i] for i in range(7)])))
        si = ss.getSpaceInformation()
        extent = float(np.linalg.norm(upper - lower))
        si.setStateValidityCheckingResolution(self.resolution / extent)
        if self.batched:
            self._validator = _BatchedMotionValidator(si, me)
            si.setMotionValidator(self._validator)
        s0 = space.allocState()
        for i in range(7):
            s0[i] = float(self.start[i])
        ss.setStartState(s0)
        goal = ob.GoalStates(si)
        for g in self.goals:
            gs = space.allocState()
            for i in range(7):
                gs[i] = float(g[i])
            goal.addState(gs)
        ss.setGoal(goal)
        planner = getattr(og, self.planner_name)(si)  # RRTConnect (default), RRTstar, LBKPIECE1, ...
        if hasattr(planner, "setRange"):
            planner.setRange(0.5)
        ss.setPlanner(planner)
        reseed_ompl(self.start, *self.goals, [self.resolution, 0.0])  # (the path simplifier's random numbers)
        ss.setup()
        self._reseed = True  # (the planner's sampler is made at its first search: seeded then)
        self._ss = ss
        self._keep = (s0, goal, planner, si)  # nanobind: keep the states alive with the problem

    escape = 0.15  # rad (largest joint change) the arm may move from a start in contact

    def _valid(self, q: np.ndarray) -> bool:
        self.work += 1
        if self.escaping and np.abs(q - self.start).max() <= self.escape:
            return True
        return self.checker.is_free(q)

    def _segment_free(self, a: np.ndarray, b: np.ndarray, resolution: float) -> bool:
        self.work += 1
        if self.batched and not (self.escaping and min(np.abs(a - self.start).max(), np.abs(b - self.start).max())
                                 <= self.escape + resolution):
            return self.checker.path_free(a, b, resolution)  # one batched call
        return self.checker.path_free(a, b, resolution, valid=self._valid)

    def _inside(self, q) -> bool:
        """Within the joints' limits (the rolls: a turn either way from the start)."""
        lower, upper = self._limits
        return bool(np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9))

    @property
    def done(self) -> bool:
        return self.path is not None or bool(self.failure)

    #: collision checks per :meth:`step` of search: about 50 ms of work with the batched model
    #: (an edge per check), 25 ms with PhysX (a state per check)
    checks_per_step = {True: 600, False: 60}

    def step(self, budget: float = 0.05) -> bool:
        """One slice of work (``budget`` seconds' worth, counted in collision checks: see
        :attr:`checks_per_step`); True once a path is ready (see :attr:`path`)."""
        if self.done:
            return self.path is not None
        t0 = time.perf_counter()
        ss = self._ss
        if not ss.haveExactSolutionPath():
            if self._reseed:
                reseed_ompl(self.start, *self.goals, [self.resolution, 1.0])
                self._reseed = False
            until = self.work + max(1, int(self.checks_per_step[self.batched] * budget / 0.05))
            ss.solve(ob.PlannerTerminationCondition(lambda: self.work >= until))
            self.planning_s += time.perf_counter() - t0
            return False
        if not self.simplified:
            # shortening by a fixed number of tries (OMPL's simplifySolution runs for a time)
            self.simplified = True
            path = ss.getSolutionPath()
            simplifier = ss.getPathSimplifier()
            for _ in range(self.simplify_rounds):
                simplifier.reduceVertices(path)
                simplifier.partialShortcutPath(path)
            simplifier.reduceVertices(path)
            self.planning_s += time.perf_counter() - t0
            return False
        raw = ss.getSolutionPath()
        states = [np.array([raw.getState(k)[i] for i in range(7)]) for k in range(raw.getStateCount())]
        path = _densify(states, self.max_step)
        if not all(self._segment_free(a, b, self.fine) for a, b in zip(path, path[1:], strict=False)):
            self.planning_s += time.perf_counter() - t0
            if self.resolution / 3 < self.fine / 3 - 1e-12:
                self.failure = "the paths found clip the scene between their checked states"
                self.release()
                return False
            self.resolution /= 3
            self.repairs += 1
            self._setup()
            return False
        self.path = path
        self.planning_s += time.perf_counter() - t0
        self.release()
        return True

    def release(self) -> None:
        """Let OMPL's problem, trees and planner go (the path, once found, stays): a planner that
        is done, or given up, keeps no search in memory."""
        self._ss = None  # (the setup first: it holds the space information, which holds the validator)
        self._keep = None
        self._validator = None
        self._space = None

    def solve(self, timeout: float = 10.0) -> list[np.ndarray] | None:
        """Plan to the end (blocking), within ``timeout`` seconds of planning."""
        while not self.done and self.planning_s < timeout:
            self.step(0.1)
        if self.path is None and not self.failure:
            self.failure = f"no collision-free path found in {timeout:.0f} s"
            self.release()
        return self.path


_PLANNING_SEED: int | None = None


def set_planning_seed(seed: int) -> None:
    """The seed every planner of this process seeds from from now on (the simulated kitchen's
    seed: :class:`sim.world.SapienWorld` sets it); before any, ``$KEJIA_SEED`` (default 1).
    ``kejia run --seed 3`` once planned with seed 1 while ``kejia eval`` planned the same
    episode with 3: a failing episode did not fail replayed alone."""
    global _PLANNING_SEED
    _PLANNING_SEED = max(1, int(seed))


def reseed_ompl(*problem) -> None:
    """Seed OMPL's random numbers from the planning seed (:func:`set_planning_seed`) and
    ``problem`` (the start, the goals, the resolution): the random generators OMPL makes next (a planner's sampler, a path simplifier)
    depend on the problem alone, not on what was planned before in the process. Seeded once per
    process instead, an episode in a long-lived ``kejia eval`` worker found other paths than the
    same episode run alone (the case study's scenario 2, seed 0: no IK from 50 stances in the
    worker, success alone), so a failure could not be replayed. (OMPL's generator of seeds is
    reseeded: generators made before keep their numbers; OMPL says so in an error, kept quiet.)"""
    from ompl import util as ou

    base = _PLANNING_SEED if _PLANNING_SEED is not None else max(1, int(os.environ.get("KEJIA_SEED", "1")))
    values = np.round(np.concatenate([np.ravel(np.asarray(p, float)) for p in problem]), 4) + 0.0  # (no -0.0)
    seed = zlib.crc32(values.tobytes(), base & 0xFFFFFFFF) % (2**31 - 2) + 1  # (OMPL: not 0)
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
    ou.setLogLevel(ou.LOG_WARN)


_SEEDED = False


def seed_ompl(seed: int | None = None) -> None:
    """Seed OMPL's random numbers once per process, before its first planner (``$KEJIA_SEED``,
    default 1): then the planners of a run are deterministic, the same run giving the same paths."""
    global _SEEDED
    from ompl import util as ou

    if _SEEDED:
        return
    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(max(1, int(os.environ.get("KEJIA_SEED", "1")) if seed is None else seed))  # (OMPL: not 0)
    _SEEDED = True


class _BatchedMotionValidator(ob.MotionValidator):
    """OMPL's motion check as one batched call of the collision model per edge."""

    def __init__(self, si, planner: ArmMotionPlanner) -> None:
        super().__init__(si)
        self.planner = planner  # (a weak proxy: see ArmMotionPlanner._setup)

    def checkMotion(self, s1, s2) -> bool:  # noqa: N802  (OMPL's name)
        a = np.array([s1[i] for i in range(7)])
        b = np.array([s2[i] for i in range(7)])
        return self.planner._segment_free(a, b, self.planner.resolution)


def _densify(states: list[np.ndarray], max_step: float) -> list[np.ndarray]:
    out = [states[0]]
    for a, b in zip(states, states[1:], strict=False):
        n = max(1, int(np.ceil(np.abs(b - a).max() / max_step)))
        out += [a + (b - a) * (k / n) for k in range(1, n + 1)]
    return out
