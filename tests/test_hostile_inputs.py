"""Hostile inputs (issue 18): every bad input to the ``kejia`` CLI, in every format and flag, is
one located line on stderr and exit 2 -- no traceback, no hang, nothing left behind, no file read
that was not asked for.

The CLI runs in-process (``kejia_bt.cli.main(argv)``); one test runs it as a subprocess, where a
hang must be caught by a timeout. Property-based tests (hypothesis) fuzz each reader directly.
bench/hostile_inputs.py runs a larger list as a new user would (a subprocess each).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kejia_bt.cli import main
from kejia_bt.errors import KejiaError

ROOT = Path(__file__).resolve().parent.parent
KITCHEN = ROOT / "domains" / "kitchen.lp"
POPCORN = ROOT / "domains" / "instances" / "popcorn.lp"
TREE = ROOT / "trees" / "popcorn.xml"
K = KITCHEN.read_text()
P = POPCORN.read_text()
NO_GOAL = P.replace("goal(cooked(corn)).", "")

LOCATED = re.compile(r"^(kejia \w+: error: )?(.*\S:\d+|argument --[a-z-]+|--[a-z-]+ |/\S+: (no such|is a folder|is not a regular))")
FAST = ["--ground-timeout", "0.5"]  # grounding that does not end is refused after half a second


@pytest.fixture
def clean(tmp_path, monkeypatch):
    """A working folder and a TMPDIR that must both be as they were after the command."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.chdir(work)
    yield work
    assert sorted(p.name for p in tmp.iterdir()) == [], "temporary files left behind"


def refused(capsys, argv: list[str], *, code: int = 2, secret: str | None = None) -> str:
    """Run the CLI; assert exit ``code`` and exactly one located, printable line on stderr."""
    try:
        got = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own refusals
        got = exc.code
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if line.strip()]
    if argv and argv[0] == "check" and lines and re.fullmatch(r"1 problem\(s\) in .*", lines[-1]):
        lines = lines[:-1]  # kejia check's report ends with its count
    assert got == code, f"exit {got}, due {code}: {err[-500:]}"
    assert "Traceback" not in err + out and "PANIC" not in err + out
    assert len(lines) == 1, f"{len(lines)} lines: {err[-800:]}"
    assert LOCATED.search(lines[0]), f"not located: {lines[0]}"
    assert len(lines[0]) <= 700 and not re.search(r"[\x00-\x08\x0b-\x1f\x7f]", lines[0])
    if secret:
        assert secret not in out + err, "printed what was not asked for"
    return lines[0]


def write(folder: Path, name: str, content: str | bytes) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


# --- domain and instance files ----------------------------------------------------------------

DOMAINS = {
    "latin-1": K.encode() + "% café\n".encode("latin-1"),
    "0xff first": b"\xff" + K.encode(),
    "BOM + syntax error": "\ufeff" + K + "\np :- :- q.\n",
    "NUL": K + "\np(\x00).\n",
    "non-ASCII name": K + "\np :- é.\n",
    "non-ASCII at an error": K + "\nq(ü\n",
    "escape sequence": K + "\np \x1b[2J.\n",
    "parens 20000": K + "\nq(" + "f(" * 20000 + "a" + ")" * 20001 + ".\n",
    "plus chain 20000": K + "\nq(" + "+".join(["1"] * 20000) + ").\n",
    "#script": K + "\n#script (python)\nimport os\nos.system('touch PWNED')\n#end.\n",
    "include /etc/passwd": K + '\n#include "/etc/passwd".\n',
    "include ../": K + '\n#include "../outside.lp".\n',
    "include with a comment": K + '\n#include %* x *% "/etc/passwd".\n',
    "include missing": K + '\n#include "missing.lp".\n',
    "include a folder": K + '\n#include "sub".\n',
    "include <other>": K + "\n#include <passwd>.\n",
    "include a link out": K + '\n#include "sub/link.lp".\n',
    "empty": "",
    "60 KB junk": K + "\np(" + "x" * 60000 + " y.\n",
    "an integer clingo would wrap": K + "\np(99999999999999999999).\n",
    # clingo's lexer reads these byte by byte, and its message about a byte of 'é' crashed it (PANIC)
    "an unclosed string with é": K + '\np("é\n',
    "a bad escape before é": K + '\np("\\9é").\n',
    "an unclosed block comment with é": K + "\n%* é\n",
}


