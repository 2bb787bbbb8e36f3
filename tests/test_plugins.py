"""Plugins through entry points: world kinds (``kejia run --world NAME``) and sub-commands (``kejia NAME``).

A user's own plugin is registered here as its package would register it, through a (faked)
``importlib.metadata`` entry point.
"""

from __future__ import annotations

import ast
import importlib.metadata
import json
import sys
import types
from pathlib import Path

import pytest

from kejia_bt.cli import build_parser, main
from kejia_bt.worlds.registry import SYMBOLIC, WorldKind, WorldKindError, world_kind, world_kinds
from kejia_bt.worlds.symbolic import SymbolicWorld

ROOT = Path(__file__).resolve().parent.parent
TREE = ROOT / "trees" / "popcorn.xml"
KITCHEN = [str(ROOT / "domains" / "kitchen.lp"), str(ROOT / "domains" / "instances" / "popcorn.lp")]

MADE: list[tuple] = []


def make_toy(domain, instance, *, scenario, ticks_per_action):
    MADE.append((Path(domain).name, Path(instance).name if instance else None, scenario, ticks_per_action))
    return SymbolicWorld(domain, instance, ticks_per_action=ticks_per_action)


class ToyRecorder:
    def __init__(self, world, path) -> None:
        self.path, self.frames, self.events = Path(path), 0, 0

    def event(self, event) -> None:
        self.events += 1

    def tick(self) -> None:
        self.frames += 1

    def close(self):
        self.path.write_text(f"{self.frames} frames\n")
        return self.path


def make_seeded(domain, instance, *, scenario, ticks_per_action, seed=0):
    MADE.append(("seed", seed))
    return SymbolicWorld(domain, instance, ticks_per_action=ticks_per_action)


TOY = WorldKind("toy", make=make_toy, description="a user's own world")
SEEDED = WorldKind("seeded", make=make_seeded)
FILMED = WorldKind("filmed", make=make_toy, recorder=ToyRecorder)
MISNAMED = WorldKind("something-else", make=make_toy)
NOT_A_KIND = object()


def register(monkeypatch, group: str, *entry_points: tuple[str, str]) -> None:
    """Add entry points to ``group`` as an installed distribution would."""
    real = importlib.metadata.entry_points
    extra = [importlib.metadata.EntryPoint(name, value, group) for name, value in entry_points]

    def fake(**params):
        found = real(**params)
        return importlib.metadata.EntryPoints([*found, *extra]) if params.get("group") == group else found

    monkeypatch.setattr(importlib.metadata, "entry_points", fake)


# --- world kinds ------------------------------------------------------------------------------


def test_the_registry_lists_symbolic_and_sapien_without_loading_them():
    kinds = world_kinds()
    assert list(kinds)[0] == "symbolic" and "sapien" in kinds
    assert kinds["symbolic"] is SYMBOLIC and world_kind("symbolic").recorder is None


def test_the_sapien_plugin_imports_no_simulator_at_module_level():
    tree = ast.parse((ROOT / "sim" / "plugin.py").read_text())
    top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    modules = {a.name for n in top if isinstance(n, ast.Import) for a in n.names} | {
        n.module for n in top if isinstance(n, ast.ImportFrom) and n.module}
    assert modules <= {"__future__", "kejia_bt.errors", "kejia_bt.worlds.registry"}, modules


@pytest.mark.sim
def test_the_sapien_kind_loads_with_its_recorder():
    pytest.importorskip("mani_skill", reason="the sim extra is not installed")
    kind = world_kinds()["sapien"]
    assert isinstance(kind, WorldKind) and kind.name == "sapien" and kind.recorder is not None and kind.description


def test_a_users_world_kind_is_picked_by_kejia_run(monkeypatch, capsys):
    register(monkeypatch, "kejia_bt.worlds", ("toy", f"{__name__}:TOY"))
    MADE.clear()
    assert "toy" in world_kinds() and world_kind("toy") is TOY
    assert main(["run", str(TREE), "--world", "toy", "--ticks-per-action", "2"]) == 0
    assert MADE == [("kitchen.lp", "popcorn.lp", None, 2)]
    assert "done: success" in capsys.readouterr().out


def test_seed_reaches_the_world_kind_and_the_log(monkeypatch, capsys, tmp_path):
    register(monkeypatch, "kejia_bt.worlds", ("seeded", f"{__name__}:SEEDED"))
    MADE.clear()
    log = tmp_path / "run.jsonl"
    assert main(["run", str(TREE), "--world", "seeded", "--seed", "7", "--log", str(log)]) == 0
    assert MADE == [("seed", 7)]
    first = json.loads(log.read_text().splitlines()[0])
    assert {"event": "Run", "tree": str(TREE), "world": "seeded", "seed": 7, "scenario": None}.items() <= first.items()


