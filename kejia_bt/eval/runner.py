"""Episodes on Ray: a pool of long-lived workers, one JSONL row per episode, resumable.

Each worker is a Ray actor (one CPU) that runs one episode at a time in its own process and
lives for the whole suite (a run with ``workers = N`` gets N workers of its own, which take its
episodes in order: the soak's long-lived worker). The driver hands an episode to each idle
worker, writes every record to ``OUT/results.jsonl`` as it comes (flushed: a crash or Ctrl-C
loses at most the episodes then running), and on a rerun skips the episodes already recorded.

Nothing an episode does stops the suite: an exception is a ``crash`` record with its traceback;
the worker stops an episode past its wall-clock or memory limit itself (``hang``, ``leak``, with
where it was); a worker stuck in native code past the limit (plus a grace) is killed by the
driver, after it asked the worker for the episode's stack, and replaced; a worker that dies
(a segfault) is a ``crash`` and is replaced.

``address=None`` starts a local Ray with one worker per core; ``"auto"`` or ``"ray://HOST:PORT"``
joins an existing cluster: the working folder (the repository) is shipped to it as Ray's
``working_dir``, so the suite's paths (relative to it) mean the same there, and generated
scenario files come back to be written here.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
import traceback
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TextIO

from kejia_bt.eval.suite import Episode, Limits, Suite

GRACE_S = 10.0
"""Seconds past an episode's wall-clock limit before the driver kills its worker."""

STARTUP_S = 120.0
"""Seconds a new worker may take to start (imports, a cluster's working_dir) before its first
episode's clock runs on the driver (the worker times its episodes itself)."""

EXCLUDES = [".venv/", ".git/", "**/__pycache__/", "*.mp4", "bench/results/", ".hypothesis/", ".pytest_cache/",
            ".mypy_cache/", ".ruff_cache/", "*.egg-info/"]
"""What is not shipped to a cluster with the working folder."""


class _Worker:
    """The body of a Ray actor: runs episodes one at a time (a second thread answers ``stack``)."""

    def __init__(self, root: str | None, niceness: int | None = None) -> None:
        if niceness is not None:  # (the driver's: see _niceness)
            try:
                os.setpriority(os.PRIO_PROCESS, 0, niceness)
            except (OSError, AttributeError):  # not allowed to raise its priority: it stays as Ray made it
                pass
        if root and os.path.isdir(root):  # a local cluster: the driver's folder; a remote one: Ray's working_dir
            os.chdir(root)
            if root not in sys.path:
                sys.path.insert(0, root)
        import kejia_bt.executive  # noqa: F401 - imported once, before the first episode's memory is measured
        import kejia_bt.trees  # noqa: F401
        import kejia_bt.worlds.registry  # noqa: F401

        self.count = 0
        self.thread: int | None = None
        self.commit = _commit()  # the code this worker runs (it imports it once: later edits are not in it)

    def run(self, episode: Episode, scenario_text: str | None) -> dict:
        from kejia_bt.eval.episode import run_episode

        self.thread = threading.get_ident()
        record = run_episode(episode, scenario_text, first=self.count == 0)
        record["worker_episode"] = self.count
        if self.commit:
            record["commit"] = self.commit
        record["niceness"] = _niceness()
        self.count += 1
        self.thread = None
        return record

    def stack(self) -> str:
        """Where the running episode is now (its thread's Python stack)."""
        frame = sys._current_frames().get(self.thread) if self.thread is not None else None
        return "".join(traceback.format_stack(frame)) if frame is not None else "(no episode running)"


@dataclass
class Options:
    out: Path
    address: str | None = None
    workers: int | None = None
    retry: bool = False  # run again the episodes recorded as crash or hang
    limit: int | None = None  # only the first episodes of the suite
    stream: TextIO = field(default_factory=lambda: sys.stderr)


