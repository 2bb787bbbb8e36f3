"""Perception accuracy against ground truth over randomised scenes (issue 4: every observable
fluent right in >= 98 % of 200 scenes, object position error median <= 1 cm).

Run by hand from the repository root (the tests run a subset, tests/sim/test_perception_accuracy.py)::

    .venv/bin/python bench/perception.py               # seeds 0..199, ~2 minutes on 2 cores
    .venv/bin/python bench/perception.py --seeds 40    # fewer

For each seed :mod:`sim.perception.evaluation` resets the env (randomised poses, colours, lights,
camera mounts), stages a scene state (cup on the table / counter / in the oven, door closed or
open at an angle, display idle / heating / done, distractors moved, the robot's pose
and torso height at its places), lets a SapienWorld whose prior is the popcorn instance look at
the table and at the oven as the skills do, and compares its world state with the simulator's.
Writes ``bench/results/perception.md`` and ``perception.json`` (every scene), and
``perception_failures.png`` (the head pictures of a few failed scenes) when there are failures.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

FLUENT_ORDER = ("on", "in", "door_open", "door_close", "heating", "cooked", "inagent", "outagent", "robot_at")


def _cm(x):
    return "-" if x is None else f"{100 * x:.2f} cm"


def _deg(x):
    return "-" if x is None else f"{x * 57.29578:.2f} deg"


def failure_pictures(env, results, path: Path, most: int = 4) -> bool:
    """Re-stage up to ``most`` failed scenes and save their two head pictures side by side."""
    import cv2
    import numpy as np

    from kejia_bt.planning.state import WorldState
    from sim.perception import evaluation as pe
    from sim.world import SapienWorld

    failed = [r for r in results if r.wrong][:most]
    if not failed:
        return False
    rows = []
    for r in failed:
        world = SapienWorld.around(env, seed=r.seed, prior=WorldState.of(list(pe.PRIOR)))
        scene = pe.draw_scene(r.seed)
        pe.stage(env, scene)
        L = env.layout
        pics = []
        for place, target in (("table", [L.table_center[0], L.table_center[1] - 0.12, L.table_size[2]]),
                              ("counter", [L.oven_xy[0], L.oven_xy[1], L.counter_size[2] + 0.15])):
            pe.place_robot(world, place, scene, target)
            rgb = cv2.cvtColor(world.robot.true_head_frame().rgb, cv2.COLOR_RGB2BGR).copy()
            cv2.putText(rgb, f"seed {r.seed} {place}", (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 255), 1)
            pics.append(rgb)
        text = "; ".join(f"{f}: truth {t}" for f, (t, _p) in r.wrong.items())[:90]
        strip = np.full((18, pics[0].shape[1] * 2, 3), 255, np.uint8)
        cv2.putText(strip, text, (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1)
        rows.append(np.vstack([np.hstack(pics), strip]))
    cv2.imwrite(str(path), np.vstack(rows))
    return True


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results"))
    args = ap.parse_args(argv)
    load = os.getloadavg()
    started = datetime.datetime.now(datetime.UTC)

    import gymnasium as gym
    import torch

    import sim
    from sim.perception import evaluation as pe

    torch.set_num_threads(1)
    env = gym.make(sim.ENV_ID, obs_mode="none")
    u = env.unwrapped
    seeds = list(range(args.first, args.first + args.seeds))

    def log(r):
        state = "ok" if not r.wrong else "WRONG " + ", ".join(f"{f} (truth {t})" for f, (t, _p) in r.wrong.items())
        print(f"seed {r.seed:3d}: {state}", flush=True)

    t0 = time.perf_counter()
    results, summary = pe.run(u, seeds, log)
    wall = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    pictures = failure_pictures(u, results, out / "perception_failures.png")
    env.close()

    cmd = "bench/perception.py" + ("" if args.seeds == 200 and args.first == 0 else f" --first {args.first} --seeds {args.seeds}")
    data = dict(command=cmd, date=started.isoformat(timespec="seconds"), load_average=load, wall_s=wall,
                python=platform.python_version(), summary=summary, scenes=[asdict(r) for r in results])
    (out / "perception.json").write_text(json.dumps(data, indent=1, default=float))

    fl = summary["fluents"]
    names = sorted(fl, key=lambda f: (FLUENT_ORDER.index(f.split("(")[0]) if f.split("(")[0] in FLUENT_ORDER else 99, f))
    worst = min(d["accuracy"] for d in fl.values())
    pos = summary["position_error"]
    lines = [
        "# Perception against ground truth",
        "",
        f"`.venv/bin/python {cmd}`, {started:%Y-%m-%d %H:%M} UTC, {os.cpu_count()} CPUs, load average "
        f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (1 / 5 / 15 min) at the start, {wall:.0f} s wall. "
        f"Scenes: seeds {seeds[0]}..{seeds[-1]} ({len(seeds)}), drawn by `sim/perception_eval.py` "
        "(see its docstring): randomised poses, colours, lights and camera mounts; the cup on the table, "
        "on the counter or in the oven; the door closed or open at 0.15-1.7 rad; the display idle, heating "
        "or done; the pen and the box on the table or on the counter; the bottle on the counter "
        "(out of the oven view or in it) or on the table; the robot at its places with +-3 cm / +-0.05 rad "
        "of pose noise and a torso at 0.20-0.35 m. The world's prior is the popcorn instance's initial state; "
        "it looks at the table (from the table's place) and at the oven (from the counter's place) as the "
        "skills point the head.",
        "",
        f"**Targets** (issue 4): every observable fluent right in >= 98 % of the scenes -- worst fluent "
        f"{100 * worst:.1f} %, {'met' if worst >= 0.98 else 'NOT met'}; object position error median <= 1 cm -- "
        f"{_cm(pos['median'])}, {'met' if pos['median'] is not None and pos['median'] <= 0.01 else 'NOT met'}. "
        f"Scenes with every fluent right: {summary['scenes_all_right']}/{summary['scenes']}.",
        "",
        "## Fluents",
        "",
        "A fluent is left out of a scene's score where no look could observe it: where an object stands when "
        "neither picture shows it (out of view, behind the door or inside the closed oven; judged from the "
        "camera's segmentation, ground truth) -- except the cup in the closed oven while the display shows "
        "heating or done (the oven heats only with it inside). `true` counts the scored scenes where the "
        "fluent held.",
        "",
        "| fluent | right | scored | accuracy | true in |",
        "| --- | --- | --- | --- | --- |",
    ]
    for f in names:
        d = fl[f]
        lines.append(f"| `{f}` | {d['right']} | {d['scored']} | {100 * d['accuracy']:.1f} % | {d['true']} |")
    lines += [
        "",
        "`inagent`/`outagent` come from the finger joints (nothing is held in these scenes), `robot_at` from "
        "the navigation stack's localiser: they are in the table for completeness.",
        "",
        "## Errors",
        "",
        "| what | n | median | p95 | max |",
        "| --- | --- | --- | --- | --- |",
    ]

    def row(name, st, fmt=_cm):
        lines.append(f"| {name} | {st['n']} | {fmt(st['median'])} | {fmt(st['p95'])} | {fmt(st['max'])} |")

    row("object position (horizontal), all detections", pos)
    for obj, st in summary["position_error_by_object"].items():
        row(f"-- {obj}", st)
    row("object centre height", summary["height_error"])
    row("oven position (horizontal)", summary["oven_position_error"])
    row("oven yaw", summary["oven_yaw_error"], _deg)
    row("door angle", summary["door_angle_error"], _deg)
    row("the pen's long axis (a top grasp closes across it)", summary["axis_error"], _deg)
    look = summary["look_s"]
    lines += [
        "",
        f"The oven was found in {summary['oven_found']}/{summary['scenes']} counter views; "
        f"{summary['misclassified']} detections took an object for another; the pen's long axis was read in "
        f"{summary['axis_found']['pen']} of the {summary['position_error_by_object']['pen']['n']} scenes where "
        "the pen was located. One `SapienWorld.look()` "
        f"(render + perception + memory + localiser) took {1000 * look['median']:.0f} ms median "
        f"(p95 {1000 * look['p95']:.0f} ms) in this run (the machine shared; see bench/results/sim.md).",
        "",
        "## Failures",
        "",
    ]
    failed = [r for r in results if r.wrong]
    if not failed:
        lines.append("None.")
    for r in failed:
        sc = r.scene
        what = ", ".join(f"`{f}` is {t} but perceived {p}" for f, (t, p) in r.wrong.items())
        lines.append(f"- seed {r.seed} (cup {sc['cup']}, door {sc['door']:.2f} rad, display {sc['display']}, "
                     f"pen {sc['pen']}, box {sc['box']}, bottle {sc['bottle']}): {what}"
                     + (f"; {', '.join(r.misclassified)}" if r.misclassified else ""))
    if pictures:
        lines += ["", "Head pictures (table view, oven view) of the first failed scenes: "
                  "[perception_failures.png](perception_failures.png)."]
    skipped = {}
    for r in results:
        for f in r.skipped:
            skipped[f] = skipped.get(f, 0) + 1
    if skipped:
        lines += ["", "Left out as unobservable: " + ", ".join(f"`{f}` in {n} scenes" for f, n in sorted(skipped.items())) + "."]
    (out / "perception.md").write_text("\n".join(lines) + "\n")
    print(f"worst fluent {100 * worst:.1f} %, position error median {_cm(pos['median'])}; wrote {out / 'perception.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
