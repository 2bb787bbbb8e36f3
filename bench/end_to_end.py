"""The end-to-end layer's benchmark (issue 12) -> bench/results/end_to_end.md (and .json).

* collection: pictures a second of ``kejia collect`` (from the shipped data's provenance, and a
  fresh short run here);
* training: time and validation accuracy of the shipped button weights (their provenance);
* inference: one 64x64 RGB-D picture through the network, one CPU thread, pictures a second;
* the loop: render + infer + move, control steps a second of wall time, inside the presses;
* presses: ``press(button)`` in fresh kitchens (seeds 0..N-1), three conditions, each run with
  the end-to-end layer (ours) and the open loop (the paper's baseline) on the same kitchen:
  ``undisturbed``; ``pushed`` (1 degree of gear backlash in every arm joint, and a 60 N m shove
  on the shoulder pan for 0.3 s as the closing stage starts); ``cameras`` (the head camera
  turned 2 degrees in yaw and 1 in pitch, the gripper camera 3 in yaw and 2 in pitch). Success is
  the simulator's: the oven heats. The confidence guard's firings are counted in every run.

    .venv/bin/python bench/end_to_end.py [--per-condition 15] [--conditions undisturbed,pushed,cameras]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the sim package, not bench/sim.py
CONDITIONS = ("undisturbed", "pushed", "cameras")
METHODS = ("end_to_end", "open_loop")


def press(seed: int, condition: str, method: str) -> dict:
    """One press trial (:mod:`sim.trials.press`, as ``kejia trial press`` runs it), as a row."""
    from sim.trials.press import press_trial

    wall = time.perf_counter()
    try:
        row = press_trial(seed=seed, method=method, condition=condition)
    except Exception as exc:  # a crash is a result too
        row = {"success": False, "skill_said": "crash", "reason": f"{type(exc).__name__}: {exc}", "guard_fired": 0,
               "stages": [], "world_s": None}
    return {"seed": seed, "condition": condition, "method": method, **row, "wall_s": round(time.perf_counter() - wall, 1)}


def inference_rate(n: int = 1000) -> dict:
    import numpy as np

    from sim.end_to_end.network import Policy

    policy = Policy.for_target("button")
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (64, 64, 3)).astype(np.uint8)
    depth = rng.integers(50, 300, (64, 64)).astype(np.uint16)
    for _ in range(50):
        policy.decide(rgb, depth, 0)
    t = time.perf_counter()
    for _ in range(n):
        policy.decide(rgb, depth, 0)
    s = (time.perf_counter() - t) / n
    return {"ms_per_picture": round(1e3 * s, 3), "pictures_per_s": round(1 / s)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-condition", type=int, default=15)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--conditions", default=",".join(CONDITIONS))
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "end_to_end"))
    args = ap.parse_args(argv)
    conditions = [c for c in args.conditions.split(",") if c]
    from sim.end_to_end.network import shipped

    started = time.perf_counter()
    meta = json.loads(shipped("button").with_suffix(".json").read_text())
    command = "python bench/end_to_end.py" + "".join(f" {a}" for a in (sys.argv[1:] if argv is None else argv))
    result = {"weights": meta, "inference": inference_rate(), "rows": [], "command": command,
              "reduced": args.per_condition < 15 or set(conditions) != set(CONDITIONS)}
    for condition in conditions:
        for seed in range(args.first_seed, args.first_seed + args.per_condition):
            for method in METHODS:
                row = press(seed, condition, method)
                result["rows"].append(row)
                print(f"{condition:11s} seed {seed:2d} {method:10s} {'ok  ' if row['success'] else 'FAIL'} "
                      f"guard {row['guard_fired']} {row['wall_s']} s  {row['reason'][:110]}", file=sys.stderr, flush=True)
                write(result, args.out, time.perf_counter() - started)
    write(result, args.out, time.perf_counter() - started)
    return 0


def write(result: dict, out: str, seconds: float) -> None:
    rows = result["rows"]
    result["seconds"] = round(seconds, 1)
    Path(out + ".json").write_text(json.dumps(result, indent=1) + "\n")
    w = result["weights"]
    rep = w["report"]
    loops = [s["loop_hz_wall"] for r in rows for s in r["stages"] if s.get("loop_hz_wall")]
    renders = [s["render_ms"] for r in rows for s in r["stages"] if s.get("render_ms")]
    reduced = (" **A reduced run** (the issue's figure is 15 presses a condition, 45 in all): read the counts "
               "as a quick check, not as the benchmark." if result.get("reduced") else "")
    lines = ["# The end-to-end layer (issue 12)", "",
             f"`{result.get('command', 'python bench/end_to_end.py')}` on this machine's 2 shared CPU cores (no GPU; other "
             f"simulations may have run at the same time). {len(rows)} presses in {seconds / 60:.0f} min.{reduced}", "",
             "## Data, training, inference, loop", "",
             f"- collection: `{w['data']['command']}`: {w['data']['images']} RGB-D pictures of the button"
             + (f" in {w['data']['collect_seconds']:.0f} s ({w['data']['images'] / w['data']['collect_seconds']:.0f} a second)"
                if w["data"].get("collect_seconds") else "")
             + "; see the weights' provenance `sim/end_to_end/weights/button.json`",
             f"- training: `{w['command']}`: {rep['epochs']} epochs in {rep['seconds']:.0f} s on the {rep['device']}, "
             f"validation accuracy {rep['val_accuracy']:.1%} ({rep['val_images']} pictures of held-out kitchens), "
             f"training {rep['train_accuracy']:.1%}",
             f"- inference: {result['inference']['ms_per_picture']} ms a 64x64 RGB-D picture, "
             f"{result['inference']['pictures_per_s']} a second (one thread)",
             f"- the loop (render + infer + move, one control step each) inside the presses: median "
             f"{statistics.median(loops) if loops else float('nan'):.0f} Hz of wall time (stages' medians from "
             f"{min(loops) if loops else 0:.0f} to {max(loops) if loops else 0:.0f} Hz); rendering the picture median "
             f"{statistics.median(renders) if renders else float('nan'):.1f} ms", "",
             "## Presses: ours (end-to-end) and the open loop, same kitchens", "",
             "| condition | runs | ours | open loop | guard fired (ours: runs / times) |", "|---|---|---|---|---|"]
    for c in CONDITIONS:
        mine = [r for r in rows if r["condition"] == c]
        if not mine:
            continue
        ours = [r for r in mine if r["method"] == "end_to_end"]
        base = [r for r in mine if r["method"] == "open_loop"]
        lines.append(f"| {c} | {len(ours)} | {sum(r['success'] for r in ours)}/{len(ours)} | "
                     f"{sum(r['success'] for r in base)}/{len(base)} | {sum(r['guard_fired'] > 0 for r in ours)} / "
                     f"{sum(r['guard_fired'] for r in ours)} |")
    fails = [r for r in rows if not r["success"]]
    if fails:
        lines += ["", "## Failures", ""]
        lines += [f"- {r['condition']}, seed {r['seed']}, {r['method']}: {r['reason'] or r['skill_said']}" for r in fails]
    Path(out + ".md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