def read_results(path: Path) -> dict[str, dict]:
    """The records of ``results.jsonl`` by episode id (the last of each; a torn last line is dropped)."""
    records: dict[str, dict] = {}
    if not path.is_file():
        return records
    good: list[str] = []
    torn = False
    with path.open(encoding="utf-8", errors="replace") as f:
        for line in f:
            try:
                record = json.loads(line)
                records[record["id"]] = record
                good.append(line if line.endswith("\n") else line + "\n")
            except (ValueError, KeyError, TypeError):
                torn = True
    if torn:  # a line cut by a crash or Ctrl-C: rewrite the file without it
        path.write_text("".join(good), encoding="utf-8")
    return records


class Progress:
    """One line: episodes done, success and scored-correct so far, failures, ETA."""

    def __init__(self, total: int, done: int, stream: TextIO) -> None:
        self.total, self.done, self.stream = total, done, stream
        self.new = self.success = self.correct = 0
        self.bad: dict[str, int] = {"crash": 0, "hang": 0, "leak": 0}
        self.start = time.monotonic()
        self.live = hasattr(stream, "isatty") and stream.isatty()
        self.last = 0.0

    def add(self, record: dict) -> None:
        self.new += 1
        self.done += 1
        self.success += record.get("outcome") == "success"
        self.correct += bool(record.get("correct"))
        if record.get("status") in self.bad:
            self.bad[record["status"]] += 1
        self.draw()

    def line(self) -> str:
        elapsed = time.monotonic() - self.start
        left = self.total - self.done
        eta = elapsed / self.new * left if self.new else float("nan")
        width = 24
        filled = int(width * self.done / max(1, self.total))
        n = max(1, self.new)
        problems = " ".join(f"{k} {v}" for k, v in self.bad.items())
        return (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} episodes  "
                f"success {100 * self.success / n:.1f}%  correct {100 * self.correct / n:.1f}%  {problems}  "
                f"ETA {_duration(eta)}")

    def draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if self.live:
            self.stream.write("\r" + self.line() + "\x1b[K")
            self.stream.flush()
        elif force or now - self.last > 10 or self.done == self.total:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self.last = now

    def close(self) -> None:
        if self.live:
            self.stream.write("\n")
            self.stream.flush()


def _duration(seconds: float) -> str:
    if seconds != seconds:  # nan
        return "?"
    seconds = int(seconds)
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    if seconds >= 60:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds}s"


def _failed_record(episode: Episode, status: str, reason: str, tb: str, wall: float) -> dict:
    trial = ({"trial_kind": episode.trial, "method": episode.method, "condition": episode.condition,
              "params": dict(episode.params)} if episode.trial else {})
    return {**trial, "id": episode.id, "run": episode.run, "tree": episode.tree, "world": episode.world,
            "scenario": episode.scenario, "seed": episode.seed, "repeat": episode.repeat, "group": episode.group,
            "status": status, "outcome": None, "reason": reason, "replans": None, "ticks": None,
            "world_time_s": None, "wall_s": round(max(0.0, wall), 3), "events": {}, "memory": {}, "correct": False,
            "traceback": tb[-8000:], "started": time.time() - max(0.0, wall)}


class _Pool:
    def __init__(self, name: str, size: int, queue: deque[Episode]) -> None:
        self.name, self.size, self.queue = name, size, queue
        self.idle: list = []


