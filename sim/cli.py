"""The simulated kitchen: kejia sim snapshot|map|navigate (needs the sim extra).

A plugin command of ``kejia`` (the entry point ``sim = "sim.cli"`` of the group
``kejia_bt.commands``, see :mod:`kejia_bt.cli`).

* ``kejia sim snapshot [--seed N] [--out DIR]``: pictures of the kitchen from every camera.
* ``kejia sim map [--seed N] [--out DIR]``: the prior exploration (GMapping-style SLAM from the
  PhysX laser and noisy odometry): the map's PNG (with the route driven), its error against the
  true floor plan and the quadtrees' memory against a plain grid (``kitchen_map.json``).
* ``kejia sim navigate --to PLACE [--seed N] [--start random|X,Y,YAW] [--person-in-doorway]
  [--forbid REGION] [--trail FILE.png]``: the robot starts anywhere (no pose given: a uniform
  prior), localises, drives to the place; the trail PNG shows the map, the true and the
  localised paths and the person. Exit 0 when it arrives, 1 when the skill fails.

The simulator (sapien, mani_skill, the ``sim`` package) is imported inside :func:`run` only, so
the rest of the CLI works without it.
"""

from __future__ import annotations

import sys

from kejia_bt.errors import KejiaError


def add_parser(sub) -> None:
    p = sub.add_parser("sim", help="the simulated kitchen (needs the sim extra)")
    actions = p.add_subparsers(dest="sim_command", required=True)
    snap = actions.add_parser("snapshot", help="write PNGs from the head, gripper and overview cameras")
    snap.add_argument("--seed", type=int, default=0, help="episode seed (default %(default)s)")
    snap.add_argument("--out", default="snapshots", metavar="DIR", help="folder for the PNGs (default %(default)s)")
    snap.add_argument("--button-distance", type=float, default=0.10, metavar="M",
                      help="staged gripper distance from the oven's button (default %(default)s m)")
    mp = actions.add_parser("map", help="explore the kitchen with SLAM: map PNG, its error, quadtree memory")
    mp.add_argument("--seed", type=int, default=0, help="seed of the exploration's noise (default %(default)s)")
    mp.add_argument("--out", default="maps", metavar="DIR", help="folder for the map files (default %(default)s)")
    nav = actions.add_parser("navigate", help="localise from nothing and drive to a place")
    nav.add_argument("--to", required=True, metavar="PLACE", help="a place of the domain (table, counter)")
    nav.add_argument("--seed", type=int, default=0, help="episode seed (default %(default)s)")
    nav.add_argument("--start", default="random", metavar="random|X,Y,YAW",
                     help="where the robot really starts (it is not told): random (default) or a pose, yaw in degrees")
    nav.add_argument("--person-in-doorway", action="store_true",
                     help="a person stands in the doorway and steps aside after a while (a random start is then in the other room)")
    nav.add_argument("--forbid", action="append", default=[], metavar="REGION",
                     help="a region to keep out of (kitchen, bedroom); repeatable")
    nav.add_argument("--trail", metavar="FILE.png", help="write the trail picture here")
    nav.add_argument("--time-limit", type=float, default=240.0, metavar="S", help="world seconds (default %(default)s)")
    p.set_defaults(func=run)


def _load_sim():
    try:
        import sim.snapshot as snapshot
    except ImportError as exc:
        raise KejiaError(f"the simulator is not installed ({exc}); install the project's 'sim' extra") from None
    return snapshot


def run(args) -> int:
    if args.sim_command == "map":
        return _map(args)
    if args.sim_command == "navigate":
        return _navigate(args)
    snapshot = _load_sim()
    try:
        paths = snapshot.snapshot(seed=args.seed, out=args.out, button_distance=args.button_distance,
                                  log=lambda msg: print(msg, file=sys.stderr))
    except RuntimeError as exc:
        if "rendering device" in str(exc):
            raise KejiaError(f"{exc}: run 'bash scripts/system.d/10-vulkan.sh' to install a Vulkan driver") from None
        raise
    for path in paths:
        print(path)
    return 0


def _navigation():
    _load_sim()
    import sim.navigation as navigation

    return navigation


