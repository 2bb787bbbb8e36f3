"""Speech recognition measured: commands synthesised by espeak-ng in several voices and speeds,
recognised offline by pocketsphinx through the command grammar, then parsed; a command counts as
understood when the words heard mean exactly what the typed command means (same ASP).

    .venv/bin/python bench/speech.py [--jobs 2] [--out bench/results/speech.json]

Needs espeak-ng (scripts/system.d/20-speech.sh). Prints a table by voice and speed, and each
utterance whose meaning was lost with what was heard.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import wave
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kejia_bt.nlu import NLUError, parse_command  # noqa: E402
from kejia_bt.nlu.speech import SpeechError, recognition, resample  # noqa: E402

DOMAINS = {"kitchen": ROOT / "domains" / "kitchen.lp", "household": ROOT / "domains" / "household.lp"}
VOICES = ["en-us", "en-gb", "en-us+f3"]
SPEEDS = [140, 175]

#: 44 commands in the spoken part of the grammar (typed-only forms are not recognised)
COMMANDS = [
    ("kitchen", "heat the popcorn"),
    ("kitchen", "heat the popcorn but don't put the cup on the counter"),
    ("kitchen", "open the oven and then put the cup in it"),
    ("kitchen", "never open the oven"),
    ("kitchen", "keep the oven door closed"),
    ("kitchen", "the cup is on the table"),
    ("kitchen", "grab the box and the pen"),
    ("kitchen", "close the oven"),
    ("kitchen", "press the button"),
    ("kitchen", "please press the heat button"),
    ("kitchen", "put the pen on the counter"),
    ("kitchen", "pick up the bottle"),
    ("kitchen", "go to the counter"),
    ("kitchen", "take the cup out of the oven"),
    ("kitchen", "could you make popcorn for me"),
    ("kitchen", "the oven door is open"),
    ("kitchen", "don't touch the bottle"),
    ("kitchen", "put the box on the table"),
    ("kitchen", "warm up the popcorn"),
    ("kitchen", "the popcorn should be cooked"),
    ("kitchen", "go to the table and pick up the pen"),
    ("kitchen", "put the cup in the microwave and close the door"),
    ("household", "grasp the coffee from the dining table for me"),
    ("household", "don't enter the bedroom"),
    ("household", "bring me the coffee"),
    ("household", "the milk is in the fridge"),
    ("household", "put the book on the shelf"),
    ("household", "never open the fridge"),
    ("household", "bring me the milk and the coffee"),
    ("household", "open the fridge"),
    ("household", "go to the kitchen"),
    ("household", "stay out of the bedroom"),
    ("household", "close the fridge"),
    ("household", "bring the book to the sofa"),
    ("household", "the coffee is on the dining table"),
    ("household", "i would like a coffee"),
    ("household", "keep the fridge closed"),
    ("household", "go to the hallway"),
    ("household", "take the milk out of the fridge"),
    ("household", "please bring me the book"),
    ("household", "put the coffee on the counter"),
    ("household", "go to the bedroom and pick up the book"),
    ("household", "don't open the fridge"),
    ("household", "fetch the milk for me"),
]

#: Held out (issue 17): 27 commands written after the decoder was first tuned on COMMANDS and
#: before any further tuning, never used to set a parameter; reported apart (--set heldout).
HELDOUT = [
    ("kitchen", "open the oven"),
    ("kitchen", "put the bottle on the table"),
    ("kitchen", "pick up the cup"),
    ("kitchen", "grab the bottle"),
    ("kitchen", "take the pen"),
    ("kitchen", "don't open the oven"),
    ("kitchen", "the cup is in the oven"),
    ("kitchen", "the box is on the counter"),
    ("kitchen", "close the oven door"),
    ("kitchen", "put the pen on the table"),
    ("kitchen", "please make popcorn"),
    ("kitchen", "never touch the box"),
    ("kitchen", "pick up the box and put it on the counter"),
    ("kitchen", "heat the popcorn and then put the cup on the table"),
    ("kitchen", "the oven is closed"),
    ("household", "bring me the book"),
    ("household", "go to the sofa"),
    ("household", "open the fridge and take the milk out of it"),
    ("household", "the book is on the shelf"),
    ("household", "don't go to the bedroom"),
    ("household", "pick up the coffee"),
    ("household", "put the book on the dining table"),
    ("household", "the fridge is open"),
    ("household", "never enter the kitchen"),
    ("household", "grab the milk"),
    ("household", "please close the fridge"),
    ("household", "go to the shelf and pick up the book"),
]


def synthesise(text: str, path: Path, voice: str, speed: int) -> None:
    raw = path.with_suffix(".raw.wav")
    subprocess.run(["espeak-ng", "-v", voice, "-s", str(speed), "-w", str(raw), text], check=True, capture_output=True)
    with wave.open(str(raw), "rb") as w:
        rate = w.getframerate()
        samples = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(np.float64)
    out = np.clip(np.round(resample(samples, rate, 16000)), -32768, 32767).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(16000)
        w.writeframes(out.tobytes())


def one(job: tuple[str, str, str, int]) -> dict:
    world, text, voice, speed = job
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "c.wav"
        synthesise(text, wav, voice, speed)
        start = time.perf_counter()
        try:
            r = recognition(wav, DOMAINS[world])
            heard = r.text or "<I heard no command>"
            passes = {"first": r.first, "first_score": round(r.first_score, 1), "typed": r.typed,
                      "typed_score": None if r.typed_score is None else round(r.typed_score, 1),
                      "checks": r.checks, "first_doubted": r.first_doubted,
                      "votes": r.votes, "votes_agree": r.votes_agree, "second_pass": bool(r.text) and r.text != r.first}
        except SpeechError as exc:
            heard, passes = f"<{exc}>", {}
        seconds = time.perf_counter() - start
    want = [i.asp for i in parse_command(text, DOMAINS[world]).items]
    try:
        got = [i.asp for i in parse_command(heard, DOMAINS[world]).items]
    except NLUError:
        got = None
    return {"world": world, "text": text, "set": "heldout" if (world, text) in HELDOUT else "tune",
            "voice": voice, "speed": speed, "heard": heard,
            "ok": got == want, "parsed": got is not None, "seconds": round(seconds, 2), **passes}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=max(1, min(4, (os.cpu_count() or 2))))
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "speech.json"))
    ap.add_argument("--limit", type=int, default=0, help="only the first N commands")
    ap.add_argument("--set", choices=["tune", "heldout", "all"], default="tune",
                    help="tune: the 44 commands the decoder was tuned on; heldout: the 27 held out")
    ap.add_argument("--voices", nargs="*", default=VOICES)
    ap.add_argument("--speeds", nargs="*", type=int, default=SPEEDS)
    args = ap.parse_args()
    if shutil.which("espeak-ng") is None:
        print("espeak-ng is not installed", file=sys.stderr)
        return 2
    commands = {"tune": COMMANDS, "heldout": HELDOUT, "all": COMMANDS + HELDOUT}[args.set]
    commands = commands[: args.limit] if args.limit else commands
    jobs = [(w, t, v, s) for v in args.voices for s in args.speeds for w, t in commands]
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(one, jobs))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=1))
    print(f"{'voice':10} {'wpm':>4} {'meaning right':>14}")
    for v in args.voices:
        for s in args.speeds:
            rs = [r for r in results if r["voice"] == v and r["speed"] == s]
            print(f"{v:10} {s:4d} {sum(r['ok'] for r in rs):6d} / {len(rs):<3d} ({100 * sum(r['ok'] for r in rs) / len(rs):.0f} %)")
    ok = sum(r["ok"] for r in results)
    print(f"{'all':10} {'':4} {ok:6d} / {len(results):<3d} ({100 * ok / len(results):.1f} %); "
          f"median {np.median([r['seconds'] for r in results]):.1f} s per utterance")
    for name in ("tune", "heldout"):
        rs = [r for r in results if r["set"] == name]
        if rs:
            print(f"{name:10} {'':4} {sum(r['ok'] for r in rs):6d} / {len(rs):<3d} ({100 * sum(r['ok'] for r in rs) / len(rs):.1f} %); "
                  f"understood wrongly {sum(r['parsed'] and not r['ok'] for r in rs)} "
                  f"(of them asked back {sum(r['parsed'] and not r['ok'] and r.get('second_pass', False) for r in rs)})")
    wrong = sum(r["parsed"] and not r["ok"] for r in results)
    second = sum(r.get("second_pass", False) for r in results)
    print(f"understood wrongly {wrong}; refused {sum(not r['parsed'] for r in results)}; "
          f"heard in the second (typed) pass {second}, of them right {sum(r['ok'] for r in results if r.get('second_pass'))}; "
          f"second pass not taken for its votes {sum(not r.get('votes_agree', True) for r in results)}; "
          f"first pass doubted by its checks {sum(r.get('first_doubted', False) for r in results)}, of them right "
          f"{sum(r['ok'] for r in results if r.get('first_doubted'))}, refused {sum(not r['parsed'] for r in results if r.get('first_doubted'))}")
    for r in results:
        if not r["ok"]:
            print(f"  {r['voice']:9} {r['speed']} {r['text']!r} -> heard {r['heard']!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