def evaluate(suite: Suite, options: Options) -> list[dict]:
    """Run the suite's episodes not yet in ``OUT/results.jsonl``; every record of the suite."""
    import ray

    out = options.out
    out.mkdir(parents=True, exist_ok=True)
    root = Path.cwd().resolve()
    episodes = suite.episodes(out, root)[:options.limit]
    results_path = out / "results.jsonl"
    done = read_results(results_path)
    if options.retry:
        done = {k: v for k, v in done.items() if v.get("status") not in ("crash", "hang")}
    wanted = {e.id for e in episodes}
    todo = [e for e in episodes if e.id not in done]
    progress = Progress(len(episodes), sum(1 for k in done if k in wanted), options.stream)
    stale = _stale(done, wanted)
    if stale:
        print(f"kejia eval: {stale} (a rerun resumes: move {results_path} away to measure this code)", file=options.stream)
    if not todo:
        print(f"kejia eval: all {len(episodes)} episodes already recorded in {results_path}", file=options.stream)
        return [done[e.id] for e in episodes]

    shared = deque(e for e in todo if not e.pool)
    own: dict[str, deque[Episode]] = {}
    for e in todo:
        if e.pool:
            own.setdefault(e.pool, deque()).append(e)
    sizes = {run.name: run.workers or 1 for run in suite.runs}
    remote = options.address is not None
    started_ray = not ray.is_initialized()  # a caller's own Ray session (a test's) is used and left running
    dedicated = sum(min(sizes[p], len(q)) for p, q in own.items())
    if started_ray and not remote:
        shared_size = min(len(shared), options.workers or os.cpu_count() or 1)
        _start_ray(ray, options, root, cpus=shared_size + dedicated)
    else:
        if started_ray:
            _start_ray(ray, options, root)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        shared_size = min(len(shared), options.workers or max(1, cpus - dedicated))
    pools = [_Pool("", shared_size, shared)] if shared else []
    pools += [_Pool(name, min(sizes[name], len(q)), q) for name, q in own.items()]
    Actor = ray.remote(num_cpus=1, max_concurrency=2, max_restarts=0)(_Worker)
    worker_root = None if remote else str(root)

    fresh: set = set()  # actors that have not answered yet: their start-up is not the episode's time

    def spawn():
        actor = Actor.remote(worker_root, None if remote else _niceness())
        fresh.add(actor)
        return actor

    for pool in pools:
        pool.idle = [spawn() for _ in range(pool.size)]
    busy: dict = {}  # ref -> (actor, episode, started, pool)
    stream = options.stream
    print(f"kejia eval: {len(todo)} of {len(episodes)} episodes to run on "
          f"{sum(p.size for p in pools)} worker(s){' at ' + options.address if remote else ''}; "
          f"results in {results_path}", file=stream)
    records = dict(done)
    try:
        with results_path.open("a", encoding="utf-8") as sink:
            def write(record: dict, episode: Episode) -> None:
                text = record.pop("scenario_text", None)
                if text is not None and episode.scenario:
                    path = Path(episode.scenario) if os.path.isabs(episode.scenario) else root / episode.scenario
                    path.parent.mkdir(parents=True, exist_ok=True)
                    path.write_text(text, encoding="utf-8")
                sink.write(json.dumps(record, sort_keys=True) + "\n")
                sink.flush()
                records[record["id"]] = record
                progress.add(record)

            while busy or any(p.queue for p in pools):
                for pool in pools:
                    while pool.idle and pool.queue:
                        episode = pool.queue.popleft()
                        actor = pool.idle.pop()
                        ref = actor.run.remote(episode, _scenario_text(episode, root, remote))
                        busy[ref] = (actor, episode, time.monotonic(), pool)
                        if actor in fresh:
                            fresh.discard(actor)
                            busy[ref] = (actor, episode, time.monotonic() + STARTUP_S, pool)
                ready, _ = ray.wait(list(busy), num_returns=1, timeout=0.5)
                for ref in ready:
                    actor, episode, started, pool = busy.pop(ref)
                    try:
                        record = ray.get(ref)
                        pool.idle.append(actor)
                    except Exception as exc:  # the worker died (a segfault, killed for memory)
                        record = _failed_record(episode, "crash", f"the worker died: {type(exc).__name__}: "
                                                f"{str(exc).splitlines()[0] if str(exc) else ''}",
                                                traceback.format_exc(), time.monotonic() - started)
                        _kill(ray, actor)
                        pool.idle.append(spawn())
                    write(record, episode)
                now = time.monotonic()
                for ref, (actor, episode, started, pool) in list(busy.items()):
                    if now - started <= episode.limits.episode_s + GRACE_S:
                        continue
                    try:
                        stack = ray.get(actor.stack.remote(), timeout=5)
                    except Exception:  # noqa: BLE001 - it does not answer either
                        stack = "(the worker did not answer: stuck in native code)"
                    _kill(ray, actor)
                    busy.pop(ref)
                    pool.idle.append(spawn())
                    write(_failed_record(episode, "hang", f"ran past the wall-clock limit of {episode.limits.episode_s:g} s "
                                         "(the worker was killed)", stack, now - started), episode)
    except KeyboardInterrupt:
        for actor, *_ in busy.values():
            _kill(ray, actor)
        progress.close()
        if started_ray:
            ray.shutdown()
        print(f"kejia eval: interrupted: {progress.done} of {len(episodes)} episodes are recorded in "
              f"{results_path}; the same command goes on from there", file=stream)
        raise
    progress.close()
    for pool in pools:
        for actor in pool.idle:
            _kill(ray, actor)
    if started_ray:
        ray.shutdown()
    return [records[e.id] for e in episodes if e.id in records]


