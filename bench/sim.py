"""Simulator benchmark: what the simulated kitchen costs on this machine (CPU physics, CPU rendering).

Run by hand from the repository root (the tests do not run it)::

    .venv/bin/python bench/sim.py            # about 2 minutes on 2 cores
    .venv/bin/python bench/sim.py --quick    # fewer repetitions, 2 press trials

It writes ``bench/results/sim.md`` (and ``sim.json`` with every sample) and prints a progress
line per case. The cases:

1. env creation: ``gym.make("KejiaKitchen-v1")`` and its first render (shader compilation);
2. reset (no reconfiguration);
3. control step without images (``obs_mode="none"``, 20 Hz control, 100 Hz physics), the oven's
   logic included; real-time factor = 50 ms / step;
4. one percept: render the 320x240 head RGB-D camera, then :func:`sim.perception.perceive`
   (planes, clusters, templates, oven), separately and as ``SapienWorld.perceive()``;
5. one 64x64 gripper-camera image (the end-to-end layer's input), and one at 128x128;
6. skills: ``navigate`` table -> counter; ``press(button)`` (open loop, no end-to-end layer yet)
   over several seeds with the cup put into the oven by hand, then ``wait(oven)``.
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


def ms(samples):
    return 1000.0 * statistics.median(samples)


def p95(samples):
    return 1000.0 * float(np.percentile(samples, 95))


def timed(fn, n):
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def run_skill(world, action, limit=2000):
    from kejia_bt.skills.base import SkillStatus

    skill = world.skill(action)
    skill.start(action)
    t = time.perf_counter()
    ticks = 0
    status = SkillStatus.RUNNING
    while status is SkillStatus.RUNNING and ticks < limit:
        status = skill.step()
        world.step()
        ticks += 1
    return status is SkillStatus.SUCCESS, ticks, time.perf_counter() - t, skill.failure


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--press-seeds", type=int, default=None, help="seeds for the press trials (default 6, quick 2)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results"))
    args = ap.parse_args(argv)
    reps = 5 if args.quick else 20
    steps = 100 if args.quick else 400
    press_seeds = args.press_seeds if args.press_seeds is not None else (2 if args.quick else 6)
    load = os.getloadavg()[0]
    results: dict = {"machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "load_1min": load}}
    log = lambda msg: print(msg, flush=True)  # noqa: E731

    import gymnasium as gym
    import sapien
    import torch

    import sim
    from sim.agent import HAND_CAMERA, HEAD_CAMERA
    from sim.perception import perceive
    from sim.world import SapienWorld

    torch.set_num_threads(1)
    results["machine"].update(sapien=sapien.__version__, mani_skill=__import__("mani_skill").__version__)

    # 1. creation (the first env in the process: shader compilation) and first render
    t = time.perf_counter()
    env = gym.make(sim.ENV_ID, obs_mode="none", sensor_configs={HAND_CAMERA: {"width": 64, "height": 64}})
    env.reset(seed=0)
    created = time.perf_counter() - t
    u = env.unwrapped
    t = time.perf_counter()
    u.scene.update_render(update_sensors=True, update_human_render_cameras=False)
    u._sensors[HEAD_CAMERA].capture()
    first_render = time.perf_counter() - t
    log(f"env created in {created:.2f} s, first render {first_render:.2f} s")
    results["create_s"], results["first_render_s"] = created, first_render

    # 2. reset
    resets = timed(lambda: env.reset(seed=1), reps)
    log(f"reset: {ms(resets):.1f} ms")
    results["reset"] = resets

    # 3. control steps without images
    env.reset(seed=0)
    hold = u.hold_action()
    for _ in range(10):
        env.step(hold)
    step_s = timed(lambda: env.step(hold), steps)
    drive = hold.copy()
    drive[-2:] = [0.3, 0.3]
    drive_s = timed(lambda: env.step(drive), steps // 2)
    log(f"control step: {ms(step_s):.2f} ms still, {ms(drive_s):.2f} ms driving")
    results["step_still"], results["step_driving"] = step_s, drive_s
    t = time.perf_counter()
    n = 0
    while time.perf_counter() - t < 0.5:
        u.scene.px.step()
        n += 1
    results["px_step_ms"] = 500.0 / n
    env.reset(seed=0)

    # 4. percepts
    world = SapienWorld.around(env, seed=0)
    frames = []
    render_s = timed(lambda: frames.append(world.head_frame()), reps)
    frame = frames[-1]
    perc_s = timed(lambda: perceive(frame, world.place_regions, u.oven_geom), reps)
    world_s = timed(world.perceive, reps)
    log(f"percept: render {ms(render_s):.1f} ms + perception {ms(perc_s):.1f} ms; SapienWorld.perceive {ms(world_s):.1f} ms")
    results["head_render"], results["perception"], results["world_perceive"] = render_s, perc_s, world_s

    # 5. gripper images
    hand64 = timed(lambda: world.hand_image(), reps * 2)
    log(f"hand image 64x64: {ms(hand64):.1f} ms")
    results["hand64"] = hand64
    env128 = gym.make(sim.ENV_ID, obs_mode="none")
    env128.reset(seed=0)
    w128 = SapienWorld.around(env128, seed=0)
    w128.hand_image()
    hand128 = timed(lambda: w128.hand_image(), reps * 2)
    log(f"hand image 128x128: {ms(hand128):.1f} ms")
    results["hand128"] = hand128
    env128.close()

    # 6. skills
    world = SapienWorld.around(env, seed=0)
    ok, ticks, wall, why = run_skill(world, "navigate(counter)")
    log(f"navigate(counter): {'ok' if ok else why} in {ticks} ticks ({ticks * world.dt:.1f} s sim), {wall:.2f} s wall")
    results["navigate"] = dict(ok=ok, ticks=ticks, sim_s=ticks * world.dt, wall_s=wall)
    trials = []
    for seed in range(press_seeds):
        env.reset(seed=seed)
        world = SapienWorld.around(env, seed=seed)
        ok_nav, ticks_nav, wall_nav, _ = run_skill(world, "navigate(counter)")
        g = u.oven_geom
        c = (g.cavity_lo + g.cavity_hi) / 2
        c[2] = g.cavity_lo[2] + 0.048
        u.cup.set_pose(sapien.Pose(p=u.oven_world_point(c)))
        world.memory = (world.memory - {"on(cup,table)"}) | {"in(cup,oven)"}
        ok, ticks, wall, why = run_skill(world, "press(button)")
        pressed = bool(u.evaluate()["heating"][0] or u.evaluate()["cooked"][0])
        ok_wait, ticks_w, wall_w, _ = run_skill(world, "wait(oven)", limit=4000) if ok else (False, 0, 0.0, "")
        cooked = bool(u.evaluate()["cooked"][0])
        trials.append(dict(seed=seed, navigate=ok_nav, press=ok, pressed_truth=pressed, press_ticks=ticks,
                           press_wall_s=wall, wait=ok_wait, wait_ticks=ticks_w, cooked=cooked, failure=why))
        log(f"seed {seed}: press {'ok' if ok else 'FAILED (' + why + ')'} in {ticks} ticks / {wall:.1f} s wall;"
            f" truth pressed={pressed}; wait {'ok' if ok_wait else '-'} ({ticks_w} ticks); cooked={cooked}")
    results["press_trials"] = trials
    env.close()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "sim_quick" if args.quick else "sim"
    (out / f"{name}.json").write_text(json.dumps(results, indent=1, default=float))
    heat = u.oven_spec.heat_time
    pressed = sum(t["press"] for t in trials)
    lines = [
        "# Simulator benchmark",
        "",
        f"`bench/sim.py{' --quick' if args.quick else ''}` on {results['machine']['cpus']} CPUs "
        f"(1-min load average {load:.2f} at the start; other work on the machine inflates these), "
        f"Python {results['machine']['python']}, sapien {results['machine']['sapien']}, "
        f"mani-skill {results['machine']['mani_skill']}, CPU physics and CPU rendering (lavapipe).",
        "",
        "| what | median | p95 |",
        "| --- | --- | --- |",
        f"| env creation + first reset (first env in the process) | {created:.2f} s | |",
        f"| first render (shader compilation) | {first_render:.2f} s | |",
        f"| reset (no reconfiguration) | {ms(resets):.1f} ms | {p95(resets):.1f} ms |",
        f"| control step, no images, robot still | {ms(step_s):.2f} ms | {p95(step_s):.2f} ms |",
        f"| control step, no images, base driving | {ms(drive_s):.2f} ms | {p95(drive_s):.2f} ms |",
        f"| raw `px.step()` (one 10 ms physics step) | {results['px_step_ms']:.2f} ms | |",
        f"| head RGB-D render + capture (320x240) | {ms(render_s):.1f} ms | {p95(render_s):.1f} ms |",
        f"| perception on one frame (planes, clusters, oven) | {ms(perc_s):.1f} ms | {p95(perc_s):.1f} ms |",
        f"| `SapienWorld.perceive()` (render + perception + memory) | {ms(world_s):.1f} ms | {p95(world_s):.1f} ms |",
        f"| gripper image 64x64 | {ms(hand64):.1f} ms | {p95(hand64):.1f} ms |",
        f"| gripper image 128x128 | {ms(hand128):.1f} ms | {p95(hand128):.1f} ms |",
        "",
        f"Real-time factor of stepping without images: {50.0 / ms(step_s):.0f}x (50 ms of world per step).",
        "",
        "## Skills",
        "",
        f"- `navigate(counter)` from the start: {'ok' if results['navigate']['ok'] else 'failed'}, "
        f"{results['navigate']['ticks']} ticks ({results['navigate']['sim_s']:.1f} s of world time), "
        f"{results['navigate']['wall_s']:.2f} s wall.",
        f"- `press(button)`, open loop from the head camera's oven pose (no end-to-end layer yet), the cup put "
        f"in by hand, seeds 0..{press_seeds - 1}: {pressed}/{len(trials)} succeeded (the display changed); "
        f"then `wait(oven)` (heat time {heat:.0f} s): {sum(t['wait'] for t in trials)}/{len(trials)}, "
        f"popcorn in {sum(t['cooked'] for t in trials)}/{len(trials)}.",
        "",
        "| seed | press | ticks | wall s | pressed (truth) | wait ticks | cooked | failure |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for t in trials:
        lines.append(f"| {t['seed']} | {'ok' if t['press'] else 'no'} | {t['press_ticks']} | {t['press_wall_s']:.1f} | "
                     f"{t['pressed_truth']} | {t['wait_ticks']} | {t['cooked']} | {t['failure']} |")
    (out / f"{name}.md").write_text("\n".join(lines) + "\n")
    log(f"wrote {out / (name + '.md')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