@pytest.mark.parametrize("command", ["plan", "check"])
@pytest.mark.parametrize("name", sorted(DOMAINS))
def test_a_bad_domain_is_one_located_line(name, command, clean, capsys):
    write(clean, "sub/x.lp", "x.\n")
    write(clean.parent, "outside.lp", "outside.\n")
    (clean / "sub" / "link.lp").symlink_to("/etc/passwd")
    domain = write(clean, "domain.lp", DOMAINS[name])
    refused(capsys, [command, domain, POPCORN], secret="root:")
    assert not (clean / "PWNED").exists()


@pytest.mark.parametrize("command", ["plan", "check"])
def test_a_folder_or_fifo_is_not_a_file(command, clean, capsys):
    os.mkfifo(clean / "fifo.lp")
    assert "is a folder" in refused(capsys, [command, clean, POPCORN])
    assert "not a regular file" in refused(capsys, [command, clean / "fifo.lp", POPCORN])
    assert "no such file" in refused(capsys, [command, clean / "nope.lp", POPCORN])


def test_good_inputs_still_work(clean, capsys):
    """A BOM, an include of a file beside the domain, an include inside a comment."""
    write(clean, "sub/more.lp", "% more\nextra_fact.\n")
    domain = write(clean, "domain.lp", "\ufeff" + K + '\n#include "sub/more.lp".\n% #include "/etc/passwd".\n')
    assert main(["plan", str(domain), str(POPCORN)]) == 0
    assert "plan: 9 steps" in capsys.readouterr().out
    alone = write(clean, "alone/kitchen.lp", K)  # (no lexicon beside it to name an instance)
    assert main(["check", str(alone)]) == 0  # static checks only: the fluents need an instance
    assert "static checks" in capsys.readouterr().out


def test_an_included_file_keeps_its_part_and_the_includer_its_own(clean):
    from kejia_bt.planning.program import parse_file

    write(clean, "b.lp", "b.\n#program check(t).\nd(t).\n")
    a = write(clean, "a.lp", '#program step(t).\na(t).\n#include "b.lp".\nc(t).\n')
    parts, part = {}, "base"
    for stm in parse_file(a):
        if stm.ast_type.name == "Program":
            part = stm.name
        elif stm.ast_type.name == "Rule":
            parts[str(stm)] = (part, Path(stm.location.begin.filename).name)
    assert parts == {"a(t).": ("step", "a.lp"), "b.": ("base", "b.lp"), "d(t).": ("check", "b.lp"),
                     "c(t).": ("step", "a.lp")}


INSTANCES = {
    "on the table and held": (P + "\nh(inagent(cup),0).\n", "inagent(cup)"),
    "the door open and closed": (P + "\nh(door_open(oven),0).\n", "door_open(oven)"),
    "the robot in two places": (P + "\nh(robot_at(counter),0).\n", "robot_at"),
    "the robot nowhere": (P.replace("h(robot_at(table),0).", ""), "inconsistent"),
    "a state typo": (P + "\nh(door_opn(oven),0).\n", "door_opn(oven)"),
    "a goal typo": (NO_GOAL + "\ngoal(cooked(popcorn)).\n", "cooked(popcorn)"),
    "no goal": (NO_GOAL, "no goal"),
    "a non-ground goal": (NO_GOAL + "\ngoal(cooked(X)).\n", "ground"),
    "h/2 at time 1": (P + "\nh(on(cup,counter),1).\n", "time 0"),
}


@pytest.mark.parametrize("command", ["plan", "check"])
@pytest.mark.parametrize("name", sorted(INSTANCES))
def test_a_bad_instance_is_located_in_the_instance(name, command, clean, capsys):
    text, words = INSTANCES[name]
    instance = write(clean, "inst.lp", text)
    line = refused(capsys, [command, KITCHEN, instance])
    assert f"{instance}:" in line and words in line


