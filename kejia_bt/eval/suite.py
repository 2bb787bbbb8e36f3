"""Suite files: which episodes ``kejia eval`` runs, in TOML.

::

    description = "popcorn and coffee under generated disturbances"

    [limits]                       # for every run (a run's own limits = { ... } override them)
    episode_s = 120                # wall-clock seconds an episode may take (else: a hang)
    memory_mb = 4000               # a worker above this during an episode is stopped (a leak)
    leak_mb = 100                  # a worker keeping this much more after an episode: a leak
    max_replans = 10               # the executive's replan budget
    time_limit = 300               # seconds of world time (the executive gives up after it)
    ticks_per_action = 3           # symbolic world: ticks an action takes

    [[run]]
    name = "popcorn"               # names the episodes (unique in the suite)
    trees = ["../../trees/popcorn.xml"]   # or tree = "..."; paths are relative to this file
    worlds = ["symbolic"]          # or world = "..." (any kind of kejia run --world)
    scenarios = ["../../scenarios/scenario*.toml", "none"]   # files or globs; "none": undisturbed
    generate = { n = 100, per_episode = [1, 3], seed = 0 }   # and/or generated cases
    seeds = 10                     # a count (0..9), a list [0, 4], or { from = 10, count = 5 }
    repeat = 1                     # each episode this many times (a soak)
    workers = 1                    # the run's own long-lived workers, in order (default: the shared pool)

    [[run]]
    name = "table2"                # a trial instead of trees: one skill, by a method, under a condition
    trial = "press"                # a trial kind (kejia_bt.eval.trials)
    methods = ["open_loop", "end_to_end"]   # default: all the kind's
    conditions = ["undisturbed"]   # default: all the kind's
    params = { start_within_m = 2.0 }       # the kind's parameters
    seeds = 15

The episodes of a run are its trees x worlds x (scenarios + generated cases) x seeds x repeat,
or, for a trial, its methods x conditions x seeds x repeat.
Every fault is one located line (``suite.toml:12: [[run]] 2: 'seeds': ...``), exit 2.
"""

from __future__ import annotations

import glob
import os
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from kejia_bt.errors import KejiaError, quoted
from kejia_bt.inputs import read_text
from kejia_bt.worlds.scenario import _kind, _Lines


class SuiteError(KejiaError):
    """A suite file that does not parse or names something unknown."""


@dataclass(frozen=True)
class Limits:
    episode_s: float = 120.0
    memory_mb: int = 4000
    leak_mb: int = 100
    max_replans: int = 10
    time_limit: float | None = 300.0
    ticks_per_action: int = 3


_LIMIT_TYPES = {"episode_s": float, "memory_mb": int, "leak_mb": int, "max_replans": int, "time_limit": float,
                "ticks_per_action": int}
_LIMIT_RANGES = {"episode_s": (0.01, 1e6), "memory_mb": (64, 1_000_000), "leak_mb": (1, 1_000_000),
                 "max_replans": (0, 1000), "time_limit": (0.001, 1e7), "ticks_per_action": (1, 1000)}


@dataclass(frozen=True)
class Generate:
    n: int
    per_episode: tuple[int, int] = (1, 3)
    seed: int = 0


@dataclass(frozen=True)
class Run:
    name: str
    trees: tuple[str, ...]
    worlds: tuple[str, ...]
    scenarios: tuple[str | None, ...]  # None: undisturbed
    generate: Generate | None
    seeds: tuple[int, ...]
    repeat: int
    workers: int | None
    limits: Limits
    line: int
    trial: str = ""  # a trial kind's name (then trees, worlds and scenarios are empty)
    methods: tuple[str, ...] = ()
    conditions: tuple[str, ...] = ()
    params: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class Episode:
    """One episode to run: everything a worker needs (paths relative to the suite's root)."""

    id: str
    run: str
    tree: str
    world: str
    scenario: str | None  # a scenario file (a generated one: under the output folder), None: undisturbed
    seed: int
    repeat: int
    limits: Limits
    pool: str  # "" the shared pool, else the run's own workers
    generated: tuple[str, int, int, int, int] | None = None  # (tree, seed, index, low, high) of a generated case
    group: str = ""  # what the report groups it under
    trial: str = ""  # a trial's episode: its kind, method, condition and parameters (tree and world "")
    method: str = ""
    condition: str = ""
    params: tuple[tuple[str, object], ...] = ()