def _map(args) -> int:
    import json
    from pathlib import Path

    N = _navigation()
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise KejiaError(f"--out {args.out}: {exc.strerror}") from None
    print(f"exploring the kitchen (seed {args.seed}) ...", file=sys.stderr)
    built = N.build_map(seed=args.seed)
    png = built.raw.save_png(out / "kitchen_map.png", [built.truth], scale=4) if built.raw is not None else None
    N.save_map(out / "kitchen_map.npz", built.map, built.info)
    from sim.env.params import Layout

    cached = N.map_path(Layout(), args.seed)
    try:  # navigate loads it from there (the committed sim/maps/ copy first)
        N.save_map(cached, built.map, built.info)
    except OSError:
        cached = None
    (out / "kitchen_map.json").write_text(json.dumps(built.info, indent=2) + "\n")
    i, e, mem = built.info, built.info["map_error"], built.info["memory_bytes"]
    print(f"route driven: {i['route_driven']} ({i['world_time_s']} s of world time, {i['updates']} SLAM updates, "
          f"{i['ms_per_slam_update']} ms each; {i['exploration_wall_s']} s wall)")
    print(f"trajectory error of the best particle: {i['trajectory_rms_cm']} cm, {i['trajectory_rms_deg']} deg RMS")
    print(f"map error against the true floor plan: surface {100 * e['surface_mean_m']:.2f} cm mean, "
          f"{100 * e['surface_p95_m']:.2f} cm p95; missing surface {100 * e['missing_surface']:.1f} %; "
          f"mislabelled {100 * e['mislabelled']:.2f} %; coverage {100 * e['coverage']:.1f} %")
    print(f"memory: {i['cells']} cells of {100 * i['resolution_m']:.0f} cm; quadtrees {mem['slam_map_quadtrees']} B "
          f"against grids {mem['same_cells_as_grids']} B ({mem['slam_map_quadtrees'] / mem['same_cells_as_grids']:.0%}); "
          f"all {i['particles']} particles {mem['all_particles_quadtrees']} B against {mem['all_particles_as_grids']} B")
    for path in (png, out / "kitchen_map.npz", out / "kitchen_map.json", cached):
        if path is not None:
            print(path)
    return 0


def _parse_start(text: str):
    if text == "random":
        return None
    parts = text.split(",")
    try:
        x, y, yaw = (float(v) for v in parts)
    except ValueError:
        raise KejiaError(f"--start {text!r}: give random or X,Y,YAW (metres, metres, degrees), e.g. 4.0,-1.5,90") from None
    import math

    from kejia_bt.navigation.geometry import Pose2D

    return Pose2D(x, y, math.radians(yaw))


def _navigate(args) -> int:
    import math

    import numpy as np

    start = _parse_start(args.start)
    N = _navigation()
    from sim.env.params import Layout

    layout = Layout()
    if args.to not in layout.places:
        from kejia_bt.errors import close_matches

        raise KejiaError(f"--to {args.to}: no such place{close_matches(args.to, layout.places)} "
                         f"(places: {', '.join(sorted(layout.places))})")
    regions = N.regions(layout)
    for name in args.forbid:
        if name not in regions:
            raise KejiaError(f"--forbid {name}: no such region (regions: {', '.join(sorted(regions))})")
    plan = N.footprint_plan(layout)
    if start is not None and (not plan.inside(start.x, start.y) or float(plan.clearance(start.x, start.y)) < 0.35):
        raise KejiaError(f"--start {args.start}: not a free spot for the robot (it needs 0.35 m of clearance inside the flat)")
    from sim.world import SapienWorld

    log = lambda msg: print(msg, file=sys.stderr)  # noqa: E731
    world = SapienWorld(seed=args.seed)
    try:
        rng = np.random.default_rng(args.seed)
        if start is None:
            room = "bedroom" if args.person_in_doorway else ("kitchen", "bedroom")[int(rng.integers(2))]
            start = N.free_pose(layout, rng, room)
        N.teleport(world, start)
        world.forbidden_regions = list(args.forbid)
        nav = world.renavigate(initial_guess=None)
        person = None
        if args.person_in_doorway:
            dx, dy = N.doorway(layout)
            person = N.WalkingPerson((dx, dy), route=[(dx - 0.6, dy + 0.6), (dx - 0.8, 2.0)], speed=0.5,
                                     leave=world.time + 8.0)
        log(f"the robot stands at {start} (not told); localising from a uniform prior over the map")
        d = N.drive(world, args.to, person=person, time_limit=args.time_limit, log=log)
        pos, head = d.final_error
        loc, loc_head = d.localisation_errors
        settled = loc[int(round(d.settled_after / world.dt)):] if d.settled_after is not None else loc[:0]
        if args.trail:
            import cv2

            title = (f"navigate({args.to}): {d.status.value}, {d.time:.1f} s, final error {100 * pos:.1f} cm "
                     f"{math.degrees(head):.1f} deg")
            img = N.trail_image(nav.map, [p[:2] for p in d.true_path], [p[:2] for p in d.localised_path], d.person_path,
                                d.goal, title=title)
            if not cv2.imwrite(args.trail, img):
                raise KejiaError(f"--trail {args.trail}: could not write the picture")
        localised = f"{d.settled_after:.1f} s" if d.settled_after is not None else "never"
        rms = 100 * float(np.sqrt(np.mean(settled**2))) if len(settled) else float("nan")
        print(f"localised (by its own reckoning) after {localised}; from then on {rms:.1f} cm RMS from the true pose")
        if d.status.value != "success":
            print(f"failed after {d.time:.1f} s: {d.failure}")
            return 1
        print(f"at {args.to} after {d.time:.1f} s of world time: {100 * pos:.1f} cm, {math.degrees(head):.1f} deg from its pose "
              f"({d.plans} plans)")
        if args.trail:
            print(args.trail)
        return 0
    finally:
        world.close()