def test_a_goal_that_holds_is_an_empty_plan_and_an_unreachable_one_fails(clean, capsys):
    assert main(["plan", str(KITCHEN), str(write(clean, "a.lp", P + "h(cooked(corn),0).\n"))]) == 0
    unreachable = write(clean, "b.lp", NO_GOAL + "goal(in(cup,oven)). goal(on(cup,table)).\n")
    assert main(["plan", str(KITCHEN), str(unreachable), "--horizon", "5"]) == 1
    capsys.readouterr()


# --- grounding that does not end ------------------------------------------------------------------

GROWING = {
    "n(X+1) :- n(X).": (K + "\nn(0).\nn(X+1) :- n(X).\n", "n(X+1)"),
    "object(f(X)) :- object(X).": (K + "\nobject(f(X)) :- object(X).\n", "object(f(X))"),
    "in the step part": (K + "\n#program step(t).\ns(0,t).\ns(X+1,t) :- s(X,t).\n", "s((X+1),t)"),
    "a huge range": (K + "\nbig(1..1000000000).\n", "1,000,000,000 values"),
}


@pytest.mark.parametrize("name", sorted(GROWING))
def test_grounding_that_does_not_end_names_the_rule(name, clean, capsys):
    text, rule = GROWING[name]
    domain = write(clean, "domain.lp", text)
    line = refused(capsys, ["plan", domain, POPCORN, *FAST])
    assert "grounding does not end within 0.5 s" in line or "grounding needs more than" in line
    assert rule.replace("(X+1)", "((X+1))") in line or rule in line
    assert re.search(rf"{re.escape(str(domain))}:\d+:\d+: ", line)


def test_a_constraint_whose_grounding_does_not_end_is_refused(clean, capsys):
    rule = ":- h(A,t), h(B,t), h(C,t), h(D,t), h(E,t), h(F,t), h(G,t), h(H,t)."
    line = refused(capsys, ["plan", KITCHEN, POPCORN, "--constraint", rule, *FAST])
    assert "grounding does not end" in line and "constraint ':- h(A,t)" in line


