"""Where a popcorn episode's wall time goes: the undisturbed popcorn tree in the simulated kitchen
under cProfile, the time inside each part of the system (inclusive: a part's callees count in it).

    .venv/bin/python bench/popcorn_wall.py [--seeds 0,1,2] [--out bench/results/popcorn_wall]

Parts (the function whose cumulative time is the part's): physics (the env's step, PhysX and
the controllers' targets), rendering (the head and gripper cameras' pictures), perception (the
belief's look: rendering the head camera plus reading the picture), arm motion planning (OMPL
RRT slices), IK (the arm's inverse kinematics, also inside the stance search), where to stand
(the stance search), the ASP planner (clingo), and the rest. Perception includes the head
camera's rendering, the stance search its IK: those rows overlap; physics, perception, motion
planning, the stance search, the planner and the rest add up to the wall time. Writes OUT.md
and OUT.json.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import platform
import pstats
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

#: part -> (file suffix, function name) of the function whose cumulative time is the part's
PARTS = {
    "physics (env step)": ("mani_skill/envs/sapien_env.py", "step"),
    "rendering (camera pictures)": ("sim/robot/cameras.py", "capture"),
    "perception (the belief's look, rendering included)": ("sim/belief.py", "look"),
    "arm motion planning (OMPL slices)": ("sim/robot/motion.py", "step"),
    "IK": ("sim/robot/kinematics.py", "solve"),
    "where to stand (stance search)": ("sim/skills/stance.py", "choose_stance"),
    "ASP planner (clingo)": ("kejia_bt/planning/planner.py", "plan"),
}

#: the rest of the wall time: the tree, the skills' own Python, the gripper camera outside a look,
#: IK outside the stance search, the end-to-end network
REST = "the rest (wall minus physics, perception, motion planning, stance search, ASP)"
COLUMNS = [*PARTS, REST]


def run_episode(seed: int) -> dict:
    """One popcorn episode on kitchen ``seed`` under the profiler: its outcome and the parts' seconds."""
    import py_trees

    from kejia_bt.cli.run_cmd import make_world
    from kejia_bt.eval.generate import fresh_planners
    from kejia_bt.executive import Executive
    from kejia_bt.trees import load_tree

    os.environ["KEJIA_SEED"] = str(max(1, seed))  # OMPL's seed, as kejia eval sets it
    py_trees.blackboard.Blackboard.clear()
    root = load_tree(str(ROOT / "trees" / "popcorn.xml"))
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    world = make_world("sapien", root, None, 3, seed)
    fresh_planners()
    try:
        result = Executive(world, time_limit=600).run(root)
    finally:
        profiler.disable()
        wall = time.perf_counter() - start
        world.close()
    stats = pstats.Stats(profiler)
    parts = {}
    for part, (suffix, name) in PARTS.items():
        parts[part] = round(sum(v[3] for (path, _, fn), v in stats.stats.items()  # (cc, nc, tt, ct, callers)
                                if fn == name and path.replace(os.sep, "/").endswith(suffix)), 2)
    exclusive = ("physics (env step)", "perception (the belief's look, rendering included)",
                 "arm motion planning (OMPL slices)", "where to stand (stance search)", "ASP planner (clingo)")
    parts[REST] = round(wall - sum(parts[p] for p in exclusive), 2)
    return {"seed": seed, "outcome": result.outcome.value, "reason": result.reason, "wall_s": round(wall, 2),
            "world_s": round(world.time, 2), "parts_s": parts}


def report(rows: list[dict], command: str) -> str:
    lines = ["# Where a popcorn episode's wall time goes (bench/popcorn_wall.py)", "",
             f"`{command}` on {time.strftime('%Y-%m-%d %H:%M')}, {platform.machine()}, {os.cpu_count()} CPUs, "
             f"load average {os.getloadavg()[0]:.2f} at the end. cProfile slows Python-heavy parts more than "
             "native ones (PhysX, the renderer, OMPL): shares, not absolute figures. Rows are inclusive "
             "(perception contains the head camera's rendering; the stance search its IK).", "",
             "| seed | outcome | wall s | world s | " + " | ".join(COLUMNS) + " |",
             "|---|---|---|---|" + "---|" * len(COLUMNS)]
    for r in rows:
        lines.append(f"| {r['seed']} | {r['outcome']} | {r['wall_s']} | {r['world_s']} | "
                     + " | ".join(f"{r['parts_s'][p]} ({100 * r['parts_s'][p] / r['wall_s']:.0f} %)" for p in COLUMNS) + " |")
    med = {p: statistics.median(100 * r["parts_s"][p] / r["wall_s"] for r in rows) for p in COLUMNS}
    lines += ["", "Median share of the episode's wall time: "
              + "; ".join(f"{p} {v:.0f} %" for p, v in med.items()) + "."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2", help="comma-separated kitchen seeds")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "popcorn_wall"))
    args = ap.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    rows = []
    for i, seed in enumerate(seeds, 1):
        rows.append(run_episode(seed))
        r = rows[-1]
        print(f"[{i}/{len(seeds)}] seed {seed}: {r['outcome']} in {r['wall_s']} s of wall time", flush=True)
    command = "python bench/popcorn_wall.py " + " ".join(argv if argv is not None else sys.argv[1:])
    out = Path(args.out)
    out.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    out.with_suffix(".md").write_text(report(rows, command.strip()))
    print(f"wrote {out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
