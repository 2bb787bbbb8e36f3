"""Benchmark of the arm's motion planning: collision checks/s and RRT planning times.

    .venv/bin/python bench/manipulation.py [--trials 20] [--samples 4000] [--quick]

The robot stands at the counter with the oven's door open (seed 0), has looked at the oven, and
plans with the collision model built from what it saw (``sim.scene.collision_scene``) and, for
comparison in the same run, with the PhysX checker of the live scene (the simulator's truth,
as the skills did before). Motions: from the tuck pose to the hand inside the open oven (the
put_in reach), and back; from the tuck pose to beside the door's free edge (open's reach round
the door). Each motion is planned ``--trials`` times (OMPL seeded once per process: the trials
differ, the run repeats). Last, the reach into the oven as the skills make it: the arm's branch
for a pre-pose 25 cm in front of the cavity from which the straight line in keeps clear of the
model, then RRT to it (the line itself needs no search). Writes bench/results/manipulation.md
and .json; the report ends with the skills' and the popcorn task's figures from their own
benchmarks' results (``--figures-only`` rewrites just that section).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

LO = np.array([-1.6056, -1.221, -3.14, -2.251, -3.14, -2.16, -3.14])
HI = np.array([1.6056, 1.518, 3.14, 2.251, 3.14, 2.16, 3.14])


Q_ARM_INDEX = [5, 7, 8, 9, 10, 11, 12]  # (sim.env.agent.Q_ARM, without importing the simulator at start)


def _pct(values, q):
    return float(np.percentile(values, q)) if values else float("nan")


def _chain(kin, start, line):
    """The arm configurations IK follows along ``line`` from the full qpos ``start`` (no jumps),
    or None where it cannot."""
    q, out = start, []
    for pose in line:
        q = kin.solve(pose, q, max_jump=0.3)
        if q is None:
            return None
        out.append(q[Q_ARM_INDEX])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--samples", type=int, default=4000)
    ap.add_argument("--physx-trials", type=int, default=3, help="trials per motion with the PhysX checker (slow)")
    ap.add_argument("--planners", default="RRTConnect,LBKPIECE1,BKPIECE1",
                    help="OMPL planners to compare over the model (comma-separated; the first also with PhysX)")
    ap.add_argument("--quick", action="store_true", help="a few trials, no PhysX planning")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "manipulation"))
    ap.add_argument("--figures-only", action="store_true",
                    help="only rewrite the report's section on the skills and the popcorn task (from their results)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.figures_only:
        md = out.with_suffix(".md")
        kept = md.read_text().split(TASK_HEADING)[0].rstrip() + "\n" if md.exists() else ""
        md.write_text(kept + "\n" + task_section())
        print(task_section())
        return 0
    if args.quick:
        args.trials, args.samples, args.physx_trials = 3, 1000, 0

    import gymnasium as gym
    import sapien

    from sim.env import ENV_ID
    from sim.env.agent import Q_ARM, TUCK_ARM
    from sim.navigation import teleport
    from sim.robot.collision import ArmCollisionChecker
    from sim.robot.motion import ArmMotionPlanner
    from sim.scene import collision_scene, oven_front, oven_to_world
    from sim.skills.poses import GRASP_OFFSET, SIDE_PITCH, look_pose, pitched
    from sim.world import SapienWorld

    load = os.getloadavg()[0]
    env = gym.make(ENV_ID, obs_mode="none")
    u = env.unwrapped
    world = SapienWorld.around(u, seed=0)
    door = u.oven.get_qpos().clone()
    door[0, u.mechanics.door_idx] = 1.4
    u.oven.set_qpos(door)
    teleport(world, world.places["counter"])
    robot = world.robot
    robot.ctl.torso = 0.3
    robot.look_at(world.kitchen.oven_look_point(None))
    for _ in range(20):
        world.step()
    world.look()
    oven, g = world.belief.oven, world.kitchen.oven
    scene = collision_scene(world.kitchen, oven, world.belief.positions, robot.base_pose())
    t = time.perf_counter()
    model = robot.collision_model(scene, margin=0.01)
    build_s = time.perf_counter() - t
    truth = ArmCollisionChecker(u, margin=0.005)
    print(f"scene: {len(scene.boxes)} boxes; model built in {build_s * 1000:.0f} ms", flush=True)

    # 1. checks per second, the same configurations
    rng = np.random.default_rng(0)
    qs = rng.uniform(LO, HI, (args.samples, 7))
    model.free(qs[:10])  # (compiled on the first call)
    rates = []
    for part in np.array_split(qs, 5):
        t = time.perf_counter()
        model.free(part)
        rates.append(len(part) / (time.perf_counter() - t))
    n_px = min(500, args.samples)
    t = time.perf_counter()
    px_free = np.array([truth.is_free(q) for q in qs[:n_px]])
    px_rate = n_px / (time.perf_counter() - t)
    ours = model.free(qs[:n_px])
    agree = float((ours == px_free).mean())
    unsafe = float((ours & ~px_free).mean())
    print(f"checks/s: model {statistics.median(rates):,.0f} (median of 5), PhysX {px_rate:,.0f}; agree {agree:.1%}, "
          f"model free where PhysX collides {unsafe:.1%}", flush=True)

    # 2. motions
    front = oven_front(oven)
    centre = (g.cavity_lo + g.cavity_hi) / 2
    centre[0] = g.cavity_lo[0] + 0.55 * (g.cavity_hi[0] - g.cavity_lo[0])
    fwd = pitched(-front, SIDE_PITCH)
    inside = look_pose(oven_to_world(oven, g, centre) - fwd * (GRASP_OFFSET + 0.05), fwd)
    hinge = np.array([g.x1, g.y0, g.z0 + g.s.height / 2])
    a = oven.door_angle
    edge = oven_to_world(oven, g, hinge + np.array([np.sin(a) * (g.door_len + 0.13) - 0.12 * np.cos(a),
                                                    np.cos(a) * (g.door_len + 0.13) + 0.12 * np.sin(a), 0.0]))
    beside = look_pose(edge, -front)
    goals = {}
    kin = robot.kinematics
    for name, pose in (("into the oven", inside), ("round the door's edge", beside)):
        found = []  # several IK solutions (RRT is far more reliable with several goals): free ones only
        for k in range(40):
            q0 = robot.qpos()
            q0[Q_ARM] = rng.uniform(LO, HI)
            q = kin.solve(pose, q0, max_jump=10.0, seed=k)
            if q is not None and model.is_free(q[Q_ARM]) and not any(np.abs(q[Q_ARM] - f).max() < 0.2 for f in found):
                found.append(q[Q_ARM])
            if len(found) >= 6:
                break
        if not found:
            print(f"{name}: no collision-free IK solution (skipped)")
            continue
        goals[name] = found
    motions = [(f"tuck -> {n}", [TUCK_ARM], q) for n, q in goals.items()]
    if "into the oven" in goals:
        motions.append(("into the oven -> tuck", goals["into the oven"][:1], [TUCK_ARM]))
    results = {}
    for name, starts, goal in motions:
        start = starts[0]
        names = args.planners.split(",")
        runs = [(f"model, {n}", model, args.trials, n) for n in names] + [(f"physx, {names[0]}", truth, args.physx_trials, names[0])]
        for kind, checker, trials, planner_name in runs:
            times, lengths, fails = [], [], 0
            for _ in range(trials):
                t = time.perf_counter()
                planner = ArmMotionPlanner(checker, start, goal, planner=planner_name)
                path = planner.solve(timeout=60.0)
                times.append(time.perf_counter() - t)
                if path is None:
                    fails += 1
                else:
                    lengths.append(len(path))
            if trials:
                results[f"{name} [{kind}]"] = dict(trials=trials, failures=fails, median_ms=1000 * statistics.median(times),
                                                    p95_ms=1000 * _pct(times, 95), max_ms=1000 * max(times),
                                                    straight=bool(planner.straight))
                r = results[f"{name} [{kind}]"]
                print(f"{name} [{kind}]: median {r['median_ms']:.0f} ms, p95 {r['p95_ms']:.0f} ms, "
                      f"{fails}/{trials} failed", flush=True)

    # 3. the reach into the oven as the skills make it (put_in, take_out): the arm's branch for
    #    the pre-pose in front of the cavity from which IK follows the straight line in (1 cm
    #    steps) with the arm clear of the model all the way (sim.skills.reach.chain_starts, the
    #    line ``clear``), then RRT to those configurations; timed from the first IK to the path
    if "into the oven" in goals:
        from sim.skills.reach import chain_starts

        standoff = 0.25
        pre_pose = look_pose(oven_to_world(oven, g, centre) - fwd * (GRASP_OFFSET + 0.05) + front * standoff, fwd)
        steps = int(round(standoff / 0.01))
        line = [sapien.Pose(pre_pose.p + (inside.p - pre_pose.p) * (k / steps), inside.q) for k in range(1, steps + 1)]
        robot.ctl.arm = TUCK_ARM.copy()
        times, fails, rrt_ms, clear_found = [], 0, [], 0
        for _ in range(args.trials):
            t = time.perf_counter()
            starts = chain_starts(robot, [pre_pose, *line], tries=5, most=4, free=model.is_free, clear=[False] + [True] * steps,
                                  restarts=3)
            clear = [st for st in starts if (c := _chain(kin, st, line)) is not None and all(model.is_free(q) for q in c)]
            ok = bool(clear)
            if ok:
                t_rrt = time.perf_counter()
                planner = ArmMotionPlanner(model, TUCK_ARM, [st[Q_ARM] for st in clear])
                ok = planner.solve(timeout=60.0) is not None
                rrt_ms.append(1000 * (time.perf_counter() - t_rrt))
            times.append(time.perf_counter() - t)
            fails += not ok
            clear_found = max(clear_found, len(clear))
        key = (f"tuck -> into the oven as the skills reach: a branch whose straight line in from {100 * standoff:.0f} cm "
               "keeps clear, RRT to it [model, RRTConnect]")
        results[key] = dict(trials=len(times), failures=fails, median_ms=1000 * statistics.median(times),
                            p95_ms=1000 * _pct(times, 95), max_ms=1000 * max(times),
                            rrt_median_ms=statistics.median(rrt_ms) if rrt_ms else None, clear_branches=clear_found)
        print(f"{key}: median {results[key]['median_ms']:.0f} ms (RRT {results[key]['rrt_median_ms']} ms), "
              f"{clear_found} clear branches, {fails}/{len(times)} failed", flush=True)
    env.close()

    out.parent.mkdir(parents=True, exist_ok=True)
    summary = {"date": time.strftime("%Y-%m-%d %H:%M"), "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
               "load_average_at_start": round(load, 2), "scene_boxes": len(scene.boxes), "model_build_ms": 1000 * build_s,
               "checks_per_s_model": statistics.median(rates), "checks_per_s_physx": px_rate, "agreement": agree,
               "model_free_physx_collides": unsafe, "motions": results, "quick": args.quick}
    (out.with_suffix(".json")).write_text(json.dumps(summary, indent=2) + "\n")
    lines = ["# Arm motion planning (bench/manipulation.py)", "",
             f"`.venv/bin/python bench/manipulation.py{' --quick' if args.quick else ''} --trials {args.trials}` on "
             f"{summary['date']}, {summary['machine']}, load average {load:.2f} at the start. Robot at the counter, "
             "oven door open, seed 0; the collision model from the robot's look (margin 1 cm) against the PhysX "
             "checker of the live scene (margin 5 mm).", "",
             f"- collision checks: **{summary['checks_per_s_model']:,.0f}/s** with the model (median of 5 batches of "
             f"uniform random configurations), {px_rate:,.0f}/s with PhysX "
             f"({summary['checks_per_s_model'] / px_rate:.0f}x); the model agrees with PhysX (margin 0 vs 5 mm) on "
             f"{agree:.1%} of {n_px}, and calls {unsafe:.1%} free where PhysX has contact", "",
             "| motion [checker] | trials | failed | median ms | p95 ms | max ms |", "| --- | --- | --- | --- | --- | --- |"]
    for name, r in results.items():
        lines.append(f"| {name} | {r['trials']} | {r['failures']} | {r['median_ms']:.0f} | {r['p95_ms']:.0f} | "
                     f"{r['max_ms']:.0f} |")
    (out.with_suffix(".md")).write_text("\n".join(lines) + "\n\n" + task_section())
    print("\n".join(lines))
    return 0


TASK_HEADING = "## The skills and the popcorn task"
RESULTS = ROOT / "bench" / "results"


def task_section() -> str:
    """The issue's other figures, from the results their own benchmarks wrote: each skill over
    the randomised kitchens (bench/skills.py rows, ``skills_all.json``), the popcorn tree
    undisturbed over 50 seeds (``kejia eval bench/suites/popcorn_seeds.toml``), and where an
    episode's wall time goes (bench/popcorn_wall.py)."""
    lines = [TASK_HEADING, ""]
    skills = RESULTS / "skills_all.json"
    if skills.exists():
        runs = json.loads(skills.read_text())["runs"]
        lines += ["Each skill alone over the randomised kitchens (`bench/skills.py`; rows: `skills_all.json`, "
                  "report: `skills.md`):", "",
                  "| skill | kitchens | success | false success | crash | median world s | commits |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for skill in dict.fromkeys(r["skill"] for r in runs):
            rs = [r for r in runs if r["skill"] == skill and r["outcome"] != "skipped"]
            ok = sum(r["outcome"] == "success" for r in rs)
            false = sum(r["outcome"] == "false success" for r in rs)
            crash = sum(r["outcome"] == "crash" for r in rs)
            skipped = sum(r["skill"] == skill and r["outcome"] == "skipped" for r in runs)
            commits = ", ".join(sorted({r.get("commit") or "?" for r in rs}))
            world = [r["world_s"] for r in rs if "world_s" in r]
            lines.append(f"| {skill} | {len(rs)}{f' ({skipped} skipped)' if skipped else ''} | {ok}/{len(rs)} "
                         f"({100 * ok / max(1, len(rs)):.0f} %) | {false} | {crash} | "
                         f"{statistics.median(world) if world else float('nan'):.1f} | {commits} |")
        lines.append("")
    episodes = RESULTS / "eval" / "popcorn_seeds" / "results.jsonl"
    if episodes.exists():
        rows = [json.loads(x) for x in episodes.read_text().splitlines() if x.strip()]
        ok = [r for r in rows if r["outcome"] == "success"]
        walls = [r["wall_s"] for r in rows]
        failed = "; ".join(f"seed {r['seed']}: {r['reason'][:200]}" for r in rows if r["outcome"] != "success")
        lines += [f"The popcorn tree undisturbed over {len(rows)} seeds (`kejia eval bench/suites/popcorn_seeds.toml`, "
                  f"commit {', '.join(sorted({r['commit'][:7] for r in rows}))}; report: `eval/popcorn_seeds/report.md`): "
                  f"**{len(ok)}/{len(rows)}** succeeded; wall time per episode median **{statistics.median(walls):.1f} s** "
                  f"(p90 {_pct(walls, 90):.1f} s), world time median {statistics.median(r['world_time_s'] for r in rows):.1f} s; "
                  f"crashes {sum(r['status'] == 'crash' for r in rows)}, hangs {sum(r['status'] == 'hang' for r in rows)}."
                  + (f" Not succeeded: {failed}." if failed else ""), ""]
    wall = RESULTS / "popcorn_wall.json"
    if wall.exists():
        rows = json.loads(wall.read_text())
        parts = list(rows[0]["parts_s"])
        shares = {p: statistics.median(100 * r["parts_s"][p] / r["wall_s"] for r in rows) for p in parts}
        lines += [f"Where the wall time goes (`bench/popcorn_wall.py`, seeds {', '.join(str(r['seed']) for r in rows)}, "
                  "under cProfile; report: `popcorn_wall.md`), median share: "
                  + "; ".join(f"{p} {v:.0f} %" for p, v in shares.items()) + ".", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
