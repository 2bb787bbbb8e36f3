"""Navigation benchmark in the 2D world (run by hand; not the SAPIEN kitchen).

    .venv/bin/python bench/navigation.py               # 100 pairs: bench/results/navigation.md, .json, _map.png
    .venv/bin/python bench/navigation.py --pairs 10    # a quick look (writes navigation_quick.*)

1. Prior exploration: GMapping-style SLAM (10 particles) drives an operator's route through the
   two-room flat, steering by its own estimate; the map is scored against the true floor plan
   and its quadtrees' memory compared with plain grids of the same cells.
2. Global localisation on that map: 10 uniform priors, the robot turning in place.
3. Navigation on that map: 100 random start/goal pairs, start in one room and goal in the other,
   each run twice: with the flat as mapped, and with unmapped obstacles (a chair set on the
   planned path, and a person who either stands in the doorway for 3-8 s and then walks off, or
   walks across the robot's way). The localiser starts from a Gaussian prior (10 cm, 6 deg)
   around the true start. Each run is the ``navigate(P)`` skill ticked with the world, at 10 Hz.

A run succeeds when the skill returns SUCCESS with no contact. Errors are of the true final pose
against the goal; localisation error is the estimate against the true pose at every step;
compute is the time of the navigator's step (localiser, planner slice, VFH*, docking), without
the 2D world's own simulation: its thread's CPU time, and its wall time, which on a shared
machine also counts the time other processes held the cores.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kejia_bt.navigation.astar import CostParams, PlanningGrid, plan  # noqa: E402
from kejia_bt.navigation.exploration import explore, two_room_route  # noqa: E402
from kejia_bt.navigation.flat import FlatWorld  # noqa: E402
from kejia_bt.navigation.floorplan import two_room_flat  # noqa: E402
from kejia_bt.navigation.geometry import Pose2D, wrap  # noqa: E402
from kejia_bt.navigation.mcl import MonteCarloLocaliser  # noqa: E402
from kejia_bt.navigation.occupancy import MapGeometry, OccupancyMap, map_error  # noqa: E402
from kejia_bt.navigation.slam import GMapping  # noqa: E402
from kejia_bt.navigation.world2d import Obstacle, World2D, box, circle  # noqa: E402
from kejia_bt.skills.base import SkillStatus  # noqa: E402

RESULTS = ROOT / "bench" / "results"
PLAN = two_room_flat()
DOOR = (5.0, 2.45)


def pct(values, q):
    return float(np.percentile(values, q)) if len(values) else math.nan


# -- 1. mapping ----------------------------------------------------------------------------------
def build_map(particles: int, seed: int) -> tuple[OccupancyMap, dict, list]:
    start = PLAN.places["kitchen"]
    world = World2D(PLAN, start, seed=seed)
    slam = GMapping(MapGeometry.around(PLAN, 0.05), start, particles=particles, match_beams=60, seed=seed)
    t = time.perf_counter()
    ex = explore(world, slam, two_room_route())
    wall = time.perf_counter() - t
    raw = ex.map
    final = raw.thresholded()
    truth = OccupancyMap.from_floorplan(PLAN, 0.05)
    err = map_error(final, PLAN)
    info = {
        "particles": particles,
        "route_driven": ex.reached,
        "world_time_s": round(ex.time, 1),
        "updates": ex.updates,
        "resamples": ex.resamples,
        "contacts": world.collisions,
        "compute_s": round(ex.compute_s, 2),
        "wall_s": round(wall, 2),
        "ms_per_update": round(1000 * ex.compute_s / max(ex.updates, 1), 1),
        "trajectory_rms_cm": round(100 * ex.trajectory_error["rms_m"], 2),
        "trajectory_rms_deg": round(ex.trajectory_error["rms_deg"], 3),
        "map_error": {k: round(v, 4) for k, v in err.items()},
        "cells": raw.shape[0] * raw.shape[1],
        "resolution_m": raw.resolution,
        "memory_bytes": {
            "slam_map_quadtrees": raw.nbytes,
            "slam_map_leaves": [len(raw.tree), len(raw.hits)],
            "thresholded_map_quadtrees": final.nbytes,
            "same_cells_as_grids": raw.grid_nbytes,
            "same_cells_logodds_grid_only": raw.shape[0] * raw.shape[1],
            "true_map_quadtrees": truth.nbytes,
            "all_particles_quadtrees": ex.memory["quadtrees"],
            "all_particles_as_grids": ex.memory["grids"],
        },
    }
    trail = [(p.x, p.y) for p in ex.trail]
    return final, info, trail


# -- 2. global localisation -----------------------------------------------------------------------
def global_localisation(m: OccupancyMap, trials: int, rng: np.random.Generator) -> dict:
    times, ok = [], 0
    for k in range(trials):
        start = free_pose(rng, "kitchen" if k % 2 == 0 else "bedroom")
        world = World2D(PLAN, start, seed=100 + k)
        mcl = MonteCarloLocaliser(m, seed=100 + k)
        mcl.reset_uniform()
        for _ in range(200):
            world.set_velocity(0.0, 0.6)
            mcl.update(world.odometry(), world.laser_scan())
            e = mcl.estimate(world.odometry())
            if math.hypot(e.x - world.pose.x, e.y - world.pose.y) < 0.05 and abs(wrap(e.theta - world.pose.theta)) < math.radians(2) and mcl.converged():
                ok += 1
                times.append(world.time)
                break
            world.step()
    return {"trials": trials, "localised_within_20s": ok, "median_time_s": round(pct(times, 50), 1), "max_time_s": round(max(times), 1) if times else None}


# -- 3. navigation ---------------------------------------------------------------------------------
def free_pose(rng: np.random.Generator, room: str, clearance: float = 0.45) -> Pose2D:
    r = PLAN.regions[room]
    while True:
        x, y = rng.uniform(r.x0 + 0.3, r.x1 - 0.3), rng.uniform(r.y0 + 0.3, r.y1 - 0.3)
        if PLAN.clearance(x, y) > clearance and math.hypot(x - DOOR[0], y - DOOR[1]) > 0.9:
            return Pose2D(x, y, rng.uniform(-math.pi, math.pi))


def unmapped_obstacles(start: Pose2D, goal: Pose2D, k: int, rng: np.random.Generator) -> list[Obstacle]:
    """A chair on the planned path (leaving a way round at least 0.85 m wide) and a person."""
    truth = OccupancyMap.from_floorplan(PLAN, 0.05)
    g = PlanningGrid.from_map(truth)
    path = plan(g, g.cell(start.x, start.y), g.cell(goal.x, goal.y))
    assert path is not None
    cells = path.cells
    chair = None
    for _ in range(50):
        c = cells[int(rng.uniform(0.25, 0.75) * (len(cells) - 1))]
        x, y = g.geometry.centre(*c) + rng.normal(0, 0.08, 2)
        far = min(math.hypot(x - start.x, y - start.y), math.hypot(x - goal.x, y - goal.y)) > 1.0
        if not far or abs(x - DOOR[0]) < 0.8 or PLAN.clearance(x, y) < 0.3:
            continue
        cand = box(x, y, 0.45, 0.45)
        wide = PlanningGrid.from_blocked(
            PLAN.with_obstacles([cand]).rasterise(0.05, truth.geometry.origin, truth.geometry.shape), truth.geometry,
            CostParams(robot_radius=0.43, lethal_margin=0.0), 0.1)
        if plan(wide, wide.cell(start.x, start.y), wide.cell(goal.x, goal.y)) is not None:
            chair = cand
            break
    out = [Obstacle(chair)] if chair is not None else []
    if k % 2 == 0:  # stands in the doorway, then walks off to a corner away from start and goal
        corners = [(5.6, 0.7), (4.4, 4.6), (5.7, 4.6), (4.3, 1.0)]
        corners.sort(key=lambda p: -min(math.hypot(p[0] - start.x, p[1] - start.y), math.hypot(p[0] - goal.x, p[1] - goal.y)))
        out.append(Obstacle(circle(*DOOR), route=[corners[0]], speed=0.6, start=float(rng.uniform(3.0, 8.0))))
    else:  # walks across the way, 1.5 m either side of a point on the path
        c = cells[int(rng.uniform(0.3, 0.7) * (len(cells) - 1))]
        x, y = g.geometry.centre(*c)
        a = rng.uniform(0, math.pi)
        p0 = (x - 1.5 * math.cos(a), y - 1.5 * math.sin(a))
        p1 = (x + 1.5 * math.cos(a), y + 1.5 * math.sin(a))
        ends = [p for p in (p0, p1)]
        if all(PLAN.clearance(*p) > 0.3 and PLAN.inside(*p) for p in ends) and PLAN.region_of(*p0) == PLAN.region_of(*p1):
            out.append(Obstacle(circle(*p0), route=[p1], speed=0.5, start=float(rng.uniform(1.0, 4.0))))
    return out


def make_pairs(rng: np.random.Generator, n: int) -> list[tuple[Pose2D, Pose2D]]:
    """Start in one room, goal in the other, alternating."""
    pairs = []
    for k in range(n):
        a, b = ("kitchen", "bedroom") if k % 2 == 0 else ("bedroom", "kitchen")
        pairs.append((free_pose(rng, a), free_pose(rng, b)))
    return pairs


def run_pair(m: OccupancyMap, start: Pose2D, goal: Pose2D, obstacles: list[Obstacle], seed: int, keep_trail: bool = False) -> dict:
    world = FlatWorld(PLAN, start, map=m, obstacles=obstacles, seed=seed)
    world.places["goal"] = goal
    skill = world.skill("navigate(goal)")
    skill.start("navigate(goal)")
    loc_sq, head_sq, trail = [], [], []
    status = SkillStatus.RUNNING
    for _ in range(3000):
        status = skill.step()
        e, p = world.navigator.pose, world.sim.pose
        loc_sq.append((e.x - p.x) ** 2 + (e.y - p.y) ** 2)
        head_sq.append(wrap(e.theta - p.theta) ** 2)
        if keep_trail:
            trail.append((p.x, p.y))
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    p = world.sim.pose
    ok = status is SkillStatus.SUCCESS and world.sim.collisions == 0
    return {
        "success": ok,
        "status": status.value,
        "failure": skill.failure,
        "contacts": world.sim.collisions,
        "pos_err_cm": 100 * math.hypot(p.x - goal.x, p.y - goal.y),
        "head_err_deg": math.degrees(abs(wrap(p.theta - goal.theta))),
        "time_s": world.time,
        "path_m": world.sim.travelled,
        "plans": world.navigator.plans,
        "loc_sq": loc_sq,
        "head_sq": head_sq,
        "step_ms": [1000 * t for t in world.navigator.step_times],
        "step_cpu_ms": [1000 * t for t in world.navigator.step_cpu_times],
        "obstacles": len(obstacles),
        "trail": trail,
    }


def summarise(runs: list[dict]) -> dict:
    ok = [r for r in runs if r["success"]]
    loc = np.concatenate([r["loc_sq"] for r in runs])
    head = np.concatenate([r["head_sq"] for r in runs])
    steps = np.concatenate([r["step_ms"] for r in runs])
    cpu = np.concatenate([r["step_cpu_ms"] for r in runs])
    pos = [r["pos_err_cm"] for r in ok]
    hd = [r["head_err_deg"] for r in ok]
    t = [r["time_s"] for r in ok]
    return {
        "runs": len(runs),
        "success_rate": len(ok) / len(runs),
        "failures": [r["failure"] or r["status"] for r in runs if not r["success"]],
        "contacts": int(sum(r["contacts"] for r in runs)),
        "final_position_cm": {"median": pct(pos, 50), "p95": pct(pos, 95), "max": max(pos) if pos else math.nan},
        "final_heading_deg": {"median": pct(hd, 50), "p95": pct(hd, 95), "max": max(hd) if hd else math.nan},
        "localisation_rms_cm": 100 * float(np.sqrt(loc.mean())),
        "localisation_rms_deg": float(np.degrees(np.sqrt(head.mean()))),
        "time_to_goal_s": {"median": pct(t, 50), "p95": pct(t, 95)},
        "compute_ms_per_step": {"median": pct(steps, 50), "p95": pct(steps, 95), "p99": pct(steps, 99), "max": float(steps.max()),
                                "share_over_5ms": float((steps > 5.0).mean()), "steps": int(len(steps))},
        "cpu_ms_per_step": {"median": pct(cpu, 50), "p95": pct(cpu, 95), "p99": pct(cpu, 99), "max": float(cpu.max()),
                            "share_over_5ms": float((cpu > 5.0).mean())},
        "replans_per_run": float(np.mean([r["plans"] - 1 for r in runs])),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=100)
    ap.add_argument("--particles", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    stem = "navigation" if args.pairs >= 100 else "navigation_quick"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    t0 = time.perf_counter()

    print("mapping ...", flush=True)
    m, mapping, map_trail = build_map(args.particles, args.seed)
    print(json.dumps(mapping, indent=1), flush=True)
    print("global localisation ...", flush=True)
    glob = global_localisation(m, 10, np.random.default_rng(args.seed + 7))
    print(glob, flush=True)

    pairs = make_pairs(rng, args.pairs)
    conditions: dict[str, list[dict]] = {"as mapped": [], "unmapped obstacles": []}
    example = None
    for k, (start, goal) in enumerate(pairs):
        conditions["as mapped"].append(run_pair(m, start, goal, [], seed=1000 + k))
        obst = unmapped_obstacles(start, goal, k, np.random.default_rng(1000 * args.seed + k))
        r = run_pair(m, start, goal, obst, seed=2000 + k, keep_trail=example is None)
        if example is None and r["success"] and len(obst) == 2:
            example = (r["trail"], obst)
        conditions["unmapped obstacles"].append(r)
        if (k + 1) % 10 == 0:
            done = [x["success"] for c in conditions.values() for x in c]
            print(f"  {k + 1} pairs: {sum(done)}/{len(done)} succeeded, {time.perf_counter() - t0:.0f} s", flush=True)

    summary = {name: summarise(runs) for name, runs in conditions.items()}
    allruns = [r for runs in conditions.values() for r in runs]
    summary["all"] = summarise(allruns)
    wall = time.perf_counter() - t0

    RESULTS.mkdir(parents=True, exist_ok=True)
    png = RESULTS / f"{stem}_map.png"
    trails = [np.array(map_trail)]
    if example is not None:
        trails.append(np.array(example[0]))
    m.save_png(png, trails, scale=3)
    record = {
        "what": "2D-world navigation benchmark (kejia_bt.navigation in World2D; NOT the SAPIEN kitchen)",
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, load average {load:.1f} at start",
        "command": f".venv/bin/python bench/navigation.py --pairs {args.pairs} --particles {args.particles} --seed {args.seed}",
        "wall_s": round(wall, 1),
        "mapping": mapping,
        "global_localisation": glob,
        "navigation": summary,
        "runs": {name: [{k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items() if k not in ("loc_sq", "head_sq", "step_ms", "step_cpu_ms", "trail")}
                        for r in runs] for name, runs in conditions.items()},
    }
    (RESULTS / f"{stem}.json").write_text(json.dumps(record, indent=1) + "\n")
    md = render(record, png.name)
    (RESULTS / f"{stem}.md").write_text(md)
    print(md)


def render(rec: dict, png: str) -> str:
    mp, nav, g = rec["mapping"], rec["navigation"], rec["global_localisation"]
    mem = mp["memory_bytes"]
    me = mp["map_error"]
    lines = [
        "# Navigation benchmark (2D world)",
        "",
        "**These are figures of the 2D world** (`kejia_bt.navigation.world2d`: ray-cast laser, noisy odometry, "
        "a differential drive), **not of the SAPIEN kitchen**; the SAPIEN integration is still to come.",
        "",
        f"`{rec['command']}` on {rec['date']}, {rec['machine']}; {rec['wall_s']:.0f} s in all.",
        "",
        "## Map from the prior exploration (GMapping-style RBPF, quadtree maps)",
        "",
        f"{mp['particles']} particles drove the operator's route ({mp['world_time_s']} s of world time, {mp['updates']} updates, "
        f"{mp['resamples']} resamplings, {mp['contacts']} contacts), {mp['ms_per_update']} ms per update. "
        f"Best particle's trajectory against the truth: {mp['trajectory_rms_cm']} cm, {mp['trajectory_rms_deg']} deg RMS.",
        "",
        "| map error against the true floor plan | |",
        "|---|---|",
        f"| occupied cells' hit points from the true surfaces: mean / p95 | {100 * me['surface_mean_m']:.2f} cm / {100 * me['surface_p95_m']:.2f} cm |",
        f"| visible true surface cells with no occupied cell within one cell | {100 * me['missing_surface']:.1f} % |",
        f"| known cells labelled wrong by more than one cell | {100 * me['mislabelled']:.2f} % |",
        f"| free floor the map knows (coverage) | {100 * me['coverage']:.1f} % |",
        "",
        f"| memory, {mp['cells']} cells of {100 * mp['resolution_m']:.0f} cm | bytes |",
        "|---|---|",
        f"| SLAM map as quadtrees (log-odds int8 + mean hit points int16; {mem['slam_map_leaves'][0]} + {mem['slam_map_leaves'][1]} leaves) | {mem['slam_map_quadtrees']} |",
        f"| the same cells as plain grids (int8 + int16) | {mem['same_cells_as_grids']} |",
        f"| the log-odds grid alone (int8) | {mem['same_cells_logodds_grid_only']} |",
        f"| thresholded map (what localisation and A* read) as quadtrees | {mem['thresholded_map_quadtrees']} |",
        f"| the true map as quadtrees | {mem['true_map_quadtrees']} |",
        f"| all {mp['particles']} particles' maps at the end, quadtrees / grids | {mem['all_particles_quadtrees']} / {mem['all_particles_as_grids']} |",
        "",
        f"## Global localisation on that map\n\nUniform prior, turning in place: {g['localised_within_20s']}/{g['trials']} within 5 cm and 2 deg "
        f"(median {g['median_time_s']} s, slowest {g['max_time_s']} s).",
        "",
        "## Navigation: random start/goal pairs across the two rooms",
        "",
        "| | as mapped | unmapped obstacles | target |",
        "|---|---|---|---|",
    ]
    a, b = nav["as mapped"], nav["unmapped obstacles"]

    def row(name, key, sub=None, fmt="{:.2f}", target=""):
        va = a[key] if sub is None else a[key][sub]
        vb = b[key] if sub is None else b[key][sub]
        lines.append(f"| {name} | {fmt.format(va)} | {fmt.format(vb)} | {target} |")

    row("runs", "runs", fmt="{}")
    row("success (SUCCESS, no contact)", "success_rate", fmt="{:.0%}", target=">= 98 %")
    row("contacts", "contacts", fmt="{}")
    row("final position error, median (cm)", "final_position_cm", "median", target="<= 2 cm")
    row("final position error, p95 (cm)", "final_position_cm", "p95")
    row("final heading error, median (deg)", "final_heading_deg", "median", target="<= 2 deg")
    row("final heading error, p95 (deg)", "final_heading_deg", "p95")
    row("localisation RMS, every step (cm)", "localisation_rms_cm", target="<= 3 cm")
    row("localisation RMS, heading (deg)", "localisation_rms_deg")
    row("time to goal, median (s)", "time_to_goal_s", "median", fmt="{:.1f}")
    row("time to goal, p95 (s)", "time_to_goal_s", "p95", fmt="{:.1f}")
    row("compute per control step, CPU, median (ms)", "cpu_ms_per_step", "median", target="<= 5 ms")
    row("compute per control step, CPU, p95 (ms)", "cpu_ms_per_step", "p95")
    row("compute per control step, CPU, p99 (ms)", "cpu_ms_per_step", "p99")
    row("compute per control step, CPU, max (ms)", "cpu_ms_per_step", "max", fmt="{:.1f}")
    row("steps over 5 ms of CPU", "cpu_ms_per_step", "share_over_5ms", fmt="{:.1%}")
    row("compute per control step, wall, median (ms)", "compute_ms_per_step", "median")
    row("compute per control step, wall, p95 (ms)", "compute_ms_per_step", "p95")
    row("compute per control step, wall, max (ms)", "compute_ms_per_step", "max", fmt="{:.1f}")
    row("replans per run", "replans_per_run")
    fails = a["failures"] + b["failures"]
    lines += ["", "Failures: " + ("; ".join(fails) if fails else "none") + ".", "",
              f"![map]({png}) The SLAM map (thresholded), the exploration route (red) and one run with unmapped obstacles (blue).", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
