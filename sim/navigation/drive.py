"""Driving the simulated robot on its own: a scripted walking person, a recorded ``navigate`` run,
teleports (random starts, kidnappings), trail pictures. Benchmarks, tests and ``kejia sim navigate``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.navigator import NavState
from kejia_bt.navigation.occupancy import OccupancyMap
from kejia_bt.skills.base import SkillStatus
from sim.env.props import PERSON_RADIUS


@dataclass
class WalkingPerson:
    """A person for ``env.place_person``: stands at ``start`` from ``appear`` on, walks along
    ``route`` at ``speed`` from ``leave`` on, and waits while its next step would come within
    ``berth`` of the robot's centre plus its radius (people do not walk into robots).
    Call :meth:`tick` once per world step."""

    start: tuple[float, float]
    route: Sequence[tuple[float, float]] = ()
    speed: float = 0.6
    leave: float = math.inf
    appear: float = 0.0
    berth: float = 0.25
    robot_radius: float = 0.3
    _walked: float = 0.0
    _shown: bool = False

    def at(self, walked: float) -> tuple[float, float]:
        pts = [self.start, *self.route]
        s = walked
        for (x0, y0), (x1, y1) in zip(pts, pts[1:], strict=False):
            seg = math.hypot(x1 - x0, y1 - y0)
            if s <= seg:
                f = s / seg if seg > 0 else 0.0
                return x0 + f * (x1 - x0), y0 + f * (y1 - y0)
            s -= seg
        return pts[-1]

    def tick(self, world) -> tuple[float, float] | None:
        """Move the person for this step; returns where it stands (None before it appears)."""
        t = world.time
        if t < self.appear:
            return None
        if t >= self.leave and self.route:
            nxt = self._walked + self.speed * world.dt
            x, y = self.at(nxt)
            rx, ry, _ = world.robot.base_pose()
            if math.hypot(x - rx, y - ry) > PERSON_RADIUS + self.robot_radius + self.berth:
                self._walked = nxt
        xy = self.at(self._walked)
        world.env.place_person(*xy)
        return xy


@dataclass
class Drive:
    """One ``navigate`` run as :func:`drive` records it (true and localised poses per tick)."""

    status: SkillStatus
    failure: str
    goal: Pose2D
    time: float
    true_path: list[tuple[float, float, float]]
    localised_path: list[tuple[float, float, float]]
    person_path: list[tuple[float, float]]
    step_cpu_ms: list[float]
    sensor_cpu_ms: list[float]
    plans: int
    localised_after: float | None  # world seconds until the estimate first came within 5 cm and 2 deg of the truth
    settled_after: float | None = None  # ... until the robot itself considered itself localised (spread, not relocalising)

    @property
    def final_error(self) -> tuple[float, float]:
        """Position (m) and heading (rad) error of the true final pose against the goal."""
        x, y, th = self.true_path[-1]
        return math.hypot(x - self.goal.x, y - self.goal.y), abs(float(np.angle(np.exp(1j * (th - self.goal.theta)))))

    @property
    def localisation_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per tick: the localised pose's position (m) and heading (rad) error against the truth."""
        t, e = np.array(self.true_path), np.array(self.localised_path)
        return np.hypot(*(t[:, :2] - e[:, :2]).T), np.abs(np.angle(np.exp(1j * (t[:, 2] - e[:, 2]))))