@dataclass
class Suite:
    path: str
    description: str
    runs: list[Run] = field(default_factory=list)

    def episodes(self, out: Path, root: Path) -> list[Episode]:
        """Every episode, in order; generated cases' files are named under ``out/scenarios``."""
        found: list[Episode] = []
        for run in self.runs:
            pool = run.name if run.workers else ""
            if run.trial:  # seed by seed (a kitchen's methods and conditions side by side: a part run compares)
                for seed in run.seeds:
                    for condition in run.conditions:
                        for method in run.methods:
                            group = f"{run.name}: {run.trial} {method} {condition}"
                            for rep in range(run.repeat):
                                eid = f"{run.name}/{run.trial}/{method}/{condition}/s{seed}" + (f"/r{rep}" if run.repeat > 1 else "")
                                found.append(Episode(eid, run.name, "", "", None, seed, rep, run.limits, pool,
                                                     group=group, trial=run.trial, method=method,
                                                     condition=condition, params=run.params))
                continue
            per_tree: list[list[Episode]] = []
            for tree in run.trees:
                stem = Path(tree).stem
                cases: list[tuple[str | None, str, tuple | None]] = [
                    (s, Path(s).stem if s else "none", None) for s in run.scenarios]
                if run.generate:
                    g = run.generate
                    for i in range(g.n):
                        file = out / "scenarios" / run.name / stem / f"gen{g.seed}-{i:04d}.toml"
                        cases.append((_relative(file, root), f"gen{g.seed}-{i:04d}",
                                      (tree, g.seed, i, *g.per_episode)))
                mine: list[Episode] = []
                for world in run.worlds:
                    for scenario, name, generated in cases:
                        group = f"{run.name}: {stem} {world} " + (f"generated (seed {generated[1]})" if generated else name)
                        for seed in run.seeds:
                            for rep in range(run.repeat):
                                eid = f"{run.name}/{stem}/{world}/{name}/s{seed}" + (f"/r{rep}" if run.repeat > 1 else "")
                                mine.append(Episode(eid, run.name, tree, world, scenario, seed, rep, run.limits,
                                                    pool, generated, group))
                per_tree.append(mine)
            # the trees' episodes take turns (a long-lived worker meets every domain early on)
            for i in range(max((len(m) for m in per_tree), default=0)):
                found.extend(m[i] for m in per_tree if i < len(m))
        return found


def _relative(path: Path, root: Path) -> str:
    try:
        return str(Path(os.path.abspath(path)).relative_to(root))
    except ValueError:
        return os.path.abspath(path)


_SUITE_KEYS = {"description", "limits", "run"}
_RUN_KEYS = {"name", "tree", "trees", "world", "worlds", "scenarios", "generate", "seeds", "repeat", "workers", "limits",
             "trial", "methods", "conditions", "params"}
_TREE_KEYS = {"tree", "trees", "world", "worlds", "scenarios", "generate"}
_TRIAL_KEYS = {"trial", "methods", "conditions", "params"}
_GEN_KEYS = {"n", "per_episode", "seed"}
MAX_EPISODES = 1_000_000