def test_a_hang_is_caught_in_a_real_process(tmp_path):
    domain = write(tmp_path, "domain.lp", K + "\nobject(f(X)) :- object(X).\n")
    proc = subprocess.run([sys.executable, "-c", "import sys; from kejia_bt.cli import main; sys.exit(main())",
                           "plan", str(domain), str(POPCORN),
                           "--ground-timeout", "1"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "object(f(X))" in proc.stderr


# --- constraints, goals and flags ----------------------------------------------------------------

CONSTRAINTS = ["a :- b.", "a.", "{ a }.", "a ; b :- occurs(open(oven),t).", '#include "/etc/passwd".',
               '#include <incmode>.', "#script (python) import os #end.", "#const x = 1.", "#show a/1.",
               "#program base.", "#external a.", "", ".", ":- occurs(open(oven),t", ":- .",
               ":- occurs(open(oven),t). b :- c.", ":- " + "f(" * 20000 + "a" + ")" * 20000 + ".",
               ":- \x1b[2J occurs(a,t).", ":- occurs(öffnen,t).", ':- p("é', ':- p("+\ufeff\\9").']


@pytest.mark.parametrize("rule", CONSTRAINTS, ids=[c[:30] for c in CONSTRAINTS])
def test_a_constraint_that_is_not_one_is_refused_on_the_command_line_and_in_a_tree(rule, clean, capsys):
    line = refused(capsys, ["plan", KITCHEN, POPCORN, "--constraint", rule], secret="root:")
    assert "argument --constraint" in line
    if rule.strip() and "\x1b" not in rule:
        attr = rule.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
        tree = write(clean, "t.xml", f'<root><BehaviorTree ID="M"><Plan domain="{KITCHEN}" instance="{POPCORN}" '
                                     f'constraints="{attr}"/></BehaviorTree></root>')
        assert f"{tree}:1: " in refused(capsys, ["run", tree], secret="root:")


FLAGS = [
    (["plan", KITCHEN, POPCORN, "--horizon"], ["0", "-1", "1000000000", "abc", "1.5", "", "nan", "201"]),
    (["plan", KITCHEN, POPCORN, "--timeout"], ["nan", "inf", "-1", "0", "abc", "1e400", "-inf"]),
    (["plan", KITCHEN, POPCORN, "--ground-timeout"], ["0", "-1", "nan", "1e9"]),
    (["plan", KITCHEN, POPCORN, "--goal"], ["cooked(X)", "", "cooked(corn", "f(" * 20000, "x" * 60000,
                                            '#include "/etc/passwd"', "cooked(corn;x)", "\x1b[31mred", "é"]),
    (["run", TREE, "--max-replans"], ["-1", "abc", "1000000000000"]),
    (["run", TREE, "--time-limit"], ["-1", "nan", "0", "inf"]),
    (["run", TREE, "--ticks-per-action"], ["0", "-3", "1000000000", "x"]),
    (["run", TREE, "--rate"], ["-1", "nan", "0", "inf", "1e-9", "x"]),
    (["run", TREE, "--log"], ["{d}/no/such/run.jsonl", "{d}", ""]),
    (["run", TREE, "--render"], ["{d}/no/x.svg", "{d}", "{d}/x.bmp"]),
    (["run", TREE, "--record"], ["{d}/x.avi"]),
    (["render", TREE, "--out"], ["{d}/no/x.svg", "{d}", "{d}/x.bmp", ""]),
]


@pytest.mark.parametrize("argv,values", FLAGS, ids=[str(f[0][-1]) for f in FLAGS])
def test_a_bad_flag_value_is_refused_before_anything_runs(argv, values, clean, capsys):
    for value in values:
        line = refused(capsys, [*argv, value.replace("{d}", str(clean))])
        assert f"argument {argv[-1]}" in line or argv[-1] in line


def test_a_goal_the_domain_lacks_names_the_flag(capsys):
    assert "--goal cooked(popcorn) is not a fluent" in refused(capsys, ["plan", KITCHEN, POPCORN, "--goal", "cooked(popcorn)"])


def test_an_argument_that_is_not_utf8_is_refused(capsys):
    refused_line = main(["plan", str(KITCHEN), str(POPCORN), "--goal", "cooked(\udcff)"])
    err = capsys.readouterr().err
    assert refused_line == 2 and err.count("\n") == 1 and "not UTF-8" in err


# --- runs: nothing half-written -------------------------------------------------------------------


def test_a_run_that_meets_bad_input_leaves_no_log(clean, capsys):
    tree = write(clean, "t.xml", f'<root><BehaviorTree ID="M"><Plan domain="{KITCHEN}" instance="{POPCORN}" '
                                 'goal="cooked(popcorn)"/></BehaviorTree></root>')
    line = refused(capsys, ["run", tree, "--log", clean / "run.jsonl", "--render", clean / "x.svg"])
    assert f"{tree}:1: /M/Plan: " in line and "cooked(popcorn)" in line
    assert not (clean / "run.jsonl").exists() and not (clean / "x.svg").exists()
    bad = write(clean, "bad.toml", "[[disturbance]]\nat_tick = -1\nadd = [3]\n")
    refused(capsys, ["run", TREE, "--log", clean / "run.jsonl", "--scenario", bad])
    assert sorted(p.name for p in clean.iterdir()) == ["bad.toml", "t.xml"]


def test_a_good_run_keeps_its_whole_log(clean, capsys):
    assert main(["run", str(TREE), "--log", str(clean / "run.jsonl")]) == 0
    capsys.readouterr()
    lines = (clean / "run.jsonl").read_text().splitlines()
    assert lines and '"Done"' in lines[-1]


def test_an_internal_error_is_one_line_and_exit_1(monkeypatch, capsys):
    from kejia_bt.cli import plan_cmd

    def broken(args):
        raise ValueError("something\nwent wrong")

    monkeypatch.setattr(plan_cmd, "run", broken)
    assert main(["plan", str(KITCHEN), str(POPCORN)]) == 1
    err = capsys.readouterr().err
    assert err == "kejia plan: internal error: ValueError: something went wrong\n"


# --- tree files ---------------------------------------------------------------------------------


def _tree(body: str) -> str:
    return f'<root main_tree_to_execute="M"><BehaviorTree ID="M">{body}</BehaviorTree></root>'


PLAN = f'<Plan domain="{KITCHEN}" instance="{POPCORN}" goal="cooked(corn)"/>'


def _fan(depth: int, fan: int) -> str:
    trees = [f'<BehaviorTree ID="T{i}"><Sequence>{f"<SubTree ID={chr(34)}T{i + 1}{chr(34)}/>" * fan}</Sequence></BehaviorTree>'
             for i in range(depth)]
    return f'<root main_tree_to_execute="T0">{"".join(trees)}<BehaviorTree ID="T{depth}"><AlwaysSuccess/></BehaviorTree></root>'


TREES = {
    "not XML": "hello", "empty": "", "binary": bytes(range(256)),
    "latin-1 undeclared": _tree('<Skill action="open(oven)" name="caf\xe9"/>').encode("latin-1"),
    "billion laughs": '<?xml version="1.0"?><!DOCTYPE root [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
                      '<root><BehaviorTree ID="M"><Skill action="&b;"/></BehaviorTree></root>',
    "external entity": '<?xml version="1.0"?><!DOCTYPE root [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
                       '<root><BehaviorTree ID="M"><Sequence>&x;<AlwaysSuccess/></Sequence></BehaviorTree></root>',
    "nested 10000": _tree("<Sequence>" * 10000 + PLAN + "</Sequence>" * 10000),
    "subtrees 10x6": _fan(10, 6), "100k siblings": _tree("<Sequence>" + "<AlwaysSuccess/>" * 100000 + "</Sequence>"),
    "horizon 0": _tree(PLAN.replace("/>", ' horizon="0"/>')),
    "horizon 1e9": _tree(PLAN.replace("/>", ' horizon="1000000000"/>')),
    "retry 0": _tree(f'<Retry num_attempts="0">{PLAN}</Retry>'),
    "retry 1e9": _tree(f'<Retry num_attempts="1000000000">{PLAN}</Retry>'),
    "timeout -5": _tree(f'<Timeout msec="-5">{PLAN}</Timeout>'),
    "domain a folder": _tree(PLAN.replace(str(KITCHEN), str(ROOT / "domains"))),
    "goal non-ground": _tree(PLAN.replace("cooked(corn)", "cooked(X)")),
    "goal unknown": _tree(PLAN.replace("cooked(corn)", "cooked(popcorn)")),
    "no goal anywhere": _tree(f'<Plan domain="{KITCHEN}" instance="nogoal.lp"/>'),
    "huge name": _tree('<Foo name="' + "n" * 100000 + '"/>'),
    "control characters in a name": _tree('<Foo name="a&#10;b&#27;[2J"/>'),
    "skill syntax": _tree('<Sequence>' + PLAN + '<Skill action="open(oven"/></Sequence>'),
    "skill unknown": _tree('<Sequence>' + PLAN + '<Skill action="fly(away)"/></Sequence>'),
}


@pytest.mark.parametrize("name", sorted(TREES))
def test_a_bad_tree_is_one_located_line(name, clean, capsys):
    write(clean, "nogoal.lp", NO_GOAL)
    tree = write(clean, "t.xml", TREES[name])
    line = refused(capsys, ["run", tree], secret="root:")
    assert line.startswith(f"kejia run: error: {tree}:")
    if name not in ("goal unknown", "no goal anywhere", "skill unknown"):  # (these are known only at run time)
        refused(capsys, ["render", tree, "--out", clean / "x.dot", "--no-expand"])
    assert not (clean / "x.dot").exists()


# --- scenario files -----------------------------------------------------------------------------

D = '[[disturbance]]\nduring = "put_in(cup,oven)"\nadd = ["door_close(oven)"]\nremove = ["door_open(oven)"]\n'
SCENARIOS = {
    "after_ticks string": D + 'after_ticks = "x"\n', "times string": D + 'times = "many"\n',
    "initial = 3": "initial = 3\n", "disturbance = 3": "disturbance = 3\n", "disturbance = [3]": "disturbance = [3]\n",
    "non-ground add": '[[disturbance]]\nat_tick = 3\nadd = ["on(X,table)"]\n',
    "add string": '[[disturbance]]\nat_tick = 3\nadd = "on(cup,table)"\n',
    "at_tick -1": '[[disturbance]]\nat_tick = -1\nadd = ["door_open(oven)"]\n',
    "at_tick true": '[[disturbance]]\nat_tick = true\nadd = ["door_open(oven)"]\n',
    "times 0": D + "times = 0\n", "after_ticks -1": D + "after_ticks = -1\n",
    "ticks default -1": "[ticks]\ndefault = -1\n", "ticks 1e9": "[ticks]\ndefault = 1000000000\n",
    "ticks of no action": "[ticks]\nfly = 3\n", "say = 3": D + "say = 3\n", "during = 3": D.replace('"put_in(cup,oven)"', "3"),
    "failure times -1": '[[failure]]\naction = "open(oven)"\ntimes = -1\n', "failure = 'x'": 'failure = "x"\n',
    "latin-1": 'description = "caf\xe9"\n'.encode("latin-1"), "NUL": D + "\x00",
    "arrays nested 100000": "x = " + "[" * 100000 + "]" * 100000 + "\n", "syntax": "[[disturbance\n",
    "initial unknown fluent": '[initial]\nadd = ["foo(x)"]\n',
    "initial inconsistent": '[initial]\nadd = ["inagent(cup)"]\n',
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_a_bad_scenario_is_one_located_line(name, clean, capsys):
    scenario = write(clean, "s.toml", SCENARIOS[name])
    line = refused(capsys, ["run", TREE, "--scenario", scenario])
    assert re.search(rf"{re.escape(str(scenario))}:\d+", line)


def test_a_scenario_error_names_its_line(clean, capsys):
    scenario = write(clean, "s.toml", D + D + "times = -2\n")
    assert f"{scenario}:9: [[disturbance]] 2: 'times': must be at least 1, not -2" in refused(
        capsys, ["run", TREE, "--scenario", scenario])


# --- properties ---------------------------------------------------------------------------------

ASP_CHARS = st.sampled_from(list("abcXYZ_019 ()[]{},.;:-+*/\\|&^~?!=<>#%\"'\n\t") + ["é", "\x00", "\x01", "\x1b", "\ufeff"])
# derandomized: the same examples every run (make test stays stable; bench/hostile_inputs.py and
# a run with --hypothesis-seed explore further), and no .hypothesis folder left behind
FUZZ = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(st.text(ASP_CHARS, max_size=60))
def test_any_constraint_text_is_refused_in_one_line_or_is_integrity_constraints(text):
    from kejia_bt.planning.program import constraint_rules

    try:
        rules = constraint_rules(text, "--constraint")
    except KejiaError as exc:
        assert "\n" not in str(exc).strip()
    else:
        assert rules and all(str(r).startswith("#false :- ") for r in rules)


@FUZZ
@given(st.text(ASP_CHARS, max_size=40) | st.binary(max_size=40).map(lambda b: b.decode("latin-1")))
def test_any_term_is_normalised_or_a_value_error(text):
    from kejia_bt.planning.state import normalise

    try:
        normalise(text)
    except ValueError:
        pass


@FUZZ
@given(st.integers(0, len(K)), st.text(ASP_CHARS, min_size=1, max_size=12), st.integers(0, 30))
def test_any_edit_of_a_domain_is_read_or_refused_in_one_located_line(tmp_path_factory, at, insert, cut):
    """Insert text into the kitchen domain (and cut some): it parses, or the refusal is one
    located line; never another exception."""
    from kejia_bt.planning.program import parse_file

    folder = tmp_path_factory.mktemp("d")
    path = write(folder, "domain.lp", K[:at] + insert + K[at + cut:])
    try:
        parse_file(path)
    except KejiaError as exc:
        message = str(exc)
        assert "\n" not in message.strip() and message.startswith(f"{path}:")


VALUES = st.one_of(st.integers(-10**20, 10**20), st.booleans(), st.floats(allow_nan=True), st.text(max_size=8),
                   st.lists(st.integers(-3, 3), max_size=2), st.just(["on(X,table)"]), st.just(["door_open(oven)"]),
                   st.just({"a": 1}))
KEYS = st.sampled_from(["say", "add", "remove", "at_tick", "during", "after_ticks", "times", "act", "params",
                        "stage", "action", "reason", "bogus"])


def _toml(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return {float("inf"): "inf", float("-inf"): "-inf"}.get(value, "nan" if value != value else repr(value))
    if isinstance(value, str):
        return json.dumps(value)  # (JSON's escapes are TOML's)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    return str(value)


@FUZZ
@given(st.sampled_from(["disturbance", "failure"]), st.dictionaries(KEYS, VALUES, max_size=5))
def test_any_scenario_table_is_read_or_refused_at_its_line(tmp_path_factory, table, item):
    from kejia_bt.worlds.scenario import ScenarioError, load_scenario

    folder = tmp_path_factory.mktemp("s")
    path = write(folder, "s.toml", f"[[{table}]]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in item.items()))
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert re.match(rf"{re.escape(str(path))}:\d+(:\d+)?: ", str(exc)) and "\n" not in str(exc)


NODES = st.sampled_from(["Sequence", "Fallback", "Retry", "Timeout", "Inverter", "Skill", "SubTree", "Plan",
                         "AlwaysSuccess", "Bogus"])
ATTRS = st.dictionaries(st.sampled_from(["name", "num_attempts", "msec", "action", "ID", "horizon", "goal",
                                         "domain", "memory", "x"]),
                        st.sampled_from(["0", "-1", "3", "1e9", "abc", "M", "open(oven)", "cooked(X)", str(KITCHEN),
                                         "", "nan"]), max_size=3)


def _element(depth: int):
    leaf = st.builds(lambda tag, attrs: (tag, attrs, []), NODES, ATTRS)
    if depth == 0:
        return leaf
    return leaf | st.builds(lambda tag, attrs, kids: (tag, attrs, kids), NODES, ATTRS,
                            st.lists(_element(depth - 1), max_size=3))


def _xml(node) -> str:
    tag, attrs, kids = node
    text = " ".join(f'{k}="{v}"' for k, v in attrs.items())
    return f"<{tag} {text}>{''.join(_xml(k) for k in kids)}</{tag}>"


@FUZZ
@given(_element(3))
def test_any_tree_is_built_or_refused_at_its_line(tmp_path_factory, node):
    from kejia_bt.trees import TreeFileError, load_tree

    folder = tmp_path_factory.mktemp("t")
    path = write(folder, "t.xml", f'<root main_tree_to_execute="M"><BehaviorTree ID="M">{_xml(node)}</BehaviorTree></root>')
    try:
        load_tree(path)
    except TreeFileError as exc:
        assert str(exc).startswith(f"{path}:") and "\n" not in str(exc)


@FUZZ
@given(st.sampled_from(["--horizon", "--timeout", "--ground-timeout"]),
       st.one_of(st.text(max_size=8), st.floats().map(repr), st.integers(-10**12, 10**12).map(str)))
def test_any_flag_value_is_accepted_in_range_or_refused_in_one_line(capsys, flag, value):
    from kejia_bt.cli import build_parser

    try:
        args = build_parser(["plan"]).parse_args(["plan", "d.lp", "i.lp", flag, value])
    except SystemExit as exc:
        err = capsys.readouterr().err
        assert exc.code == 2 and err.count("\n") == 1 and f"argument {flag}" in err
    else:
        got = getattr(args, flag[2:].replace("-", "_"))
        assert got == got and 0 < got <= (200 if flag == "--horizon" else 1e7)