def drive(world, place: str, *, person: WalkingPerson | None = None, time_limit: float = 240.0, log=None) -> Drive:
    """Run the world's ``navigate(place)`` skill tick by tick (with ``person`` walking), recording
    the true and the localised poses; ``log(text)`` gets each new feedback."""
    nav = world.navigation
    skill = world.skill(f"navigate({place})")
    skill.start(f"navigate({place})")
    goal = world.places.get(place, Pose2D())
    true_path, loc_path, person_path = [], [], []
    n0 = len(nav.navigator.step_cpu_times)
    t0 = world.time
    localised_after = settled_after = None
    status, last = SkillStatus.RUNNING, ""
    while world.time - t0 < time_limit:
        if person is not None:
            xy = person.tick(world)
            if xy is not None:
                person_path.append(xy)
        status = skill.step()
        p, e = world.robot.true_base_pose(), nav.navigator.pose
        true_path.append((p.x, p.y, p.theta))
        loc_path.append((e.x, e.y, e.theta))
        if localised_after is None and p.distance(e) < 0.05 and p.heading_error(e) < math.radians(2):
            localised_after = world.time - t0
        if settled_after is None and nav.localiser.converged() and nav.navigator.state is not NavState.RELOCALISING:
            settled_after = world.time - t0
        if log is not None and skill.feedback and skill.feedback.split(":")[0] != last:
            last = skill.feedback.split(":")[0]
            log(f"[{world.time - t0:6.1f} s] {skill.feedback}")
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    else:
        skill.stop()
        skill.failure = f"navigate({place}): not done within {time_limit:.0f} s of world time"
    nv = nav.navigator
    return Drive(status, skill.failure, goal, world.time - t0, true_path, loc_path, person_path,
                 [1000 * t for t in nv.step_cpu_times[n0:]], [1000 * t for t in nv.sensor_cpu_times[n0:]], nv.plans,
                 localised_after, settled_after)


def teleport(world, pose: Pose2D) -> None:
    """Put the base at ``pose`` (a random start, a kidnapping): the odometry does not see it."""
    world.robot.teleport(pose)
    world.step()  # let PhysX settle the base at the new place
    world.robot.carried()  # the wheels did not turn


def trail_image(m: OccupancyMap, true_path: Sequence[tuple[float, float]], localised: Sequence[tuple[float, float]],
                person: Sequence[tuple[float, float]] = (), goal: Pose2D | None = None, scale: int = 4,
                title: str = "") -> np.ndarray:
    """The map with the true path (red), the localised path (blue), the person's positions
    (purple discs) and the goal (green), as a BGR image."""
    import cv2

    img = m.image(None, scale)
    g = m.geometry
    h = img.shape[0]

    def px(x: float, y: float) -> tuple[int, int]:
        return (int(round((x - g.origin[0]) / g.resolution * scale)), int(round(h - (y - g.origin[1]) / g.resolution * scale)))

    for path, colour, width in ((true_path, (0, 0, 220), 3), (localised, (220, 60, 0), 1)):
        pts = np.array([px(x, y) for x, y in path], np.int32).reshape(-1, 1, 2)
        if len(pts) > 1:
            cv2.polylines(img, [pts], False, colour, width, cv2.LINE_AA)

    from sim.env.props import PERSON_RADIUS

    seen = []
    for x, y in person:
        if not seen or math.hypot(x - seen[-1][0], y - seen[-1][1]) > 0.15:
            seen.append((x, y))
    for i, (x, y) in enumerate(seen):
        shade = int(120 + 120 * (i + 1) / len(seen))
        cv2.circle(img, px(x, y), int(PERSON_RADIUS / g.resolution * scale), (shade, 40, shade), -1 if i == len(seen) - 1 else 1,
                   cv2.LINE_AA)
    if len(true_path):
        cv2.circle(img, px(*true_path[0]), 2 * scale, (0, 0, 220), -1)
    if goal is not None:
        p = px(goal.x, goal.y)
        cv2.circle(img, p, 2 * scale, (0, 160, 0), 2)
        tip = px(goal.x + 0.4 * math.cos(goal.theta), goal.y + 0.4 * math.sin(goal.theta))
        cv2.arrowedLine(img, p, tip, (0, 160, 0), 2, cv2.LINE_AA)
    if title:
        cv2.putText(img, title, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (40, 40, 40), 1, cv2.LINE_AA)
    legend = "red: true path   blue: localised path   purple: person   green: goal"
    cv2.putText(img, legend, (8, h - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (40, 40, 40), 1, cv2.LINE_AA)
    return img
