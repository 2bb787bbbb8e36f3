"""``kejia plan`` and ``kejia check`` through main(argv); the standalone clingo run."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from kejia_bt.cli import main


def test_plan_prints_the_popcorn_plan_with_states(kitchen, capsys):
    assert main(["plan", str(kitchen[0]), str(kitchen[1])]) == 0
    out = capsys.readouterr().out
    assert "plan: 9 steps" in out
    assert "occurs(press(button),8)." in out and "s9: +cooked(corn) -heating(oven)" in out


def test_plan_json_and_explanations(kitchen, capsys):
    assert main(["plan", str(kitchen[0]), str(kitchen[1]), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "solved" and len(data["steps"]) == 9
    code = main(["plan", str(kitchen[0]), str(kitchen[1]), "--constraint", ":- occurs(open(oven),t).", "--horizon", "15"])
    assert code == 1
    assert capsys.readouterr().out.strip() == 'no plan within 15 steps: goal cooked(corn) cannot hold together with constraint ":- occurs(open(oven),t)."'


def test_plan_unknown_goal_exits_2(kitchen, capsys):
    assert main(["plan", str(kitchen[0]), str(kitchen[1]), "--goal", "cooked(popcorn)"]) == 2
    err = capsys.readouterr().err
    assert "close matches: cooked(corn)" in err and err.count("\n") == 1


@pytest.mark.parametrize("pair", ["kitchen", "household"])
def test_check_passes_the_shipped_domains(pair, request, capsys):
    domain, instance = request.getfixturevalue(pair)
    assert main(["check", str(domain), str(instance)]) == 0
    assert capsys.readouterr().out.startswith("OK ")


def _broken(kitchen, tmp_path, old: str, new: str):
    text = kitchen[0].read_text()
    assert old in text
    path = tmp_path / "kitchen.lp"
    path.write_text(text.replace(old, new))
    return path


def test_check_locates_a_missing_inertia_rule(kitchen, tmp_path, capsys):
    path = _broken(kitchen, tmp_path, "h(cooked(F), t) :- h(cooked(F), t-1).\n", "")
    assert main(["check", str(path), str(kitchen[1])]) == 2
    err = capsys.readouterr().err
    assert f"{path}:" in err and "fluent cooked/1 has no inertia rule" in err


def test_check_locates_missing_conditions_and_effects(kitchen, tmp_path, capsys):
    path = _broken(kitchen, tmp_path, ":- occurs(wait(V), t), not h(heating(V), t-1).\n", "")
    path.write_text(path.read_text().replace("h(cooked(F), t) :- occurs(wait(V), t), h(in(O,V), t-1), food(F,O).\n", ""))
    assert main(["check", str(path), str(kitchen[1])]) == 2
    err = capsys.readouterr().err
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1) if text.startswith("action(wait(V))"))
    assert f"{path}:{line}:1: action wait/1 has no conditions" in err
    assert f"{path}:{line}:1: action wait/1 has no effects" in err


def test_check_locates_an_observable_that_is_not_a_fluent(kitchen, tmp_path, capsys):
    path = _broken(kitchen, tmp_path, "observable(F) :- fluent(F).", "observable(F) :- fluent(F).\nobservable(smell(V)) :- oven(V).")
    assert main(["check", str(path), str(kitchen[1])]) == 2
    assert "observable smell(oven) is not a fluent" in capsys.readouterr().err


def test_check_finds_wrong_inertia_semantically(kitchen, tmp_path, capsys):
    # An inertia rule is written, but it is wrong: cooked corn is forgotten once the heating stops.
    path = _broken(kitchen, tmp_path, "h(cooked(F), t) :- h(cooked(F), t-1).",
                   "h(cooked(F), t) :- h(cooked(F), t-1), h(heating(V), t-1), oven(V).")
    assert main(["check", str(path), str(kitchen[1])]) == 2
    assert "cooked(corn) is lost (inertia is not right)" in capsys.readouterr().err


def test_check_locates_a_syntax_error(kitchen, tmp_path, capsys):
    path = _broken(kitchen, tmp_path, "h(heating(V), t) :- occurs(press(B), t), button(B,V).", "h(heating(V), t) :- occurs(press(B), t) button(B,V).")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:" in err and "syntax error" in err and "Traceback" not in err


def test_standalone_run_prints_the_plan(kitchen):
    out = subprocess.run([sys.executable, "-m", "kejia_bt.iclingo", str(kitchen[0]), str(kitchen[1])],
                         capture_output=True, text=True, timeout=60).stdout
    assert "occurs(wait(oven),9)" in out and "SATISFIABLE" in out
