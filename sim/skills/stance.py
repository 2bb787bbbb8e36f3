"""Where to stand: a base pose from which the arm can make a skill's motions.

An arm skill plans its gripper poses for where the base stands. Before it moves, it checks that
the arm can follow them from there (:func:`reach_check`: IK for every pose in turn, the lines
and arcs without a jump, the base moves of the script counted in). When it cannot, or when the
same action already failed from this stance, it looks for another (:func:`choose_stance`):
base poses sampled round the place (along the furniture, nearer and farther, turned a little),
and, for a skill that works anywhere on a surface (:func:`furniture_sides`), the same round
its other sides; free in the navigation map, nearest first, each tested with the skill's own
script for that base. The base drives there (:class:`StanceDrive`, the navigation stack's own
planner and controller) and the skill looks again. Stances that failed an action are remembered
(:class:`Attempts`) so that the next attempt differs.
"""

from __future__ import annotations

import math
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.navigator import NavState
from sim.skills.primitives import Primitive
from sim.skills.reach import reach_check

Base = tuple[float, float, float]

#: lateral offsets along the furniture, steps nearer (+) or farther (-), and turns tried, in metres/radians
ALONG = (0.0, 0.1, -0.1, 0.2, -0.2, 0.3, -0.3, 0.4, -0.4)
TOWARDS = (0.0, -0.1, 0.08, -0.2, -0.3)
TURNS = (0.0, 0.25, -0.25)
MAX_ALONG = 1.0  # m along the furniture a stance may be from its place
SAME = (0.04, 0.08)  # m, rad: two stances this close are the same
SLACK = 0.04  # m: a chosen stance must also work this much farther back
#: cost (as metres along the furniture) of a stance on another side of it than the place's own: a
#: drive round it, so the own side's stances within reach come first, those out of reach after
OTHER_SIDE = 0.3


@dataclass
class Attempts:
    """Stances from which each action failed in this episode, with why (newest last)."""

    failed: dict[str, list[tuple[Base, str]]] = field(default_factory=lambda: defaultdict(list))

    def record(self, action: str, base: Base, why: str) -> None:
        self.failed[action].append((base, why))

    def failed_from(self, action: str, base: Base) -> str | None:
        """Why ``action`` failed from (about) ``base`` before, or None."""
        for b, why in reversed(self.failed.get(action, [])):
            if same_stance(b, base):
                return why
        return None

    def tried(self, action: str) -> list[Base]:
        return [b for b, _ in self.failed.get(action, [])]


def same_stance(a: Base, b: Base) -> bool:
    d_yaw = abs((a[2] - b[2] + math.pi) % (2 * math.pi) - math.pi)
    return math.hypot(a[0] - b[0], a[1] - b[1]) < SAME[0] and d_yaw < SAME[1]


# ---- where else to stand ---------------------------------------------------------------------------
def candidate_stances(place: Pose2D, target_xy=None, reach: tuple[float, float] | None = None,
                      sides: list[Pose2D] = ()) -> Iterator[Base]:
    """Base poses round ``place`` (facing its furniture), the place itself first, then nearest
    first to where the work is: along the furniture round the point opposite ``target_xy``
    (an object far along a counter), nearer and farther, turned a little, and turned to face
    the target. ``reach`` (m, from the base's centre to the target): the distances the arm
    works best at; stances outside them come later, the farther outside the later (a cup
    straight ahead 63 cm away is too close for a side grasp; 75 cm back, or to one side, is not).
    ``sides``: the furniture's other sides (:func:`furniture_sides`), sampled the same way at
    :data:`OTHER_SIDE` more cost (a cup pushed to the table's far edge is out of the arm's reach
    from every stance on the near side)."""
    out: list[tuple[float, Base]] = [(-1.0, (place.x, place.y, place.theta))]  # (first: where the plan stands)
    out += _scored(place, target_xy, reach, skip_place=True)
    for side in sides:
        out += [(cost + OTHER_SIDE, base) for cost, base in _scored(side, target_xy, reach)]
    out.sort(key=lambda item: item[0])
    seen: set[tuple[float, float, float]] = set()
    for _, base in out:
        key = (round(base[0], 3), round(base[1], 3), round(base[2], 3))
        if key not in seen:
            seen.add(key)
            yield (float(base[0]), float(base[1]), float(base[2]))


