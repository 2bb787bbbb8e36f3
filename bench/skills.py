"""Each kitchen skill alone over randomised kitchens: success, its cause when it fails, time.

    .venv/bin/python bench/skills.py [--kitchens 100] [--first-seed 0] [--skills open,close,...] [--quick]

For every kitchen seed (the layout, the oven's pose, colours, lights, camera mounts as the
episode's randomisation makes them) the robot is put where the popcorn task would have it
(``navigate`` is benchmarked on its own in bench/navigation_sim.py) with the world as the skill
needs it, then runs the one skill until it ends:

* ``open(oven)``: at the counter, the door shut;
* ``close(oven)``: at the counter, the door open (a person left it at 80 degrees);
* ``grasp(cup)``: where the cup stands (table or counter);
* ``place(cup,counter)``: after that grasp, driven to the counter (both must have succeeded);
* ``put_in(cup,oven)``: the cup grasped on the counter (a person put it there), the door open;
* ``take_out(cup,oven)``: the cup in the oven (a person put it in), the door open;
* ``press(button)``: the cup in the oven, the door shut.

Success is the skill's own verdict (from perception); the simulator's truth is checked beside
it, so a skill that says it succeeded when it did not counts as a false success. Writes
bench/results/skills.md and .json (per skill: successes, failures by cause, world and wall time).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim.trials.common import DOMAIN, INSTANCE, at, run_skill  # noqa: E402

SKILLS = ("open", "close", "grasp", "place", "put_in", "take_out", "press")


def truth(world, skill: str) -> bool:
    """What the simulator says of the skill's effect (ground truth, for scoring only)."""
    env = world.env
    door = float(env.mechanics.door_angle[0])
    cup = env.objects["cup"].pose.p[0].cpu().numpy()
    in_oven = bool(env.mechanics.contains(cup))
    if skill == "open":  # (wide enough for put_in: see sim.skills.door.Open.open_enough)
        return door > math.radians(75)
    if skill == "close":
        return door < math.radians(5)
    if skill in ("grasp", "take_out"):
        return world.robot.holding() == "cup" and world.robot.finger_gap() > 0.008 and cup[2] > 0.5
    if skill == "place":
        region = world.kitchen.surface("counter")
        return (world.robot.holding() is None and region.x[0] <= cup[0] <= region.x[1]
                and region.y[0] <= cup[1] <= region.y[1] and abs(cup[2] - region.height) < 0.12)
    if skill == "put_in":
        return in_oven and world.robot.holding() is None
    if skill == "press":
        m = env.mechanics
        return bool(m.heating[0] or m.done[0])
    return True


def episode(env, seed: int, skill: str) -> dict:
    """One skill in the kitchen of ``seed``; the world's set-up as the module's docstring says."""
    from sim.world import SapienWorld

    world = SapienWorld(str(DOMAIN), str(INSTANCE), seed=seed, env=env)
    people = world.people
    wall = time.perf_counter()
    try:
        if skill in ("grasp", "place"):
            cup = env.objects["cup"].pose.p[0].cpu().numpy()
            counter = world.kitchen.surface("counter")
            on_counter = counter.x[0] <= cup[0] <= counter.x[1] and counter.y[0] <= cup[1] <= counter.y[1]
            at(world, "counter" if on_counter else "table")
            if skill == "place":  # (grasp itself is measured below)
                outcome, why, _ = run_skill(world, "grasp(cup)")
                if outcome != "success":
                    return {"seed": seed, "skill": skill, "outcome": "skipped", "reason": f"the grasp before it: {why}"}
                outcome, why, _ = run_skill(world, "navigate(counter)")  # (a teleport drops what the hand holds)
                if outcome != "success":
                    return {"seed": seed, "skill": skill, "outcome": "skipped", "reason": f"the drive before it: {why}"}
        elif skill == "put_in":
            people.move_object("cup", place="counter")
            people.set_door(math.radians(80))
            at(world, "counter")
            outcome, why, _ = run_skill(world, "grasp(cup)")
            if outcome != "success":
                return {"seed": seed, "skill": skill, "outcome": "skipped", "reason": f"the grasp before it: {why}"}
        else:
            if skill in ("take_out", "press"):
                people.put_in_oven("cup")
            if skill in ("close", "take_out"):
                people.set_door(math.radians(80))
            at(world, "counter")
        action = {"open": "open(oven)", "close": "close(oven)", "grasp": "grasp(cup)", "place": "place(cup,counter)",
                  "put_in": "put_in(cup,oven)", "take_out": "take_out(cup,oven)", "press": "press(button)"}[skill]
        outcome, why, world_s = run_skill(world, action)
        real = truth(world, skill)
        if outcome == "success" and not real:
            outcome, why = "false success", "the skill said it succeeded; the simulator disagrees"
        return {"seed": seed, "skill": skill, "outcome": outcome, "reason": why, "world_s": round(world_s, 2),
                "wall_s": round(time.perf_counter() - wall, 2), "true_effect": bool(real)}
    except Exception as exc:  # a crash is a result too
        return {"seed": seed, "skill": skill, "outcome": "crash", "reason": f"{type(exc).__name__}: {exc}"}
    finally:
        world.close()


