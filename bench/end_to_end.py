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
import importlib.util
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the sim package, not bench/sim.py
CONDITIONS = ("undisturbed", "pushed", "cameras")
METHODS = ("end_to_end", "open_loop")


def _skills_bench():
    spec = importlib.util.spec_from_file_location("bench_skills", ROOT / "bench" / "skills.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def press(env, seed: int, condition: str, method: str) -> dict:
    from kejia_bt.skills.base import SkillStatus
    from sim.skills.press import Press
    from sim.world import SapienWorld

    B = _skills_bench()
    Press.method = method
    world = SapienWorld(str(B.DOMAIN), str(B.INSTANCE), seed=seed, env=env)
    wall = time.perf_counter()
    try:
        world.people.put_in_oven("cup")
        B.at(world, "counter")
        if condition == "pushed":
            world.people.backlash("all", 1.0)
        if condition == "cameras":
            world.people.turn_camera("head", yaw_deg=2.0, pitch_deg=1.0)
            world.people.turn_camera("hand", yaw_deg=3.0, pitch_deg=2.0)
        skill = world.skill("press(button)")
        skill.start("press(button)")
        pushed = False
        status = SkillStatus.RUNNING
        while status is SkillStatus.RUNNING and world.time < 90:
            status = skill.step()
            if condition == "pushed" and not pushed and skill.phase in ("end-to-end", "approach"):
                world.people.push_arm("shoulder_pan", 60.0, 0.3)
                pushed = True
            if status is SkillStatus.RUNNING:
                world.step()
        m = world.env.mechanics
        real = bool(m.heating[0] or m.done[0])
        log = getattr(skill, "end_to_end_log", [])
        return {"seed": seed, "condition": condition, "method": method, "success": real,
                "skill_said": status.name.lower(), "reason": skill.failure or "", "guard_fired": len(getattr(skill, "guard_fired", [])),
                "guard_reasons": list(getattr(skill, "guard_fired", [])), "stages": log, "world_s": round(world.time, 2),
                "wall_s": round(time.perf_counter() - wall, 1)}
    except Exception as exc:  # a crash is a result too
        return {"seed": seed, "condition": condition, "method": method, "success": False, "skill_said": "crash",
                "reason": f"{type(exc).__name__}: {exc}", "guard_fired": 0, "stages": [], "world_s": None, "wall_s": None}
    finally:
        world.close()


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
    import gymnasium as gym

    from sim.end_to_end.network import shipped
    from sim.env import ENV_ID

    started = time.perf_counter()
    meta = json.loads(shipped("button").with_suffix(".json").read_text())
    command = "python bench/end_to_end.py" + "".join(f" {a}" for a in (sys.argv[1:] if argv is None else argv))
    result = {"weights": meta, "inference": inference_rate(), "rows": [], "command": command,
              "reduced": args.per_condition < 15 or set(conditions) != set(CONDITIONS)}
    for condition in conditions:
        for seed in range(args.first_seed, args.first_seed + args.per_condition):
            for method in METHODS:
                env = gym.make(ENV_ID, obs_mode="none")
                try:
                    row = press(env.unwrapped, seed, condition, method)
                finally:
                    env.close()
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