def test_a_kind_without_seed_refuses_a_seed_but_runs_without_one(monkeypatch, capsys):
    register(monkeypatch, "kejia_bt.worlds", ("toy", f"{__name__}:TOY"))
    assert main(["run", str(TREE), "--world", "toy", "--seed", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--seed 3" in err[0] and "takes no seed" in err[0]
    assert main(["run", str(TREE), "--world", "toy", "--seed", "0"]) == 0


@pytest.mark.parametrize("value", ["-1", "x", "1.5", str(2**31)])
def test_a_bad_seed_is_one_line_and_exit_2(capsys, value):
    with pytest.raises(SystemExit) as exit_:  # argparse's refusal
        main(["run", str(TREE), "--seed", value])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "--seed" in err[-1] and "Traceback" not in "".join(err)


def test_an_unknown_world_kind_is_one_located_line(monkeypatch, capsys):
    register(monkeypatch, "kejia_bt.worlds", ("toy", f"{__name__}:TOY"))
    assert main(["run", str(TREE), "--world", "sapein"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("kejia run: error: --world sapein: no world kind 'sapein'; close matches: sapien")
    assert "(kinds: symbolic, " in err and "toy" in err
    with pytest.raises(WorldKindError, match="no world kind 'tyo'; close matches: toy"):
        world_kind("tyo")


@pytest.mark.parametrize(("value", "why"), [
    ("kejia_no_such_module_xyz:KIND", "does not load: ModuleNotFoundError: No module named 'kejia_no_such_module_xyz'"),
    (f"{__name__}:NO_SUCH_NAME", "does not load: AttributeError"),
    (f"{__name__}:NOT_A_KIND", "is a object, not a WorldKind"),
    (f"{__name__}:MISNAMED", "is named 'something-else': the names must agree"),
])
def test_a_broken_world_plugin_is_a_clear_error_when_chosen_and_breaks_nothing_else(monkeypatch, capsys, value, why):
    register(monkeypatch, "kejia_bt.worlds", ("broken", value))
    assert main(["run", str(TREE), "--world", "broken"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"--world broken: world kind 'broken' (entry point broken = {value}) {why}" in err
    assert main(["run", str(TREE), "--world", "symbolic"]) == 0
    assert main(["plan", *KITCHEN]) == 0


def test_record_needs_a_kind_with_a_recorder(monkeypatch, capsys, tmp_path):
    register(monkeypatch, "kejia_bt.worlds", ("toy", f"{__name__}:TOY"), ("filmed", f"{__name__}:FILMED"))
    assert main(["run", str(TREE), "--world", "toy", "--record", str(tmp_path / "run.mp4")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "(the toy world has no recorder)" in err
    video = tmp_path / "run.mp4"
    assert main(["run", str(TREE), "--world", "filmed", "--record", str(video)]) == 0
    err = capsys.readouterr().err
    frames = int(video.read_text().split()[0])
    assert frames > 5 and f"wrote {video} ({frames} frames)" in err


# --- command plugins --------------------------------------------------------------------------


@pytest.fixture
def hello(monkeypatch):
    """A user's command plugin module ``kejia_hello_plugin`` (``kejia hello --name N``)."""
    module = types.ModuleType("kejia_hello_plugin", "Say hello: a user's own sub-command.")

    def add_parser(sub) -> None:
        p = sub.add_parser("hello", help="say hello")
        p.add_argument("--name", default="world")
        p.set_defaults(func=lambda args: print(f"hello, {args.name}") or 0)

    module.add_parser = add_parser  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "kejia_hello_plugin", module)
    return module


def test_a_users_command_plugin_runs(monkeypatch, capsys, hello):
    register(monkeypatch, "kejia_bt.commands", ("hello", "kejia_hello_plugin"))
    assert main(["hello", "--name", "KeJia"]) == 0
    assert capsys.readouterr().out == "hello, KeJia\n"


def test_kejia_help_lists_the_plugin_commands(monkeypatch, capsys, hello):
    register(monkeypatch, "kejia_bt.commands", ("hello", "kejia_hello_plugin"))
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    out = capsys.readouterr().out
    assert exit_.value.code == 0
    listed = {line.split()[0]: line for line in out.splitlines() if line.startswith("    ") and line.split()}
    assert "sim" in listed and "plan" in listed  # (sim's line: the first line of sim/cli.py's docstring)
    assert listed["hello"].split(None, 1)[1] == "Say hello: a user's own sub-command"


def test_a_plugin_command_is_imported_only_when_given(monkeypatch, capsys):
    register(monkeypatch, "kejia_bt.commands", ("lazy", "kejia_lazy_plugin_xyz"))
    loaded = []
    module = types.ModuleType("kejia_lazy_plugin_xyz")
    module.add_parser = lambda sub: loaded.append(sub.add_parser("lazy").set_defaults(func=lambda args: 0))  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "kejia_lazy_plugin_xyz", module)
    build_parser(["plan", "x"])
    build_parser()
    assert not loaded
    assert main(["lazy"]) == 0 and len(loaded) == 1


@pytest.mark.parametrize(("value", "why"), [
    ("kejia_no_such_module_xyz", "ModuleNotFoundError: No module named 'kejia_no_such_module_xyz'"),
    ("json", "AttributeError: module 'json' has no attribute 'add_parser'"),
])
def test_a_broken_command_plugin_breaks_no_other_command(monkeypatch, capsys, value, why):
    register(monkeypatch, "kejia_bt.commands", ("oops", value))
    assert main(["plan", *KITCHEN]) == 0
    assert capsys.readouterr().err == ""
    assert main(["oops", "--anything"]) == 2
    err = capsys.readouterr().err
    assert err == f"kejia oops: error: command plugin entry point oops = {value} does not load: {why}\n"


def test_a_plugin_cannot_take_a_built_in_name(monkeypatch, capsys, hello):
    register(monkeypatch, "kejia_bt.commands", ("plan", "kejia_hello_plugin"))
    assert main(["plan", *KITCHEN]) == 0
    captured = capsys.readouterr()
    assert "occurs(" in captured.out
    assert captured.err == ("kejia: warning: command plugin entry point plan = kejia_hello_plugin is skipped: "
                            "'plan' is a built-in command\n")
