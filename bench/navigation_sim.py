"""Navigation benchmark in the SAPIEN kitchen (run by hand).

    .venv/bin/python bench/navigation_sim.py               # 100 pairs: bench/results/navigation_sim.md, .json, _trail.png
    .venv/bin/python bench/navigation_sim.py --pairs 6     # a quick look (writes navigation_sim_quick.*)

The map is the prior exploration's (``sim.navigation.kitchen_map``: GMapping-style SLAM from the
PhysX laser and noisy odometry; its figures are quoted from the map's own record). Each pair is a
random start in one room and a random goal pose in the other (alternating), both at least 0.5 m
from the true obstacles; the robot is put at the start without being told (the localiser starts
from a uniform prior over the map: global localisation), then the ``navigate`` skill of the
SapienWorld is ticked with the world at 20 Hz until it returns. Pairs alternate between two
conditions: *as mapped* (nothing that is not on the map) and *with the person* (a kinematic
0.4 m x 1.7 m cylinder the map does not show): on even pairs of that condition the person stands
in the doorway and walks off to a corner away from start and goal after 3-8 s; on odd ones the
person stands on the robot's planned path (leaving a way round).

A run succeeds when the skill returns SUCCESS with no contact (PhysX contacts between the robot
and anything but the floor, read every control step). Errors are of the true final pose
(the base joints) against the goal; localisation error is the localised pose against the true
one at every control step from the first step at which the robot itself considers itself
localised (the particles' spread under 10 cm and 5 deg and the navigator not relocalising; no
truth asked): before that it is still searching, and that time is reported as the time to
localise. A filter that settles on a wrong pose counts with its whole error. Compute per control
step is the navigator's step (localiser, planner slice, VFH*, docking) in its thread's CPU time,
without the physics step and without the laser's PhysX ray casting (both measured apart).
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
from kejia_bt.navigation.navigator import NavState  # noqa: E402
from kejia_bt.skills.base import SkillStatus  # noqa: E402

RESULTS = ROOT / "bench" / "results"


def pct(values, q):
    return float(np.percentile(values, q)) if len(values) else math.nan


def make_pairs(N, layout, rng, n):
    pairs = []
    for k in range(n):
        a, b = ("kitchen", "bedroom") if k % 2 == 0 else ("bedroom", "kitchen")
        pairs.append((N.free_pose(layout, rng, a), N.free_pose(layout, rng, b)))
    return pairs


def person_for(N, nav, layout, start, goal, k, rng):
    """The person of pair ``k`` (with-person condition): in the doorway, or on the planned path."""
    dx, dy = N.doorway(layout)

    def in_the_doorway():  # then off to the corner farthest from both start and goal
        x1, (y0, y1) = layout.room_x[1], layout.room_y
        corners = [(x1 - 0.5, y1 - 0.5), (x1 - 0.5, y0 + 1.2), (x1 + 0.5, y1 - 0.5), (x1 + 0.5, y0 + 0.5)]
        corners.sort(key=lambda p: -min(math.hypot(p[0] - start.x, p[1] - start.y), math.hypot(p[0] - goal.x, p[1] - goal.y)))
        cx, cy = corners[0]
        side = -1 if cx < dx else 1
        return N.WalkingPerson((dx, dy), route=[(dx + side * 0.6, dy), (cx, cy)], speed=0.6,
                               leave=float(rng.uniform(3.0, 8.0))), "doorway"

    if (k // 2) % 2 == 0:
        return in_the_doorway()
    g = nav.navigator.static_grid
    path = plan(g, g.cell(start.x, start.y), g.cell(goal.x, goal.y))
    plan_ = N.footprint_plan(layout)
    if path is not None:
        cells = path.cells
        for _ in range(60):
            c = cells[int(rng.uniform(0.25, 0.75) * (len(cells) - 1))]
            x, y = g.geometry.centre(*c) + rng.normal(0, 0.08, 2)
            if min(math.hypot(x - start.x, y - start.y), math.hypot(x - goal.x, y - goal.y)) < 1.0:
                continue
            if math.hypot(x - dx, y - dy) < 1.0 or plan_.clearance(x, y) < 0.3:
                continue
            a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
            disc = np.column_stack((x + 0.2 * np.cos(a), y + 0.2 * np.sin(a)))
            wide = PlanningGrid.from_map(nav.map, CostParams(robot_radius=0.43, lethal_margin=0.0), 0.1, nav.keepout, disc)
            if plan(wide, wide.cell(start.x, start.y), wide.cell(goal.x, goal.y)) is not None:
                return N.WalkingPerson((float(x), float(y))), "on the path"
    return in_the_doorway()  # no spot on the path leaves a way round


def contacts(world, robot_entities) -> set[str]:
    out = set()
    for c in world.env.scene.px.get_contacts():
        a, b = c.bodies[0].entity, c.bodies[1].entity
        if (a in robot_entities) != (b in robot_entities):
            other = b if a in robot_entities else a
            if "ground" not in other.name and any(p.separation < 0.0 for p in c.points):
                out.add(other.name.replace("scene-0_", ""))
    return out


def run_pair(N, world, start, goal, person, time_limit=150.0, keep_trail=False, odometry_seed=0) -> dict:
    N.teleport(world, start)
    world.robot.reset_odometry(odometry_seed)  # each pair replayable on its own (--only K)
    world.env.place_person()
    nav = world.renavigate(initial_guess=None)
    world.places["goal"] = goal
    robot = {link._objs[0].entity for link in world.env.agent.robot.get_links()}
    skill = world.skill("navigate(goal)")
    skill.start("navigate(goal)")
    true, est, pp, touched = [], [], [], set()
    physics_ms = []
    status = SkillStatus.RUNNING
    n0 = len(nav.navigator.step_cpu_times)
    t0 = world.time
    localised = None
    while world.time - t0 < time_limit:
        if person is not None:
            pp.append(person.tick(world))
        status = skill.step()
        p, e = world.robot.true_base_pose(), nav.navigator.pose
        true.append((p.x, p.y, p.theta))
        est.append((e.x, e.y, e.theta))
        if localised is None and nav.localiser.converged() and nav.navigator.state is not NavState.RELOCALISING:
            localised = len(true) - 1  # the robot believes it is localised (the truth is not asked)
        if status is not SkillStatus.RUNNING:
            break
        c = time.perf_counter()
        world.step()
        physics_ms.append(1000 * (time.perf_counter() - c))
        touched |= contacts(world, robot)
    else:
        skill.stop()
    nv = nav.navigator
    cpu = np.array(nv.step_cpu_times[n0:]) * 1000
    sensor = np.array(nv.sensor_cpu_times[n0:]) * 1000
    t, e = np.array(true), np.array(est)
    after = slice(localised, None) if localised is not None else slice(len(t), None)
    dxy = np.hypot(*(t[after, :2] - e[after, :2]).T)
    dth = np.abs(np.angle(np.exp(1j * (t[after, 2] - e[after, 2]))))
    fx, fy, fth = t[-1]
    ok = status is SkillStatus.SUCCESS and not touched
    return {
        "success": bool(ok),
        "status": status.value,
        "failure": skill.failure,
        "contacts": sorted(touched),
        "pos_err_cm": 100 * math.hypot(fx - goal.x, fy - goal.y),
        "head_err_deg": math.degrees(abs(float(np.angle(np.exp(1j * (fth - goal.theta)))))),
        "time_s": world.time - t0,
        "localise_s": localised * world.dt if localised is not None else None,
        "plans": nv.plans,
        "loc_rms_cm": 100 * math.sqrt(float((dxy**2).mean())) if len(dxy) else None,
        "loc_max_cm": 100 * float(dxy.max()) if len(dxy) else None,
        "loc_sq": (dxy**2).tolist(),
        "head_sq": (dth**2).tolist(),
        "nav_cpu_ms": (cpu - sensor).tolist(),
        "nav_cpu_localised_ms": (cpu - sensor)[localised:].tolist() if localised is not None else [],
        "laser_cpu_ms": sensor.tolist(),
        "physics_ms": physics_ms,
        "trail": (t[:, :2].tolist(), e[:, :2].tolist(), [q for q in pp if q is not None]) if keep_trail else None,
    }


def summarise(runs: list[dict]) -> dict:
    ok = [r for r in runs if r["success"]]
    loc = np.concatenate([r["loc_sq"] for r in runs]) if runs else np.array([])
    head = np.concatenate([r["head_sq"] for r in runs]) if runs else np.array([])
    cpu = np.concatenate([r["nav_cpu_ms"] for r in runs]) if runs else np.array([])
    laser = np.concatenate([r["laser_cpu_ms"] for r in runs]) if runs else np.array([])
    cpu_loc = np.concatenate([r["nav_cpu_localised_ms"] for r in runs]) if runs else np.array([])
    phys = np.concatenate([r["physics_ms"] for r in runs]) if runs else np.array([])
    pos = [r["pos_err_cm"] for r in ok]
    hd = [r["head_err_deg"] for r in ok]
    tt = [r["time_s"] for r in ok]
    tl = [r["localise_s"] for r in runs if r["localise_s"] is not None]
    return {
        "runs": len(runs),
        "successes": len(ok),
        "success_rate": len(ok) / max(len(runs), 1),
        "runs_with_contact": sum(1 for r in runs if r["contacts"]),
        "pos_err_cm_median": pct(pos, 50), "pos_err_cm_p95": pct(pos, 95), "pos_err_cm_max": max(pos) if pos else math.nan,
        "head_err_deg_median": pct(hd, 50), "head_err_deg_p95": pct(hd, 95),
        "loc_rms_cm": 100 * math.sqrt(float(loc.mean())) if len(loc) else math.nan,
        "loc_p95_cm": 100 * math.sqrt(pct(loc, 95)) if len(loc) else math.nan,
        "loc_rms_deg": math.degrees(math.sqrt(float(head.mean()))) if len(head) else math.nan,
        "run_loc_rms_cm_median": pct([r["loc_rms_cm"] for r in runs if r["loc_rms_cm"] is not None], 50),
        "run_loc_max_cm": max([r["loc_max_cm"] for r in runs if r["loc_max_cm"] is not None], default=math.nan),
        "localise_s_median": pct(tl, 50), "localise_s_max": max(tl) if tl else math.nan,
        "time_s_median": pct(tt, 50), "time_s_p95": pct(tt, 95),
        "nav_cpu_ms_median": pct(cpu, 50), "nav_cpu_ms_p95": pct(cpu, 95), "nav_cpu_ms_p99": pct(cpu, 99),
        "nav_cpu_ms_max": float(cpu.max()) if len(cpu) else math.nan,
        "steps_over_5ms": float((cpu > 5.0).mean()) if len(cpu) else math.nan,
        "nav_cpu_localised_ms_median": pct(cpu_loc, 50), "nav_cpu_localised_ms_p95": pct(cpu_loc, 95),
        "nav_cpu_localised_ms_p99": pct(cpu_loc, 99), "steps_over_5ms_localised": float((cpu_loc > 5.0).mean()) if len(cpu_loc) else math.nan,
        "laser_cpu_ms_median": pct(laser, 50),
        "physics_ms_median": pct(phys, 50),
        "plans_per_run": float(np.mean([r["plans"] for r in runs])) if runs else math.nan,
        "steps": int(len(cpu)),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=150.0, help="world seconds per run")
    ap.add_argument("--only", type=int, nargs="*", help="replay these pairs only (prints, writes nothing)")
    args = ap.parse_args()
    import sim.navigation as N
    from sim.world import SapienWorld

    load0 = os.getloadavg()
    t_start = time.perf_counter()
    world = SapienWorld(seed=args.seed)
    layout = world.env.layout
    nav = world.navigation
    rng = np.random.default_rng(args.seed)
    pairs = make_pairs(N, layout, rng, args.pairs)
    runs = {"as mapped": [], "with the person": []}
    trail_run = None
    for k, (start, goal) in enumerate(pairs):
        if args.only is not None and k not in args.only:
            continue
        cond = "as mapped" if k % 2 == 0 else "with the person"
        prng = np.random.default_rng([args.seed, k])
        person, kind = (None, "") if cond == "as mapped" else person_for(N, nav, layout, start, goal, k, prng)
        keep = trail_run is None and kind == "doorway"
        r = run_pair(N, world, start, goal, person, args.time_limit, keep_trail=keep, odometry_seed=1000 * args.seed + k)
        r.update(pair=k, condition=cond, person=kind, start=[start.x, start.y, start.theta], goal=[goal.x, goal.y, goal.theta])
        runs[cond].append(r)
        if keep:
            trail_run = (r, goal)
        print(f"{k:3d} {cond:16s} {kind:12s} {r['status']:8s} {r['pos_err_cm']:5.2f} cm {r['head_err_deg']:5.2f} deg "
              f"{r['time_s']:5.1f} s  localised after {r['localise_s']} s, then {r['loc_rms_cm']:.1f} cm RMS, "
              f"{r['loc_max_cm']:.1f} max  {r['failure'][:90]} {r['contacts'] or ''}", flush=True)
        nav = world.navigation
    wall = time.perf_counter() - t_start
    if args.only is not None:
        return 0
    summary = {cond: summarise(rs) for cond, rs in runs.items()}
    summary["all"] = summarise(runs["as mapped"] + runs["with the person"])
    quick = args.pairs < 100
    stem = "navigation_sim_quick" if quick else "navigation_sim"
    _, map_info = N.kitchen_map(layout)
    failures = [{k: r[k] for k in ("pair", "condition", "person", "status", "failure", "contacts", "pos_err_cm", "start", "goal")}
                for rs in runs.values() for r in rs if not r["success"]]
    out = {
        "command": f".venv/bin/python bench/navigation_sim.py --pairs {args.pairs} --seed {args.seed}",
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "load_average_start": [round(v, 2) for v in load0],
        "load_average_end": [round(v, 2) for v in os.getloadavg()],
        "wall_s": round(wall, 1),
        "pairs": args.pairs,
        "map": map_info,
        "summary": summary,
        "failures": failures,
        "runs": [{k: v for k, v in r.items() if k not in ("loc_sq", "head_sq", "nav_cpu_ms", "nav_cpu_localised_ms", "laser_cpu_ms",
                                                          "physics_ms", "trail")}
                 for rs in runs.values() for r in rs],
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{stem}.json").write_text(json.dumps(out, indent=1, default=float) + "\n")
    if trail_run is not None:
        import cv2

        r, goal = trail_run
        true_xy, est_xy, person_xy = r["trail"]
        img = N.trail_image(nav.map, true_xy, est_xy, person_xy, goal,
                            title=f"pair {r['pair']}: {r['status']}, {r['time_s']:.1f} s, {r['pos_err_cm']:.1f} cm, "
                                  f"{r['head_err_deg']:.1f} deg")
        cv2.imwrite(str(RESULTS / f"{stem}_trail.png"), img)
    (RESULTS / f"{stem}.md").write_text(report(out))
    print(report(out))
    return 0


def report(out: dict) -> str:
    s = out["summary"]
    m = out["map"]
    e, mem = m.get("map_error", {}), m.get("memory_bytes", {})
    a, b = s["as mapped"], s["with the person"]

    def row(name, key, fmt="{:.2f}", target=""):
        return f"| {name} | {fmt.format(a[key])} | {fmt.format(b[key])} | {fmt.format(s['all'][key])} | {target} |"

    lines = [
        "# Navigation benchmark in the SAPIEN kitchen",
        "",
        f"`{out['command']}` on {out['date']}, {out['machine']}, load average {out['load_average_start'][0]:.1f} at start "
        f"and {out['load_average_end'][0]:.1f} at the end (the cores are shared with other jobs); {out['wall_s']:.0f} s in all.",
        "",
        f"{out['pairs']} random start/goal pairs, start in one room and goal in the other (alternating), the robot not told "
        "where it starts (uniform prior: global localisation), the `navigate` skill of `SapienWorld` ticked at 20 Hz; "
        "pairs alternate between the flat as mapped and the flat with a person the map does not show (in the doorway, "
        "walking off after 3-8 s, or standing on the planned path). Success: SUCCESS and no PhysX contact between "
        "the robot and anything but the floor. See the docstring of `bench/navigation_sim.py` for the definitions.",
        "",
        "## The map (prior exploration, `kejia sim map`)",
        "",
        f"GMapping-style RBPF with {m.get('particles')} particles along the operator's route ({m.get('world_time_s')} s of world "
        f"time, {m.get('updates')} updates, {m.get('ms_per_slam_update')} ms each); best particle's trajectory "
        f"{m.get('trajectory_rms_cm')} cm, {m.get('trajectory_rms_deg')} deg RMS against the truth. Against the true floor plan "
        f"(at the laser's height): hit points {100 * e.get('surface_mean_m', math.nan):.2f} cm mean / "
        f"{100 * e.get('surface_p95_m', math.nan):.2f} cm p95 from the true surfaces, "
        f"{100 * e.get('missing_surface', math.nan):.1f} % of visible surface cells without an occupied cell within one cell, "
        f"{100 * e.get('mislabelled', math.nan):.2f} % of known cells mislabelled, coverage of the free floor "
        f"{100 * e.get('coverage', math.nan):.1f} %. Memory, {m.get('cells')} cells of 5 cm: quadtrees "
        f"{mem.get('slam_map_quadtrees')} B against plain grids {mem.get('same_cells_as_grids')} B; all particles' maps "
        f"{mem.get('all_particles_quadtrees')} B against {mem.get('all_particles_as_grids')} B.",
        "",
        "## Navigation",
        "",
        "| | as mapped | with the person | all | target |",
        "|---|---|---|---|---|",
        row("runs", "runs", "{:d}"),
        row("success (SUCCESS, no contact)", "success_rate", "{:.0%}", ">= 98 %"),
        row("runs with a contact", "runs_with_contact", "{:d}"),
        row("final position error, median (cm)", "pos_err_cm_median", target="<= 2 cm"),
        row("final position error, p95 (cm)", "pos_err_cm_p95"),
        row("final heading error, median (deg)", "head_err_deg_median", target="<= 2 deg"),
        row("final heading error, p95 (deg)", "head_err_deg_p95"),
        row("localisation RMS once localised, every step (cm)", "loc_rms_cm", target="<= 3 cm"),
        row("per-run localisation RMS, median (cm)", "run_loc_rms_cm_median"),
        row("per-run localisation error, largest (cm)", "run_loc_max_cm"),
        row("localisation error p95 (cm)", "loc_p95_cm"),
        row("localisation RMS, heading (deg)", "loc_rms_deg"),
        row("time to localise from the uniform prior, median (s)", "localise_s_median"),
        row("time to localise, max (s)", "localise_s_max"),
        row("time to goal, median (s)", "time_s_median"),
        row("time to goal, p95 (s)", "time_s_p95"),
        row("navigator CPU per control step, median (ms)", "nav_cpu_ms_median", target="<= 5 ms"),
        row("navigator CPU per control step, p95 (ms)", "nav_cpu_ms_p95"),
        row("navigator CPU per control step, p99 (ms)", "nav_cpu_ms_p99"),
        row("navigator CPU per control step, max (ms)", "nav_cpu_ms_max"),
        row("steps over 5 ms", "steps_over_5ms", "{:.1%}"),
        row("... once localised (KLD-sampled, >= 300 particles), median (ms)", "nav_cpu_localised_ms_median"),
        row("... once localised, p95 (ms)", "nav_cpu_localised_ms_p95"),
        row("... once localised, p99 (ms)", "nav_cpu_localised_ms_p99"),
        row("... once localised, steps over 5 ms", "steps_over_5ms_localised", "{:.1%}"),
        row("laser (221 PhysX raycasts) CPU per step, median (ms)", "laser_cpu_ms_median"),
        row("physics step (env.step), wall, median (ms)", "physics_ms_median"),
        row("plans per run", "plans_per_run"),
        "",
    ]
    if out["failures"]:
        lines.append("Failures:")
        lines.append("")
        for f in out["failures"]:
            lines.append(f"- pair {f['pair']} ({f['condition']}{', person ' + f['person'] if f['person'] else ''}): "
                         f"{f['status']}, {f['failure'] or 'contact with ' + ', '.join(f['contacts'])}"
                         f"{' (contact: ' + ', '.join(f['contacts']) + ')' if f['contacts'] and f['failure'] else ''}")
    else:
        lines.append("Failures: none.")
    stem = "navigation_sim_quick" if out["pairs"] < 100 else "navigation_sim"
    lines += ["", f"![trail]({stem}_trail.png) A run with the person in the doorway: the map, the true path (red), the "
              "localised path (blue, from the first guess of the uniform prior on), the person (purple), the goal (green).", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