def summarise(rows: list[dict]) -> dict:
    out = {}
    for skill in SKILLS:
        mine = [r for r in rows if r["skill"] == skill and r["outcome"] != "skipped"]
        if not mine and not any(r["skill"] == skill for r in rows):
            continue
        ok = [r for r in mine if r["outcome"] == "success"]
        causes = Counter(_cause(r["reason"]) for r in mine if r["outcome"] != "success")
        out[skill] = {
            "runs": len(mine), "success": len(ok), "skipped": sum(r["skill"] == skill and r["outcome"] == "skipped" for r in rows),
            "false_success": sum(r["outcome"] == "false success" for r in mine),
            "crash": sum(r["outcome"] == "crash" for r in mine),
            "world_s_median": statistics.median([r["world_s"] for r in ok]) if ok else None,
            "wall_s_median": statistics.median([r["wall_s"] for r in ok]) if ok else None,
            "causes": dict(causes.most_common()),
        }
    return out


def _cause(reason: str) -> str:
    import re

    return re.sub(r"\d+(\.\d+)?", "#", reason.split(": ", 1)[-1])[:120]


def one(skill: str, seed: int) -> dict:
    """One skill on a fresh kitchen (~5 s to make): one skill's end state (an arm left out, a
    door ajar) must not be the next one's start."""
    import gymnasium as gym

    from sim.env import ENV_ID

    env = gym.make(ENV_ID, obs_mode="none")
    try:
        return episode(env.unwrapped, seed, skill)
    finally:
        env.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kitchens", type=int, default=100, help="kitchen seeds per skill")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--skills", default=",".join(SKILLS), help=f"comma-separated, of {', '.join(SKILLS)}")
    ap.add_argument("--quick", action="store_true", help="3 kitchens")
    ap.add_argument("--workers", type=int, default=1, help="processes running kitchens side by side (one per core)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "skills"))
    args = ap.parse_args(argv)
    if args.quick:
        args.kitchens = 3
    skills = [s.strip() for s in args.skills.split(",") if s.strip()]
    unknown = [s for s in skills if s not in SKILLS]
    if unknown:
        ap.error(f"--skills: unknown {', '.join(unknown)} (known: {', '.join(SKILLS)})")

    seeds = range(args.first_seed, args.first_seed + args.kitchens)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # every row as it comes, to a JSONL file beside the report: a rerun with the same --out skips
    # what is there (resume after a stop), and a run stopped early still leaves its rows
    partial = out.with_suffix(".rows.jsonl")
    rows: list[dict] = []
    if partial.exists():
        wanted = {(skill, seed) for skill in skills for seed in seeds}
        rows = [r for r in map(json.loads, partial.read_text().splitlines()) if (r["skill"], r["seed"]) in wanted]
        print(f"resuming: {len(rows)} rows already in {partial}", flush=True)
    have = {(r["skill"], r["seed"]) for r in rows}
    started = time.perf_counter()
    # kitchen by kitchen (every skill on one before the next): a run stopped early has measured
    # each skill on as many kitchens
    tasks = [(skill, seed) for seed in seeds for skill in skills if (skill, seed) not in have]
    total, before = len(tasks), len(rows)

    def report(row: dict) -> None:
        rows.append(row)
        with partial.open("a") as f:
            f.write(json.dumps(row) + "\n")
        done = len(rows) - before
        eta = (time.perf_counter() - started) / done * (total - done)
        print(f"[{done}/{total} ETA {eta / 60:.0f} min] {row['skill']} seed {row['seed']}: {row['outcome']}"
              f"{' (' + row['reason'] + ')' if row.get('reason') else ''}", flush=True)

    if args.workers <= 1:
        for skill, seed in tasks:
            report(one(skill, seed))
    else:  # (each worker process makes its own kitchens; spawned: SAPIEN does not survive a fork)
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            for future in as_completed([pool.submit(one, skill, seed) for skill, seed in tasks]):
                report(future.result())
    rows.sort(key=lambda r: (SKILLS.index(r["skill"]), r["seed"]))
    summary = summarise(rows)
    meta = {"command": "bench/skills.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "date": time.strftime("%Y-%m-%d %H:%M"), "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
            "seeds": [seeds.start, seeds.stop - 1], "wall_s": round(time.perf_counter() - started, 1)}
    out.with_suffix(".json").write_text(json.dumps({"meta": meta, "summary": summary, "runs": rows}, indent=1))
    lines = ["# Kitchen skills alone over randomised kitchens (bench/skills.py)", "",
             f"`.venv/bin/python {meta['command']}` on {meta['date']}, {meta['machine']}; kitchen seeds "
             f"{meta['seeds'][0]}-{meta['seeds'][1]}; {meta['wall_s'] / 60:.0f} min.", "",
             "| skill | runs | success | false success | crash | median world s | median wall s | failures by cause |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for skill, s in summary.items():
        rate = f"{s['success']}/{s['runs']} ({100 * s['success'] / s['runs']:.0f} %)" if s["runs"] else "-"
        causes = "; ".join(f"{n}x {c}" for c, n in s["causes"].items()) or "-"
        skipped = f" ({s['skipped']} skipped: the grasp before failed)" if s["skipped"] else ""
        lines.append(f"| {skill} | {s['runs']}{skipped} | {rate} | {s['false_success']} | {s['crash']} | "
                     f"{s['world_s_median'] or '-'} | {s['wall_s_median'] or '-'} | {causes} |")
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