def _scenario_text(episode: Episode, root: Path, remote: bool) -> str | None:
    """The scenario's TOML to send along: a generated case already written (a resumed suite
    replays the same file), or any file when the worker is on another machine."""
    if episode.scenario is None:
        return None
    path = Path(episode.scenario) if os.path.isabs(episode.scenario) else root / episode.scenario
    if episode.generated is not None or remote:
        return path.read_text(encoding="utf-8") if path.is_file() else None
    return None


def _kill(ray, actor) -> None:
    try:
        ray.kill(actor, no_restart=True)
    except Exception:  # noqa: BLE001 - already gone
        pass


def _start_ray(ray, options: Options, root: Path, cpus: int | None = None) -> None:
    """Start (or join) Ray; one that cannot be had is a one-line error (``--address``, exit 2)."""
    try:
        _init_ray(ray, options, root, cpus)
    except Exception as exc:  # noqa: BLE001 - Ray's own errors: no cluster there, a bad address, ...
        from kejia_bt.errors import KejiaError

        where = f"--address {options.address}" if options.address else "a local Ray"
        raise KejiaError(f"{where}: Ray does not start: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}") from None


def _stale(done: dict[str, dict], wanted: set) -> str:
    """What the episodes already recorded ran at, when not all at this code's commit (else '')."""
    here = _commit()
    kept = [r for k, r in done.items() if k in wanted]
    other = [r.get("commit") or "unrecorded" for r in kept if (r.get("commit") or "") != here]
    if not here or not other:
        return ""
    return (f"{len(other)} of the {len(kept)} episodes already recorded ran at other code "
            f"({', '.join(sorted(set(other)))}; this is {here})")


def _commit() -> str:
    """The working folder's git commit (``+dirty`` with local changes to tracked files), or ''."""
    import subprocess

    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True,
                              timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    return head + ("+dirty" if head and dirty else "")


def _niceness() -> int | None:
    """This process's priority; local workers take the driver's. Ray starts its workers at niceness 15,
    so beside any other work on the machine (a build, a benchmark) the episodes ran about three
    times slower than their own timings said (300 s of wall time per simulated popcorn episode)."""
    try:
        return os.getpriority(os.PRIO_PROCESS, 0)
    except (OSError, AttributeError):  # (no such call on this platform)
        return None


def _init_ray(ray, options: Options, root: Path, cpus: int | None) -> None:
    import logging

    common = {"include_dashboard": False, "log_to_driver": False, "logging_level": logging.ERROR,
              "configure_logging": True}
    os.environ.setdefault("RAY_DEDUP_LOGS", "0")
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if options.address is None:
        # "local": a new cluster of this process's own, even where `ray start` left an address behind
        ray.init(address="local", num_cpus=max(cpus or 1, 1), **common)
        return
    runtime_env = {"working_dir": str(root), "excludes": EXCLUDES + [str(options.out.resolve().relative_to(root)) + "/"
                                                                       if options.out.resolve().is_relative_to(root) else ""]}
    runtime_env["excludes"] = [x for x in runtime_env["excludes"] if x]
    ray.init(address=options.address, runtime_env=runtime_env, **{k: v for k, v in common.items() if k != "include_dashboard"})


def limits_json(limits: Limits) -> dict:
    return asdict(limits)
