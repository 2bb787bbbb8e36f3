"""One episode, in the process that runs it: the tree in its world, measured and recorded.

:func:`run_episode` is what a worker of ``kejia eval`` calls (:mod:`kejia_bt.eval.runner`). It
never raises for what the episode does: an exception becomes a ``crash`` record with its
traceback; running past the wall-clock limit or the memory limit stops it (an exception raised
into its thread) and records a ``hang`` or a ``leak`` with where it was. A worker that stays
stuck in native code past the limit is killed by the driver instead.
"""

from __future__ import annotations

import collections
import ctypes
import gc
import os
import sys
import tempfile
import threading
import time
import traceback
from pathlib import Path

from kejia_bt.eval.generate import fresh_planners
from kejia_bt.eval.suite import Episode

SAMPLE_S = 0.02
"""How often a worker's resident memory is sampled during an episode."""


class EpisodeTimeout(BaseException):
    """Raised into an episode's thread when it runs past its wall-clock limit."""


class EpisodeOverMemory(BaseException):
    """Raised into an episode's thread when its worker grows past the memory limit."""


def rss_mb() -> float:
    """This process's resident memory in MB (Linux /proc; else the peak from getrusage)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def trimmed_rss_mb() -> tuple[float, float]:
    """Resident memory before and after handing the allocator's free pages back to the system
    (glibc's ``malloc_trim``; elsewhere both are the same): what the process holds, not what its
    heap happens to have kept (the soak measures growth with the second)."""
    raw = rss_mb()
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        return raw, raw
    return raw, rss_mb()


def _raise_in(thread_id: int, exc: type[BaseException]) -> None:
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread_id), ctypes.py_object(exc))


class _Watch(threading.Thread):
    """Samples memory while an episode runs; stops it at the time or memory limit."""

    def __init__(self, target: int, time_s: float, memory_mb: float) -> None:
        super().__init__(daemon=True, name="episode watch")
        self.target, self.time_s, self.memory_mb = target, time_s, memory_mb
        self.peak = rss_mb()
        self.stopped = threading.Event()
        self.fired: str | None = None

    def run(self) -> None:
        start = time.monotonic()
        while not self.stopped.wait(SAMPLE_S):
            now = rss_mb()
            self.peak = max(self.peak, now)
            if self.fired:
                continue
            if now > self.memory_mb:
                self.fired = "leak"
                _raise_in(self.target, EpisodeOverMemory)
            elif time.monotonic() - start > self.time_s:
                self.fired = "hang"
                _raise_in(self.target, EpisodeTimeout)


def _make_world(kind, root, scenario: str | None, ticks: int, seed: int):
    """The episode's world (as ``kejia run --seed`` makes it) and whether its kind took the seed."""
    from kejia_bt.cli import run_cmd

    takes = getattr(run_cmd, "_takes", None)
    seeded = bool(takes(kind.make, "seed")) if takes else False
    return run_cmd.make_world(kind, root, scenario, ticks, seed if seeded else 0), seeded


def _summary(events) -> dict:
    counts = collections.Counter(e.event_type for e in events)
    out: dict = {"counts": dict(sorted(counts.items()))}
    out["disturbances"] = [e.say for e in events if e.event_type == "Disturbance"][:20]
    out["conflicts"] = [f"{e.action}: {e.kind}" for e in events if e.event_type == "ConflictDetected"][:20]
    latencies = [e.latency_s for e in events if e.event_type == "Replanned"]
    if latencies:
        out["replan_latency_s"] = {"mean": sum(latencies) / len(latencies), "max": max(latencies)}
    out["plans"] = [{"tick": e.tick, "reason": e.reason, "actions": list(e.actions)}
                    for e in events if e.event_type == "PlanMade"][:12]
    out["failed_steps"] = [e.action for e in events if e.event_type == "StepFinished" and e.status == "failure"][:20]
    # how long after each disturbance that changed what holds (a fluent a look can see: not a
    # push or a knocked camera, which the skills feel) the robot noticed something (a conflict,
    # or a belief corrected with the plan kept): world seconds and ticks, None if it never did
    noticed = [e for e in events if e.event_type in ("ConflictDetected", "BeliefUpdated")]
    delays = []
    for d in (e for e in events if e.event_type == "Disturbance" and (e.added or e.removed)):
        first = next((e for e in noticed if e.tick >= d.tick), None)
        delays.append(None if first is None else {"s": round(first.time - d.time, 3), "ticks": first.tick - d.tick})
    if delays:
        out["noticed_after"] = delays[:20]
    return out


def expected_of(scenario_path: str | None) -> tuple[str, str]:
    """The outcome a scenario file expects (its ``[expect]``; success when it says none)."""
    if scenario_path is None:
        return "success", ""
    from kejia_bt.worlds.scenario import load_scenario

    s = load_scenario(scenario_path)
    return (s.expect_outcome or "success"), s.expect_reason


def scored(outcome: str | None, reason: str, expected: str) -> bool:
    """Whether an episode ended as expected (a ``no plan`` must also carry the planner's explanation)."""
    if outcome != expected:
        return False
    if expected == "no plan":
        return reason.startswith(("no plan within", "inconsistent state", "the facts told"))
    return True


def run_episode(episode: Episode, scenario_text: str | None = None, *, first: bool = False) -> dict:
    """Run ``episode`` here; its record (see the module). ``scenario_text``: the scenario's TOML
    when the file is not on this machine (a cluster) or a generated case made here."""
    import py_trees

    record: dict = {"id": episode.id, "run": episode.run, "tree": episode.tree, "world": episode.world,
                    "scenario": episode.scenario, "seed": episode.seed, "repeat": episode.repeat,
                    "group": episode.group, "pid": os.getpid(), "host": os.uname().nodename if hasattr(os, "uname") else "",
                    "started": time.time()}
    gc.collect()
    before = trimmed_rss_mb()[1]
    watch = _Watch(threading.get_ident(), episode.limits.episode_s, episode.limits.memory_mb)
    temp: Path | None = None
    world = None
    start = time.perf_counter()
    status, outcome, reason, tb = "ok", None, "", ""
    result = None
    watch.start()
    trial: dict | None = None
    try:
        try:
            if episode.trial:
                record.update({"trial_kind": episode.trial, "method": episode.method, "condition": episode.condition,
                               "params": dict(episode.params)})
                record["expected"] = {"outcome": "success", "reason": ""}
                trial = _run_trial(episode)
                outcome = "success" if trial.pop("success") else "failed"
                reason = str(trial.pop("reason", ""))
            else:
                scenario = episode.scenario
                if episode.generated is not None and scenario_text is None:

                    tree, gseed, index, low, high = episode.generated
                    generator = _generator(tree, gseed, (low, high), episode.limits)
                    made = time.perf_counter()
                    scenario_text = generator.case(index).text
                    record["scenario_text"] = scenario_text
                    record["generate_s"] = round(time.perf_counter() - made, 4)
                    start = time.perf_counter()  # the episode's own wall time starts now
                if scenario_text is not None:
                    fd, name = tempfile.mkstemp(suffix=".toml", prefix="kejia-eval-")
                    with os.fdopen(fd, "w", encoding="utf-8") as f:
                        f.write(scenario_text)
                    temp = Path(name)
                    scenario = str(temp)
                expected, expected_reason = expected_of(scenario)
                record["expected"] = {"outcome": expected, "reason": expected_reason}
                os.environ["KEJIA_SEED"] = str(max(1, episode.seed))  # OMPL's seed in the simulated kitchen (not 0)
                from kejia_bt.executive import Executive
                from kejia_bt.trees import load_tree
                from kejia_bt.worlds.registry import world_kind

                py_trees.blackboard.Blackboard.clear()
                root = load_tree(episode.tree)
                world, seeded = _make_world(world_kind(episode.world), root, scenario, episode.limits.ticks_per_action,
                                            episode.seed)  # (its physics may take a pooled grounding: no plans)
                fresh_planners()  # the executive's planners ground afresh
                record["seed_applied"] = seeded
                executive = Executive(world, max_replans=episode.limits.max_replans, time_limit=episode.limits.time_limit)
                if hasattr(world, "listeners"):
                    world.listeners.append(executive.emit)  # the people's acts join the run's events
                result = executive.run(root)
                outcome, reason = result.outcome.value, result.reason
        finally:
            watch.stopped.set()
            if world is not None:
                try:
                    world.close()
                except Exception:  # noqa: BLE001 - a world that does not close is still recorded
                    pass
            if temp is not None:
                temp.unlink(missing_ok=True)
    except EpisodeTimeout:
        status, tb = "hang", traceback.format_exc()
        reason = f"ran past the wall-clock limit of {episode.limits.episode_s:g} s"
    except EpisodeOverMemory:
        status, tb = "leak", traceback.format_exc()
        reason = f"the worker grew past the memory limit of {episode.limits.memory_mb} MB"
    except Exception as exc:  # noqa: BLE001 - any fault of the episode is recorded, never raised
        status, tb = "crash", traceback.format_exc()
        reason = f"{type(exc).__name__}: {exc}"
    except BaseException as exc:  # a KeyboardInterrupt or SystemExit inside the episode: still a record
        status, tb = "crash", traceback.format_exc()
        reason = f"{type(exc).__name__}: {exc}"
    watch.stopped.set()
    watch.join(1.0)
    if watch.fired and status == "ok":  # the limit fired just as the episode ended
        status = watch.fired
    wall = time.perf_counter() - start
    py_trees.blackboard.Blackboard.clear()
    gc.collect()
    untrimmed, after = trimmed_rss_mb()
    record.update({
        "status": status, "outcome": outcome, "reason": reason,
        "replans": result.replans if result else None, "ticks": result.ticks if result else None,
        "world_time_s": (round(world.time, 4) if world is not None and result is not None
                         else trial.pop("world_s", None) if trial is not None else None),
        "wall_s": round(wall, 4),
        "events": _summary(result.events) if result else {},
        "memory": {"before_mb": round(before, 1), "peak_mb": round(watch.peak, 1), "after_mb": round(after, 1),
                   "after_untrimmed_mb": round(untrimmed, 1),
                   "growth_mb": round(after - before, 1), "warmup": first},
    })
    if trial is not None:
        record["trial"] = trial  # the trial's own measurements
    if status == "ok" and not first and after - before > episode.limits.leak_mb:
        record["status"] = "leak"
        record["reason"] += f" (the worker kept {after - before:.0f} MB more after it)"
    exp = record.get("expected", {}).get("outcome", "success")
    record["correct"] = record["status"] in ("ok", "leak") and scored(outcome, reason, exp)
    if tb:
        record["traceback"] = tb[-8000:]
    return record


def _run_trial(episode: Episode) -> dict:
    """One trial (:mod:`kejia_bt.eval.trials`): its kind's run, what it returned (checked)."""
    from kejia_bt.eval.trials import trial_kind

    kind = trial_kind(episode.trial)
    params = {**kind.params, **dict(episode.params)}
    out = kind.run(seed=episode.seed, method=episode.method, condition=episode.condition, **params)
    if not isinstance(out, dict) or not isinstance(out.get("success"), bool):
        raise TypeError(f"trial kind {episode.trial!r} returned {type(out).__name__}, not a dict with success: bool")
    return dict(out)


def _generator(tree: str, seed: int, per_episode: tuple[int, int], limits):
    """A fresh generator for one case (see :class:`~kejia_bt.eval.generate.Generator`)."""
    from kejia_bt.eval.generate import Generator

    return Generator(tree, seed=seed, per_episode=per_episode, max_replans=limits.max_replans,
                     time_limit=limits.time_limit)


def main() -> None:  # pragma: no cover - a manual check: python -m kejia_bt.eval.episode TREE [SCENARIO]
    import json

    from kejia_bt.eval.suite import Limits

    tree = sys.argv[1]
    scenario = sys.argv[2] if len(sys.argv) > 2 else None
    ep = Episode("manual", "manual", tree, "symbolic", scenario, 0, 0, Limits(), "")
    print(json.dumps(run_episode(ep), indent=1))


if __name__ == "__main__":  # pragma: no cover
    main()