class _Reader:
    def __init__(self, path: Path, text: str) -> None:
        self.path = path
        self.lines = _Lines(text)

    def fail(self, index: int | None, key: str | None, what: str, section: str = "run") -> SuiteError:
        line = self.lines.line(section, index or 1, key) if index else self.lines.line(section or "", 1, key)
        table = f"[[run]] {index}: " if index else (f"[{section}]: " if section else "")
        return SuiteError(f"{self.path}:{line}: {table}{f'{key!r}: ' if key else ''}{what}")

    def whole(self, value, index, key, low: int, high: int, section: str = "run") -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(index, key, f"must be a whole number, not {_kind(value)}", section)
        if not low <= value <= high:
            raise self.fail(index, key, f"must be from {low:,} to {high:,}, not {value:,}", section)
        return value

    def limits(self, table, base: Limits, index: int | None, section: str) -> Limits:
        if not isinstance(table, dict):
            raise self.fail(index, "limits" if index else None, f"must be a table, not {_kind(table)}", section)
        changes = {}
        for key, value in table.items():
            if key not in _LIMIT_TYPES:
                raise self.fail(index, key if not index else "limits",
                                f"unknown limit {quoted(key, 40)} (known: {', '.join(sorted(_LIMIT_TYPES))})", section)
            low, high = _LIMIT_RANGES[key]
            if _LIMIT_TYPES[key] is int:
                changes[key] = self.whole(value, index, key if not index else "limits", int(low), int(high), section)
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
                raise self.fail(index, key if not index else "limits",
                                f"{key} must be a number from {low:g} to {high:g}, not {_kind(value)}", section)
            changes[key] = float(value)
        return replace(base, **changes)

    def seeds(self, value, i: int) -> tuple[int, ...]:
        if isinstance(value, int) and not isinstance(value, bool):
            return tuple(range(self.whole(value, i, "seeds", 1, MAX_EPISODES)))
        if isinstance(value, dict):
            if set(value) != {"from", "count"}:
                raise self.fail(i, "seeds", "a table of seeds is { from = FIRST, count = N }")
            first = self.whole(value["from"], i, "seeds", 0, 2**31 - 1)
            return tuple(range(first, first + self.whole(value["count"], i, "seeds", 1, MAX_EPISODES)))
        if isinstance(value, list) and value:
            seeds = tuple(self.whole(s, i, "seeds", 0, 2**31 - 1) for s in value)
            if len(set(seeds)) != len(seeds):
                raise self.fail(i, "seeds", "a seed is listed twice")
            return seeds
        raise self.fail(i, "seeds", f"expected a count, a list of seeds or {{ from, count }}, not {_kind(value)}")

    def trial(self, item: dict, i: int):
        """(kind, methods, conditions, params) of a trial's run, each checked against the kind."""
        from kejia_bt.eval.trials import TrialKindError, trial_kind

        name = item["trial"]
        if not isinstance(name, str):
            raise self.fail(i, "trial", f"must be a trial kind's name, not {_kind(name)}")
        try:
            kind = trial_kind(name)
        except TrialKindError as exc:
            raise self.fail(i, "trial", str(exc)) from None
        chosen = {}
        for key, known in (("methods", kind.methods), ("conditions", kind.conditions)):
            value = item.get(key, list(known))
            values = [value] if isinstance(value, str) else value
            if not isinstance(values, list) or not values or not all(isinstance(v, str) for v in values):
                raise self.fail(i, key, f"expected a name or a list of names, not {_kind(value)}")
            for v in values:
                if v not in known:
                    raise self.fail(i, key, f"{quoted(v, 40)} is not one of the {name} trial's {key} ({', '.join(known)})")
            if len(set(values)) != len(values):
                raise self.fail(i, key, "a name is listed twice")
            chosen[key] = tuple(values)
        params = item.get("params", {})
        if not isinstance(params, dict):
            raise self.fail(i, "params", f"must be a table, not {_kind(params)}")
        for key, value in params.items():
            if key not in kind.params:
                raise self.fail(i, "params", f"the {name} trial has no parameter {quoted(key, 40)} "
                                             f"(it has: {', '.join(kind.params) or 'none'})")
            default = kind.params[key]
            number = isinstance(default, (int, float)) and not isinstance(default, bool)
            if (number and (isinstance(value, bool) or not isinstance(value, (int, float)))) or \
                    (not number and type(value) is not type(default)):
                word = "a number" if number else {bool: "true or false", str: "a string"}.get(type(default), type(default).__name__)
                raise self.fail(i, "params", f"{key} must be {word}, not {_kind(value)}")
        return name, chosen["methods"], chosen["conditions"], tuple(sorted(params.items()))

    def paths(self, value, index: int, key: str, folder: Path, root: Path, *, none_ok: bool = False) -> tuple[str | None, ...]:
        items = [value] if isinstance(value, str) else value
        if not isinstance(items, list) or not items or not all(isinstance(v, str) for v in items):
            raise self.fail(index, key, f"expected a file or a list of files, not {_kind(value)}")
        out: list[str | None] = []
        for item in items:
            if none_ok and item == "none":
                out.append(None)
                continue
            pattern = str(folder / item)
            matches = sorted(glob.glob(pattern)) if any(c in item for c in "*?[") else [pattern]
            if not matches:
                raise self.fail(index, key, f"{quoted(item, 80)} matches no file (relative to {folder})")
            for match in matches:
                if not Path(match).is_file():
                    raise self.fail(index, key, f"{quoted(item, 80)}: no such file ({os.path.normpath(match)})")
                out.append(_relative(Path(match), root))
        return tuple(out)


