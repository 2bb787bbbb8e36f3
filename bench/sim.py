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
   (planes, clusters, templates, oven), separately, together and as ``SapienWorld.look()``,
   each against its baseline in the same run (see :func:`percept_cases`);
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


def _ms_or(samples) -> str:
    return f"{ms(samples):.1f} ms" if samples else "-"


def timed(fn, n, cpu: list | None = None):
    """Wall seconds of ``n`` calls; with ``cpu``, the process's CPU seconds of each call (all its
    threads: lavapipe renders on several) are appended to it."""
    out = []
    for _ in range(n):
        c = time.process_time()
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
        if cpu is not None:
            cpu.append(time.process_time() - c)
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

#: the last revision before the perception/rendering work of issue 4's accuracy and timing parts
BASELINE_REV = "0cc83c7^"


def old_perception(rev: str):
    """``sim/perception.py`` as it was at ``rev`` (imported under another name), or None."""
    import importlib.util
    import subprocess
    import tempfile

    try:
        text = subprocess.run(["git", "show", f"{rev}:sim/perception.py"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    path = Path(tempfile.mkdtemp()) / "perception_before.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("perception_before", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["perception_before"] = module  # (dataclasses look their module up)
    spec.loader.exec_module(module)
    return module


def percept_cases(env, reps: int, baseline_rev: str, log) -> dict:
    """Head percepts and gripper pictures, each design against its baseline, interleaved rep by
    rep so that the machine's other load hits both alike.

    Head (320x240 RGB-D, the robot at the counter looking at the oven as the oven skills do, and
    at the table from its place): render with every robot link (before) or with the links
    outside the view hidden (:func:`sim.env.agent.capture`, after); perception of ``baseline_rev``
    (before) and now (after); the whole ``SapienWorld.look()``. Gripper (the hand in front of the
    oven's button, as for a press): the 128x128 camera rendered then resized to 64x64 (before),
    and the native 64x64 camera on the same mount (``SapienWorld.hand_image(64)``, after), each
    also with and without the hiding."""
    import cv2

    from sim.env.agent import HAND_CAMERA, HAND_CAMERA_SMALL, HEAD_CAMERA
    from sim.perception import evaluation as pe
    from sim.perception import perceive
    from sim.robot.cameras import capture
    from sim.robot.kinematics import look_pose
    from sim.snapshot import stage_gripper
    from sim.world import SapienWorld

    u = env.unwrapped
    before = old_perception(baseline_rev)
    world = SapienWorld.around(env, seed=0)
    scene = pe.draw_scene(3)  # (for the robot's pose noise and torso height only)
    L = u.layout
    views = {"counter": [L.oven_xy[0], L.oven_xy[1], L.counter_size[2] + 0.15],
             "table": [L.table_center[0], L.table_center[1] - 0.12, L.table_size[2]]}

    def head_frame(cull: bool):
        from sim.perception import Frame

        obs, params = capture(u, HEAD_CAMERA, depth=True, cull=cull)
        return Frame(rgb=obs["rgb"][0].cpu().numpy(), depth=obs["depth"][0, ..., 0].cpu().numpy().astype(np.float32) / 1000,
                     intrinsic=params["intrinsic_cv"][0].cpu().numpy().astype(np.float64),
                     extrinsic=params["extrinsic_cv"][0].cpu().numpy().astype(np.float64))

    out: dict[str, list] = {k: [] for k in ("head_render_plain", "head_render_culled", "perception_before",
                                            "perception_new", "percept_before", "percept_after", "look")}
    cpu: dict[str, list] = {k: [] for k in ("percept_before", "percept_after", "hand64_from128_plain",
                                            "hand64_native_culled")}
    out["cpu"] = cpu
    for view, target in views.items():
        pe.place_robot(world, view, scene, target)
        head_frame(True)
        for _ in range(reps):
            for key, cull in (("head_render_plain", False), ("head_render_culled", True)):
                t = time.perf_counter()
                frame = head_frame(cull)
                out[key].append(time.perf_counter() - t)
            if before is not None:
                out["perception_before"] += timed(lambda f=frame: before.perceive(f, world.kitchen.surfaces, u.oven_geom), 1)
                out["percept_before"] += timed(lambda: before.perceive(head_frame(False), world.kitchen.surfaces,
                                                                      u.oven_geom), 1, cpu["percept_before"])
            out["perception_new"] += timed(lambda f=frame: perceive(f, world.kitchen.surfaces, u.oven_geom), 1)
            out["percept_after"] += timed(lambda: perceive(head_frame(True), world.kitchen.surfaces, u.oven_geom), 1,
                                          cpu["percept_after"])
            out["look"] += timed(world.look, 1)
    log(f"head render: {ms(out['head_render_plain']):.1f} ms every link, {ms(out['head_render_culled']):.1f} ms "
        f"links outside the view hidden; perception {ms(out['perception_before']) if before else float('nan'):.1f} ms "
        f"before, {ms(out['perception_new']):.1f} ms now; percept {ms(out['percept_before']) if before else float('nan'):.1f}"
        f" -> {ms(out['percept_after']):.1f} ms; SapienWorld.look() {ms(out['look']):.1f} ms")

    # the gripper in front of the button
    env.reset(seed=0)
    g = u.oven_geom
    button = u.oven_world_point(g.button_point())
    yaw = float(u.oven.pose.sp.rpy[2])
    front = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    stage_gripper(u, look_pose(button + front * 0.15, -front), base=L.places["counter"])
    world.robot.hand_image(64)

    def from128(cull):
        rgb = capture(u, HAND_CAMERA, cull=cull)[0]["rgb"][0].cpu().numpy()
        return cv2.resize(rgb, (64, 64), interpolation=cv2.INTER_AREA)

    cases = {
        "hand64_from128_plain": lambda: from128(False),
        "hand64_from128_culled": lambda: from128(True),
        "hand64_native_plain": lambda: capture(u, HAND_CAMERA_SMALL, cull=False)[0]["rgb"][0].cpu().numpy(),
        "hand64_native_culled": lambda: world.robot.hand_image(64),
        "hand128_plain": lambda: capture(u, HAND_CAMERA, cull=False)[0]["rgb"][0].cpu().numpy(),
        "hand128_culled": lambda: capture(u, HAND_CAMERA, cull=True)[0]["rgb"][0].cpu().numpy(),
    }
    for key in cases:
        out[key] = []
    same = bool((cases["hand64_native_plain"]() == cases["hand64_native_culled"]()).all())
    for _ in range(2 * reps):
        for key, fn in cases.items():
            out[key] += timed(fn, 1, cpu.get(key))
    out["hand_pictures_identical"] = same
    log("gripper 64x64: " + ", ".join(f"{k[7:]} {ms(v):.1f} ms" for k, v in out.items() if k.startswith("hand64")))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--press-seeds", type=int, default=None, help="seeds for the press trials (default 6, quick 2)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results"))
    ap.add_argument("--baseline-rev", default=BASELINE_REV,
                    help="git revision whose sim/perception.py is the 'before' perception (default %(default)s)")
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
    from sim.env.agent import HEAD_CAMERA
    from sim.world import SapienWorld

    torch.set_num_threads(1)
    results["machine"].update(sapien=sapien.__version__, mani_skill=__import__("mani_skill").__version__)

    # 1. creation (the first env in the process: shader compilation) and first render
    t = time.perf_counter()
    env = gym.make(sim.ENV_ID, obs_mode="none")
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

    # 4. percepts and 5. gripper images: before/after pairs measured interleaved in this run
    pc = percept_cases(env, reps, args.baseline_rev, log)
    results.update(pc)
    env.reset(seed=0)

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
        world.belief.memory = (world.belief.memory - {"on(cup,table)"}) | {"in(cup,oven)"}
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
        "",
        "## One percept and one gripper picture (issue 4's targets: <= 60 ms and <= 12 ms)",
        "",
        "Each pair measured interleaved in this run (medians over both head views, counter and table). "
        "Before: every robot link rendered, and the perception of " + f"`{args.baseline_rev}`" + ". After: the "
        "robot's links outside the camera's view hidden while it renders (`sim/robot/cameras.py` `capture`, exact: "
        + ("the pictures are identical" if pc["hand_pictures_identical"] else "PICTURES DIFFER") + "), and the "
        "current `sim/perception.py`.",
        "",
        "| what | before | after |",
        "| --- | --- | --- |",
        f"| head RGB-D render + capture (320x240) | {ms(pc['head_render_plain']):.1f} ms | {ms(pc['head_render_culled']):.1f} ms |",
        f"| perception on one frame (planes, clusters, oven, cavity) | {_ms_or(pc['perception_before'])} | {ms(pc['perception_new']):.1f} ms |",
        f"| **one percept** (render + perception) | {_ms_or(pc['percept_before'])} | **{ms(pc['percept_after']):.1f} ms** |",
        f"| -- its CPU time (all threads) | {_ms_or(pc['cpu']['percept_before'])} | {ms(pc['cpu']['percept_after']):.1f} ms |",
        f"| `SapienWorld.look()` (percept + memory + localiser) | | {ms(pc['look']):.1f} ms (p95 {p95(pc['look']):.1f}) |",
        f"| **gripper picture 64x64** (`hand_image(64)`: before the 128x128 camera shrunk, after the native 64x64 one) | {ms(pc['hand64_from128_plain']):.1f} ms | **{ms(pc['hand64_native_culled']):.1f} ms** |",
        f"| -- its CPU time (all threads) | {ms(pc['cpu']['hand64_from128_plain']):.1f} ms | {ms(pc['cpu']['hand64_native_culled']):.1f} ms |",
        f"| -- 64x64 from the 128x128 camera, links hidden | | {ms(pc['hand64_from128_culled']):.1f} ms |",
        f"| -- native 64x64 camera, every link rendered | | {ms(pc['hand64_native_plain']):.1f} ms |",
        f"| gripper picture 128x128 | {ms(pc['hand128_plain']):.1f} ms | {ms(pc['hand128_culled']):.1f} ms |",
        "",
        f"The machine was shared: the control step took {ms(step_s):.2f} ms here against 1.3-1.6 ms on a quiet "
        f"machine (shared/FACTS.md), so everything ran about {ms(step_s) / 1.45:.1f}x slower than it would alone; "
        "compare the columns, not the figures with other runs.",
        "",
        "### Where the time went, and what was tried (measured 2026-12-13)",
        "",
        "- `update_render` is ~0.04 ms; a picture's cost is `capture` + `get_obs` (lavapipe draws and the "
        "read-back). Rendering one camera is what SapienWorld did already (not every sensor).",
        "- A fixed ~20 ms per picture whatever its size (a 16x16 gripper picture cost 22 ms, 128x128 29 ms, "
        "with the load at ~1): vertex work. Fetch's visual meshes have ~125k triangles (base 30k, torso 22k, "
        "shoulder 25k), the kitchen ~7k. Hiding the links outside the camera's frustum (bounding spheres) while "
        "it renders cut a 64x64 gripper picture from 23 to 13 ms with the links under the head hidden and to "
        "~1 ms with the whole robot hidden; the head camera keeps 3 of 20 links, the gripper camera ~8.",
        "- Rendering at 128x128 and shrinking to 64x64 costs the 128x128 picture; a second, native 64x64 camera "
        "on the same mount (`hand_small`, following the main one's offsets) renders a quarter of the pixels "
        "(mean difference to the shrunk picture 1.3/255).",
        "- Perception (profiled): normals, plane histograms and connected components over the whole picture, "
        "then per-cluster work. The new steps (objects above a plane's floor-plan outline, the oven's contents, "
        "partly hidden objects) first cost more than the old total (a point-in-polygon test over every pixel "
        "and hull vertex alone ~1/3); a raster of the outline, per-cluster crops, the oven's own cluster "
        "skipped early, one normal map shared by every step, a cached pixel grid and no cavity search behind "
        "a shut door brought it below the old version's time. float32 points bought nothing measurable.",
        "- A 240x180 head camera: 38/40 scenes right against 40/40 at 320x240 (the pen on the counter, ~1.2 m "
        "away, is 2-3 pixels wide): kept 320x240.",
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
