"""Benchmark of arm collision checks in the live scene (sim/robot/collision.py).

    .venv/bin/python bench/collision.py [--samples 500] [--batches 5]

Random arm configurations (uniform within the joint limits) with the robot at the counter and
the oven door open, as an RRT into the oven would check them. Reports checks per second (median
over batches), where a check's time goes (state save, set + physics step, contact scan,
restore), and the fraction of free samples. Writes bench/results/collision.md and .json.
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
sys.path.insert(0, str(ROOT))  # the sim package, not bench/sim.py

LO = np.array([-1.6056, -1.221, -3.14, -2.251, -3.14, -2.16, -3.14])  # Fetch's arm limits (rolls: one turn)
HI = np.array([1.6056, 1.518, 3.14, 2.251, 3.14, 2.16, 3.14])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=500)
    ap.add_argument("--batches", type=int, default=5)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "collision"))
    args = ap.parse_args(argv)

    import gymnasium as gym
    import torch

    import sim
    from sim.env.agent import Q_ARM, qpos_from
    from sim.robot.collision import ArmCollisionChecker

    load = os.getloadavg()[0]
    env = gym.make(sim.ENV_ID, obs_mode="none")
    env.reset(seed=0)
    u = env.unwrapped
    u.agent.robot.set_qpos(torch.tensor(qpos_from(base=u.layout.places["counter"], torso=0.3)[None], dtype=torch.float32))
    m = u.mechanics
    q = u.oven.get_qpos().clone()
    q[0, m.door_idx] = 1.4
    u.oven.set_qpos(q)
    for _ in range(5):
        env.step(u.hold_action())
    checker = ArmCollisionChecker(u, margin=0.005)
    rng = np.random.default_rng(0)
    rates, free = [], 0
    for b in range(args.batches):
        samples = rng.uniform(LO, HI, (args.samples, 7))
        t0 = time.perf_counter()
        free += sum(checker.is_free(s) for s in samples)
        rates.append(args.samples / (time.perf_counter() - t0))
        print(f"batch {b + 1}/{args.batches}: {rates[-1]:.0f} checks/s", flush=True)

    # where one check's time goes
    px, robot = checker.px, checker.robot
    parts = {"save state (px.pack)": [], "set qpos + physics step": [], "contact scan": [], "restore (px.unpack)": []}
    full = robot.get_qpos().copy()
    for s in rng.uniform(LO, HI, (300, 7)):
        t0 = time.perf_counter()
        state = px.pack()
        t1 = time.perf_counter()
        qq = full.copy()
        qq[Q_ARM] = s
        robot.set_qpos(qq.astype(np.float32))
        px.step()
        t2 = time.perf_counter()
        checker._offending(first_only=False)
        t3 = time.perf_counter()
        px.unpack(state)
        t4 = time.perf_counter()
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
            parts[key].append(dt * 1e6)
    env.close()

    result = {
        "date": time.strftime("%Y-%m-%d %H:%M"), "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "load_average_at_start": round(load, 2), "samples": args.samples * args.batches,
        "checks_per_s_median": round(statistics.median(rates)), "checks_per_s_batches": [round(r) for r in rates],
        "free_fraction": round(free / (args.samples * args.batches), 3),
        "us_per_part_median": {k: round(statistics.median(v), 1) for k, v in parts.items()},
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [
        "# Arm collision checks in the live scene",
        "",
        f"`.venv/bin/python bench/collision.py --samples {args.samples} --batches {args.batches}` on {result['date']}, "
        f"{result['machine']}, load average {load:.2f} at the start. Robot at the counter, oven door open, margin 5 mm, "
        "uniform random arm configurations.",
        "",
        f"- **{result['checks_per_s_median']} checks/s** (median of {args.batches} batches of {args.samples}; "
        f"batches: {', '.join(map(str, result['checks_per_s_batches']))})",
        f"- free: {result['free_fraction'] * 100:.1f} % of the samples",
        "",
        "| part of one check | median (us) |",
        "| --- | --- |",
        *[f"| {k} | {v} |" for k, v in result["us_per_part_median"].items()],
        "",
    ]
    out.with_suffix(".md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