def load_suite(path: str | Path, root: Path | None = None) -> Suite:
    """Read a suite file (paths in it are relative to its folder; kept relative to ``root``).

    Raises:
        SuiteError: one located line: not UTF-8 TOML, an unknown key, a value of the wrong type
            or out of range, a file that does not exist, a world kind that does not exist.
    """
    from kejia_bt.worlds.registry import world_kinds

    path = Path(path)
    root = (root or Path.cwd()).resolve()
    text = read_text(path, "suite file", SuiteError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"\(at line (\d+), column (\d+)\)$", str(exc))
        what = re.sub(r"\s*\(at line \d+, column \d+\)$", "", str(exc))
        raise SuiteError(f"{path}:{m.group(1)}:{m.group(2)}: {what}" if m else f"{path}:1: {exc}") from None
    except RecursionError:
        raise SuiteError(f"{path}:1: values nest too deep") from None
    read = _Reader(path, text)
    for key in data:
        if key not in _SUITE_KEYS:
            raise read.fail(None, None, f"unknown key {quoted(key, 40)} (known: {', '.join(sorted(_SUITE_KEYS))})", "")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise read.fail(None, "description", f"must be a string, not {_kind(description)}", "")
    base = read.limits(data.get("limits", {}), Limits(), None, "limits")
    runs = data.get("run")
    if not isinstance(runs, list) or not runs or not all(isinstance(r, dict) for r in runs):
        raise read.fail(None, None, "a suite needs at least one [[run]] table", "")
    folder = path.parent
    kinds = world_kinds()
    suite = Suite(str(path), description)
    names: set[str] = set()
    total = 0
    for i, item in enumerate(runs, 1):
        for key in item:
            if key not in _RUN_KEYS:
                raise read.fail(i, key, f"unknown key (known: {', '.join(sorted(_RUN_KEYS))})")
        name = item.get("name", f"run{i}")
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]{1,60}", name):
            raise read.fail(i, "name", f"must be a name of letters, digits, '_', '.', '-', not {_kind(name)}")
        if name in names:
            raise read.fail(i, "name", f"{quoted(name)} names another run too")
        names.add(name)
        if "trial" in item:
            both = sorted(set(item) & _TREE_KEYS)
            if both:
                raise read.fail(i, both[0], "a trial's run names no trees, worlds, scenarios or generated cases")
            trial = read.trial(item, i)
        else:
            extra = sorted(set(item) & (_TRIAL_KEYS - {"trial"}))
            if extra:
                raise read.fail(i, extra[0], "only a trial's run (trial = \"...\") has methods, conditions or params")
            trial = None
        seeds = read.seeds(item.get("seeds", [0]), i)
        repeat = read.whole(item.get("repeat", 1), i, "repeat", 1, MAX_EPISODES)
        workers = read.whole(item["workers"], i, "workers", 1, 4096) if "workers" in item else None
        limits = read.limits(item.get("limits", {}), base, i, "run")
        if trial is not None:
            kind, methods, conditions, params = trial
            run = Run(name, (), (), (), None, seeds, repeat, workers, limits, read.lines.line("run", i),
                      trial=kind, methods=methods, conditions=conditions, params=params)
            total += len(methods) * len(conditions) * len(seeds) * repeat
            if total > MAX_EPISODES:
                raise read.fail(i, None, f"the suite has more than {MAX_EPISODES:,} episodes")
            suite.runs.append(run)
            continue
        if ("tree" in item) == ("trees" in item):
            raise read.fail(i, None, "give exactly one of 'tree' or 'trees'")
        key = "tree" if "tree" in item else "trees"
        trees = read.paths(item[key], i, key, folder, root)
        wkey = "world" if "world" in item else "worlds"
        worlds_value = item.get(wkey, "symbolic")
        worlds = [worlds_value] if isinstance(worlds_value, str) else worlds_value
        if not isinstance(worlds, list) or not worlds or not all(isinstance(w, str) for w in worlds):
            raise read.fail(i, wkey, f"expected a world kind or a list of them, not {_kind(worlds_value)}")
        for world in worlds:
            if world not in kinds:
                raise read.fail(i, wkey, f"no world kind {quoted(world, 40)} (kinds: {', '.join(kinds)})")
        scenarios: tuple[str | None, ...] = ()
        if "scenarios" in item:
            scenarios = read.paths(item["scenarios"], i, "scenarios", folder, root, none_ok=True)
        generate = None
        if "generate" in item:
            g = item["generate"]
            if not isinstance(g, dict):
                raise read.fail(i, "generate", f"must be a table, e.g. {{ n = 100, per_episode = [1, 3] }}, not {_kind(g)}")
            unknown = set(g) - _GEN_KEYS
            if unknown or "n" not in g:
                raise read.fail(i, "generate", f"needs n (and optionally per_episode, seed); got "
                                               f"{', '.join(quoted(k, 20) for k in sorted(g)) or 'nothing'}")
            n = read.whole(g["n"], i, "generate", 1, MAX_EPISODES)
            pe = g.get("per_episode", [1, 3])
            if (not isinstance(pe, list) or len(pe) != 2 or any(isinstance(v, bool) or not isinstance(v, int) for v in pe)
                    or not 1 <= pe[0] <= pe[1] <= 20):
                raise read.fail(i, "generate", f"per_episode must be [fewest, most] with 1 <= fewest <= most <= 20, not {_kind(pe)}")
            gseed = read.whole(g.get("seed", 0), i, "generate", 0, 2**31 - 1)
            if any(w != "symbolic" for w in worlds):
                raise read.fail(i, "generate", "generated cases are made and scored in the symbolic world: "
                                               "give world = \"symbolic\" (or a run of its own)")
            generate = Generate(n, (pe[0], pe[1]), gseed)
        if not scenarios and generate is None:
            scenarios = (None,)
        run = Run(name, tuple(t for t in trees if t), tuple(worlds), scenarios, generate, seeds, repeat, workers,
                  limits, read.lines.line("run", i))
        total += len(run.trees) * len(worlds) * (len(scenarios) + (generate.n if generate else 0)) * len(seeds) * repeat
        if total > MAX_EPISODES:
            raise read.fail(i, None, f"the suite has more than {MAX_EPISODES:,} episodes")
        suite.runs.append(run)
    return suite
