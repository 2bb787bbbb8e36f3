"""What only the second speech pass heard is asked back before the robot acts on it: on a
terminal the run asks "Did you say ...?", off one it refuses (the typed grammar fits any sound to
some command: it heard "never open the oven" as "can you open the oven")."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kejia_bt.cli import main, run_cmd
from kejia_bt.nlu import speech

ROOT = Path(__file__).resolve().parents[2]
TREE = str(ROOT / "trees" / "popcorn.xml")


def _heard(monkeypatch, first_means: bool):
    found = speech.Recognition(first="press the bottle", first_score=-1.0, first_means=first_means,
                               typed="put the cup on the counter", typed_score=-1.0, typed_means=True)
    if first_means:
        found.first = "put the cup on the counter"
    monkeypatch.setattr(speech, "recognition", lambda *a, **k: found)
    monkeypatch.setattr(speech, "SECOND_PASS", True)
    return found


def test_off_a_terminal_what_only_the_second_pass_heard_is_refused(monkeypatch, tmp_path, capsys):
    assert _heard(monkeypatch, first_means=False).unsure
    wav = tmp_path / "said.wav"
    wav.write_bytes(b"")
    monkeypatch.setattr(run_cmd, "_interactive", lambda: False)
    assert main(["run", TREE, "--listen", str(wav), "--rate", "1000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not sure what I heard" in err[0] and "put the cup on the counter" in err[0]


@pytest.mark.parametrize("answer, code", [("yes", 0), ("no", 2)])
def test_on_a_terminal_it_asks_and_logs_the_answer(monkeypatch, tmp_path, capsys, answer, code):
    _heard(monkeypatch, first_means=False)
    wav = tmp_path / "said.wav"
    wav.write_bytes(b"")
    asked = []
    monkeypatch.setattr(run_cmd, "_interactive", lambda: True)
    monkeypatch.setattr(run_cmd, "_ask", lambda q: asked.append(q) or answer)
    log = tmp_path / "run.jsonl"
    assert main(["run", TREE, "--listen", str(wav), "--rate", "1000", "--log", str(log)]) == code
    assert asked[0] == 'Did you say "put the cup on the counter"? (yes/no)'
    if code == 0:
        events = [json.loads(line) for line in log.read_text().splitlines()]
        assert ("Did you say \"put the cup on the counter\"? (yes/no)", "yes") in [
            (e["question"], e["answer"]) for e in events if e["event"] == "Dialogue"]
    else:
        assert "not understood" in capsys.readouterr().err


def test_what_the_first_pass_understood_is_not_asked(monkeypatch, tmp_path):
    assert not _heard(monkeypatch, first_means=True).unsure
    wav = tmp_path / "said.wav"
    wav.write_bytes(b"")
    monkeypatch.setattr(run_cmd, "_interactive", lambda: True)
    monkeypatch.setattr(run_cmd, "_ask", lambda q: pytest.fail(f"asked {q!r}"))
    assert main(["run", TREE, "--listen", str(wav), "--rate", "1000"]) == 0