def _scored(place: Pose2D, target_xy, reach, skip_place: bool = False) -> list[tuple[float, Base]]:
    """The stances round one side's ``place`` with their costs (see :func:`candidate_stances`)."""
    c, s = math.cos(place.theta), math.sin(place.theta)
    centre = 0.0
    if target_xy is not None:  # the target's offset along the furniture, within reach of the place
        centre = (target_xy[0] - place.x) * -s + (target_xy[1] - place.y) * c
        centre = max(-MAX_ALONG, min(MAX_ALONG, centre))
    out: list[tuple[float, Base]] = []
    for t in sorted({round(centre + k, 3) for k in ALONG} | set(ALONG)):
        for d in TOWARDS:
            x, y = place.x + d * c - t * s, place.y + d * s + t * c
            turns = list(TURNS)
            if target_xy is not None:
                facing = math.atan2(target_xy[1] - y, target_xy[0] - x) - place.theta
                facing = (facing + math.pi) % (2 * math.pi) - math.pi
                if abs(facing) < 0.8 and all(abs(facing - u) > 0.08 for u in turns):
                    turns.append(facing)
            for u in turns:
                if skip_place and t == 0.0 and d == 0.0 and u == 0.0:
                    continue  # (the place itself, first)
                cost = abs(t - centre) + abs(d) + 0.25 * abs(u)
                if reach is not None and target_xy is not None:
                    dist = math.hypot(target_xy[0] - x, target_xy[1] - y)
                    cost += 2.0 * max(0.0, reach[0] - dist, dist - reach[1])
                out.append((cost, (x, y, place.theta + u)))
    return out


def furniture_sides(place: Pose2D, x: tuple[float, float], y: tuple[float, float]) -> list[Pose2D]:
    """Where to stand at the other sides of an axis-aligned surface (``x``, ``y``: its extent)
    that ``place`` faces: as far from each side as the place is from its own, at the side's
    middle, facing the surface (a side against a wall is left to the free-ground test)."""
    c, s = math.cos(place.theta), math.sin(place.theta)
    mx, my = (x[0] + x[1]) / 2, (y[0] + y[1]) / 2
    sides = [((x[1], my), (1.0, 0.0)), ((x[0], my), (-1.0, 0.0)), ((mx, y[1]), (0.0, 1.0)), ((mx, y[0]), (0.0, -1.0))]
    # the place's own side: the one whose outward normal points most against its heading
    own = min(range(4), key=lambda k: sides[k][1][0] * c + sides[k][1][1] * s)
    (ox, oy), (nx, ny) = sides[own]
    standoff = (place.x - ox) * nx + (place.y - oy) * ny
    out = []
    for k, ((ex, ey), (nx, ny)) in enumerate(sides):
        if k != own:
            out.append(Pose2D(ex + standoff * nx, ey + standoff * ny, math.atan2(-ny, -nx)))
    return out


