"""Trials in kejia eval (issue 16's experiments are suites of them): a run that names a trial
kind has methods x conditions x seeds as its episodes, each checked against the kind when the
suite is read; a worker runs one through the kind and scores it by its success; a trial that
raises is a crash record; a bad method, condition or parameter is one located line, exit 2; and
``kejia trial`` runs one alone. No simulator: a toy kind stands in for the simulated ones."""

from __future__ import annotations

import re

import pytest

from kejia_bt.cli import main
from kejia_bt.eval import trials
from kejia_bt.eval.episode import run_episode
from kejia_bt.eval.report import replay_command
from kejia_bt.eval.suite import load_suite
from kejia_bt.eval.trials import TrialKind, TrialKindError


def _toy(seed: int, method: str, condition: str, reach: float = 1.0) -> dict:
    """Succeeds when the method's reach covers the condition's distance; a seed of 13 crashes."""
    if seed == 13:
        raise RuntimeError("the toy arm fell off")
    distance = {"near": 0.5, "far": 2.0}[condition] + 0.01 * seed
    got = reach * {"long": 3.0, "short": 1.0}[method]
    ok = got >= distance
    return {"success": ok, "reason": "" if ok else f"{distance:.2f} m is beyond {got:.2f} m", "distance_m": distance,
            "world_s": 1.5}


TOY = TrialKind("toy", _toy, methods=("long", "short"), conditions=("near", "far"), params={"reach": 1.0},
                description="a toy reach")


@pytest.fixture
def toy_kind(monkeypatch):
    def kind(name: str) -> TrialKind:
        if name != "toy":
            raise TrialKindError(f"no trial kind {name!r} (kinds: toy)")
        return TOY

    monkeypatch.setattr(trials, "trial_kind", kind)
    monkeypatch.setattr(trials, "trial_names", lambda: ["toy"])
    return TOY


def _suite(tmp_path, body: str):
    path = tmp_path / "suite.toml"
    path.write_text(f'description = "toys"\n[[run]]\nname = "t"\ntrial = "toy"\n{body}')
    return path


def test_a_trial_run_is_methods_by_conditions_by_seeds(toy_kind, tmp_path):
    suite = load_suite(_suite(tmp_path, 'conditions = ["far"]\nparams = { reach = 0.7 }\nseeds = 3\n'), tmp_path)
    episodes = suite.episodes(tmp_path / "out", tmp_path)
    assert [e.id for e in episodes] == [f"t/toy/{m}/far/s{s}" for s in range(3) for m in ("long", "short")]
    assert {e.params for e in episodes} == {(("reach", 0.7),)}
    assert episodes[0].group == "t: toy long far"


def test_a_worker_scores_a_trial_by_its_success_and_keeps_its_measurements(toy_kind, tmp_path):
    suite = load_suite(_suite(tmp_path, "seeds = [0, 13]\n"), tmp_path)
    records = {e.id: run_episode(e) for e in suite.episodes(tmp_path / "out", tmp_path)}
    good = records["t/toy/long/far/s0"]
    assert good["outcome"] == "success" and good["correct"] and good["trial"]["distance_m"] == 2.0
    assert good["world_time_s"] == 1.5 and good["method"] == "long" and good["condition"] == "far"
    short = records["t/toy/short/far/s0"]
    assert short["outcome"] == "failed" and not short["correct"] and "beyond 1.00 m" in short["reason"]
    assert records["t/toy/short/near/s0"]["correct"]
    crash = records["t/toy/long/near/s13"]
    assert crash["status"] == "crash" and "the toy arm fell off" in crash["reason"] and not crash["correct"]
    assert replay_command(short) == "kejia trial toy --method short --condition far --seed 0"


@pytest.mark.parametrize("body,message", [
    ('methods = ["medium"]\n', r"suite\.toml:\d+: \[\[run\]\] 1: 'methods': 'medium' is not one of the toy trial's methods \(long, short\)"),
    ('conditions = "near"\nparams = { grip = 1 }\n', r"'params': the toy trial has no parameter 'grip' \(it has: reach\)"),
    ('params = { reach = "far" }\n', r"'params': reach must be a number, not the string 'far'"),
    ('tree = "x.xml"\n', r"'tree': a trial's run names no trees"),
])
def test_a_bad_trial_run_is_one_located_line(toy_kind, tmp_path, capsys, body, message):
    code = main(["eval", str(_suite(tmp_path, body)), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and re.search(message, err[0]), err


def test_an_unknown_trial_kind_names_the_known_ones(tmp_path, capsys):
    path = tmp_path / "suite.toml"
    path.write_text('[[run]]\ntrial = "presss"\n')
    assert main(["eval", str(path), "--out", str(tmp_path / "out")]) == 2
    assert re.search(r"suite\.toml:2: .*'trial': no trial kind 'presss'", capsys.readouterr().err)


def test_methods_and_conditions_belong_to_trial_runs_only(tmp_path, capsys):
    path = tmp_path / "suite.toml"
    path.write_text(f'[[run]]\ntree = "{tmp_path}/t.xml"\nmethods = ["a"]\n')
    assert main(["eval", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "'methods': only a trial's run" in capsys.readouterr().err


def test_kejia_trial_runs_one_alone(toy_kind, capsys):
    assert main(["trial", "toy", "--method", "short", "--condition", "far", "--param", "reach=2.5"]) == 0
    assert "toy short far seed 0: success" in capsys.readouterr().out
    assert main(["trial", "toy", "--condition", "far", "--method", "short"]) == 1
    assert "failed: 2.00 m is beyond 1.00 m" in capsys.readouterr().out
    assert main(["trial", "toy", "--param", "reach=lots"]) == 2
    assert "--param reach=lots: expected a number" in capsys.readouterr().err