def choose_stance(script_for: Callable[[Base], list[Primitive] | str], robot, place: Pose2D, free: Callable[[float, float], bool],
                  *, target_xy=None, reach: tuple[float, float] | None = None, avoid: list[Base] = (), budget_s: float = 6.0,
                  most: int = 100, check=None, free_at=None, deep_at=None, sides: list[Pose2D] = (),
                  reasons: Counter | None = None) -> tuple[Base | None, int]:
    """The nearest stance round ``place`` (and the furniture's other ``sides``) from which
    ``script_for(base)``'s moves pass ``check(robot, steps, base)`` (default: :func:`reach_check`,
    coarse then in full, with the scene model ``free_at(base)`` gives for the goals of reaches
    round the scene, and ``deep_at(base)`` for the overlap lines may not go past), not near any of ``avoid``, on free ground; and how many were tested. None
    when none is found within ``budget_s`` of this process's CPU time (not wall time: other work
    on the machine must not change the answer) or ``most`` tests. ``reasons``: counts why each
    tested stance would not do (a failure says what stood in the way from the others, not only
    from where the base stands)."""
    if check is None:
        def check(robot, steps, base):
            free = free_at(base) if free_at is not None else None
            deep = deep_at(base) if deep_at is not None else None
            return (reach_check(robot, steps, base, coarse=True, free=free, deep=deep)
                    or reach_check(robot, steps, base, free=free, deep=deep))
    started, tested = time.process_time(), 0
    reasons = Counter() if reasons is None else reasons
    for base in candidate_stances(place, target_xy, reach, sides):
        if any(same_stance(base, a) for a in avoid) or not free(base[0], base[1]):
            continue
        if tested >= most or time.process_time() - started > budget_s:
            break
        tested += 1
        steps = script_for(base)
        if isinstance(steps, str):  # (unreachable from there too, or nothing to do)
            reasons[str(steps)] += 1
            continue
        why = check(robot, steps, base)
        if why is not None:
            reasons[str(why)] += 1
            continue
        # with room to spare: the base stops a centimetre or two off, the next look moves the
        # target as much; a stance that works only to the millimetre fails on arrival
        if all(not isinstance(steps := script_for(b), str) and check(robot, steps, b) is None
               for b in _nudged(base)):
            return base, tested
        reasons[f"not with {SLACK * 100:.0f} cm to spare"] += 1
    return None, tested


def reasons_in_words(reasons: Counter, most: int = 3) -> str:
    """The commonest reasons stances would not do, with how many, for a failure's words."""
    return "; ".join(f"{why} ({n})" for why, n in reasons.most_common(most))


def _nudged(base: Base) -> list[Base]:
    """``base`` moved :data:`SLACK` back and forth along its heading."""
    c, s = math.cos(base[2]), math.sin(base[2])
    return [(base[0] - k * c, base[1] - k * s, base[2]) for k in (SLACK, -SLACK)]


class StanceDrive:
    """Drive the base to a stance with the navigation stack (its planner, controller and
    localiser), the arm folded in first; ``step()`` -> "running", "arrived" or why it failed."""

    def __init__(self, navigation, base: Base, name: str) -> None:
        self.navigation = navigation
        self.goal = Pose2D(*base)
        self.name = name
        approach = navigation.prepare_to_drive()
        self.nav = navigation.navigator
        self.nav.go_to(self.goal, name, approach=approach)

    def step(self) -> str:
        state = self.nav.step()
        if state is NavState.SUCCEEDED:
            return "arrived"
        if state is NavState.FAILED:
            return f"could not drive to {self.name}: {self.nav.failure}"
        if state is NavState.IDLE:
            return f"the drive to {self.name} was cancelled"
        return "running"

    @property
    def feedback(self) -> str:
        return self.nav.feedback

    def stop(self) -> None:
        self.nav.cancel()


def free_ground(navigator, place: Pose2D, tolerance: float = 0.02) -> Callable[[float, float], bool]:
    """Whether a base may stand at (x, y): as clear of obstacles in the navigator's planning
    grid as the place itself (places stand close to furniture), or clear by its radius."""
    grid = navigator.static_grid
    radius = navigator.config.cost.robot_radius

    def clearance(x: float, y: float) -> float:
        cell = grid.cell(x, y)
        if not grid.inside(cell):
            return 0.0
        forbidden = getattr(grid, "forbidden", None)
        if forbidden is not None and forbidden[cell]:
            return 0.0
        return float(grid.clearance[cell])

    needed = min(radius, clearance(place.x, place.y)) - tolerance

    def free(x: float, y: float) -> bool:
        return clearance(x, y) >= needed

    return free
