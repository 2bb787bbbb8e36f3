"""SapienWorld: the simulated kitchen behind :class:`kejia_bt.world.World`.

One tick is one control step of the env (``dt`` = 0.05 s). The robot is driven by low-level
controllers whose targets persist between ticks (:class:`Controllers`: base velocity, arm joint
targets with a speed limit, gripper, head look-at, torso); :meth:`SapienWorld.step` turns the
targets into the env's ``pd_joint_pos`` action and advances the physics.

Perception (:meth:`SapienWorld.perceive`) renders the head RGB-D camera and runs
:mod:`sim.perception` on it, then merges what it saw into a memory of the scene, because the
executive compares a *complete* percept with its belief: a place in view is re-read (objects
seen there are ``on`` it, objects no longer seen there are not), the oven's door and display
are re-read when the oven is in view, and everything out of view keeps its last perceived
value (initially the ``prior`` state, e.g. what the user said). The gripper's state comes from
its finger joints, the robot's place from its base pose (odometry). No ground truth is used.

It also offers the navigation stack's interface (``laser_scan()`` from PhysX raycasts,
``odometry()``, ``set_velocity()``, ``stop()``; see :mod:`kejia_bt.navigation.interfaces`).

Skills: ``navigate(P)`` (turn, drive, turn to the place's pose of the map), ``wait(V)`` (watch
the display until the oven stops heating), ``press(B)`` (look at the oven, IK to 10 cm in front
of the perceived button, advance until contact, retract), and the scripted arm skills of
:mod:`sim.manipulation` (grasp, place, open, close, put_in, take_out). All are open loop from
one perception (no RRT, no end-to-end layer yet). Measured on seed 0: navigate, press, wait,
grasp(cup), put_in(cup,oven) succeed; open(oven) pulls the door to 0.6 rad and sweeps it to
about 1 rad only (the arm's free-space moves knock it back); close(oven) shuts the door but
backing off can pull it ajar again (the hand catches the handle).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillRegistry, SkillStatus
from sim.agent import HEAD_CAMERA, Q_ARM, Q_BASE, Q_FINGERS, Q_HEAD, Q_TORSO, TUCK_ARM
from sim.perception import Frame, OvenPercept, PlaceRegion, perceive

GRIPPER_OPEN, GRIPPER_CLOSED = 0.04, 0.0  # finger joint targets (m, each finger)


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class Controllers:
    """Targets of the robot's low-level controllers, kept between ticks."""

    base_v: float = 0.0  # m/s forward
    base_w: float = 0.0  # rad/s
    arm: np.ndarray = field(default_factory=lambda: TUCK_ARM.copy())  # joint targets now
    arm_goal: np.ndarray = field(default_factory=lambda: TUCK_ARM.copy())  # where `arm` is heading
    arm_speed: float = 0.8  # rad/s, the most any arm joint target moves
    finger: float = GRIPPER_OPEN
    head: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.7]))  # pan, tilt
    torso: float = 0.2

    CONTINUOUS = (2, 4, 6)  # upperarm, forearm and wrist roll: no limits, go the short way round

    def arm_to(self, q, speed: float | None = None) -> None:
        goal = np.asarray(q, float).copy()
        for j in self.CONTINUOUS:
            goal[j] = self.arm[j] + wrap(goal[j] - self.arm[j])
        self.arm_goal = goal
        if speed is not None:
            self.arm_speed = speed

    def arm_settled(self, tol: float = 1e-6) -> bool:
        return bool(np.abs(self.arm_goal - self.arm).max() <= tol)

    def advance(self, dt: float) -> None:
        step = self.arm_speed * dt
        self.arm = self.arm + np.clip(self.arm_goal - self.arm, -step, step)

    def action(self) -> np.ndarray:
        gripper = float(np.clip((self.finger + 0.01) / 0.03 - 1.0, -1.0, 1.0))  # [-0.01, 0.05] -> [-1, 1]
        return np.concatenate([self.arm, [gripper], self.head, [self.torso], [self.base_v, self.base_w]]).astype(np.float32)


class SapienWorld:
    """The simulated kitchen as a :class:`kejia_bt.world.World` for the ``kitchen`` domain.

    Args:
        domain, instance: the ASP files (as ``kejia run`` passes them); the instance's
            ``h(F,0)`` facts become the prior unless ``prior`` is given.
        scenario: a scenario file (path or :class:`~kejia_bt.worlds.scenario.Scenario`): its
            ``[initial]`` differences are set up after the reset, its disturbances acted out
            by :class:`sim.people.People` when they are due, its failures of ``open``/``close``
            by a person holding the door (checked when the world is made: a located
            ScenarioError for anything the simulator cannot act out).
        seed: the episode's seed (layout, colours, lights, camera mounts).
        prior: what the robot believes before it looks (observable fluents), e.g. the
            instance's initial state; perception overrides it where it sees.
        env: an existing env to use (see :meth:`around`); else one is made with ``env_kwargs``
            passed to ``gym.make`` (``randomization``, ``oven_spec``, ...).
    """

    domains = ("kitchen",)
    _domain_fluents: frozenset[str] = frozenset()
    OBJECTS = ("cup", "bottle", "pen", "box")
    FOOD = {"corn": "cup"}
    OVEN, BUTTON = "oven", "button"

    def __init__(self, domain=None, instance=None, *, scenario=None, seed: int = 0, prior: WorldState | None = None,
                 env=None, **env_kwargs) -> None:
        if domain is not None:
            from pathlib import Path

            stem = Path(domain).stem
            if stem not in self.domains:
                from kejia_bt.errors import KejiaError

                raise KejiaError(f"the simulated kitchen runs the kitchen domain, not {stem}")
            if instance is not None:
                from kejia_bt.planning.planner import Planner

                planner = Planner(domain, instance)
                self._domain_fluents = planner.fluents
                if prior is None:
                    prior = planner.initial
        from kejia_bt.worlds.scenario import Scenario, load_scenario

        if scenario is None:
            scenario = Scenario()
        elif not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario)
        self.scenario = scenario
        if env is None:
            import gymnasium as gym

            import sim

            env_kwargs.setdefault("obs_mode", "none")
            env = gym.make(sim.ENV_ID, **env_kwargs)
            self._owns_env = True
        else:
            self._owns_env = False
        self.gym_env = env
        self.env = env.unwrapped
        self.gym_env.reset(seed=seed)
        self.dt = float(self.env.control_timestep)
        self.tick = 0
        from sim.faults import Faults

        self.faults = Faults(seed=seed)  # joint offsets, backlash, camera turns, sensor noise
        self.ctl = Controllers()
        q = self.qpos()
        self.ctl.arm = q[Q_ARM].copy()
        self.ctl.arm_goal = q[Q_ARM].copy()
        self.ctl.head = q[Q_HEAD].copy()
        self.ctl.torso = float(q[Q_TORSO])
        self.held: str | None = None  # what the grasp skill last closed the gripper on
        self.memory: set[str] = set(prior.fluents) if prior is not None else set()
        self.oven_percept: OvenPercept | None = None
        self.positions: dict[str, np.ndarray] = {}  # where each object was last seen
        self._looked_at: float | None = None  # world time of the last look
        self.last_percept = None
        self.perceive_seconds: list[float] = []
        L = self.env.layout
        # the scene's places the domain knows (all of them when no domain is given)
        known = {f[len("robot_at("):-1] for f in self._domain_fluents if f.startswith("robot_at(")}
        self.places = {name: pose for name, pose in L.places.items() if not known or name in known}
        self.forbidden_regions: list[str] = []  # regions navigate keeps out of (see constrain)
        self.place_regions = [
            PlaceRegion("table", _span(L.table_center[0], L.table_size[0]), _span(L.table_center[1], L.table_size[1]),
                        L.table_size[2]),
            PlaceRegion("counter", _span(L.counter_center[0], L.counter_size[0]),
                        _span(L.counter_center[1], L.counter_size[1]), L.counter_size[2]),
        ]
        self.skills = SkillRegistry()
        for name, cls in SKILLS.items():
            self.skills.register(name, cls)
        # people and hardware faults (sim.people, sim.faults)
        from sim.people import People, check_scenario, fluent_acts

        check_scenario(self.scenario, self.places, self.OBJECTS, has_person=hasattr(self.env, "place_person"))
        self.faults.reset_arm(self._true_qpos()[Q_ARM])
        self.people = People(self)
        self.listeners: list = []  # called with each kejia_bt.events.Disturbance
        self._skills: list[Skill] = []  # skills made by skill(): the running one is watched
        self._running_ticks: dict[int, int] = {}
        self._place_seen_at: dict[str, float] = {}  # world time each place was last in view
        for act, params in fluent_acts(self.scenario.initial_add, self.scenario.initial_remove, self.places):
            self._initial(act, params)

    @classmethod
    def around(cls, env, seed: int = 0, prior: WorldState | None = None) -> SapienWorld:
        """A world on an env that already exists (reset with ``seed``); :meth:`close` leaves it open."""
        return cls(seed=seed, prior=prior, env=env)

    # ---- the World protocol -------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.tick * self.dt

    def skill(self, action: str) -> Skill:
        skill = self.skills.create(action, self)
        self._skills = [s for s in self._skills if s.running] + [skill]
        return skill

    def running_skill(self) -> Skill | None:
        """The skill running now (the executive runs one at a time), if any."""
        return next((s for s in reversed(self._skills) if s.running), None)

    def step(self) -> None:
        self.tick += 1
        self._scenario_step()
        self.people.step()
        self.ctl.advance(self.dt)
        action = self.ctl.action()
        arm = self.faults.command(action[:7])  # joint offsets and backlash between target and drive
        # PhysX reports a continuous joint's position wrapped, and a drive target a turn away
        # from it spins the joint round (measured: a forearm-roll target of -2 pi did): send
        # each continuous joint the target's equivalent nearest to where the joint is
        q = self._true_qpos()[Q_ARM]
        for j in Controllers.CONTINUOUS:
            arm[j] = q[j] + wrap(float(arm[j]) - q[j])
        action[:7] = arm
        if self.faults.gripper_jammed:
            action[7] = 1.0  # fully open
        self.gym_env.step(action)

    def free_spot(self, place: str, obj: str, truth: bool = False) -> tuple[float, float]:
        """Where ``obj`` can be set down on ``place``: the spot of a fixed sweep over the surface
        nearest to where the robot stands to work there, clear of the other objects and of the
        oven's door swing (the robot can reach it back). The robot's ``place`` judges by what it
        perceived; a scripted person (``truth``) by where things are."""
        region = next(r for r in self.place_regions if r.name == place)
        (x0, x1), (y0, y1) = region.x, region.y
        robot = np.array(self.places[place][:2])
        if truth:
            others = [a.pose.p[0, :2].cpu().numpy() for n, a in self.env.objects.items() if n != obj]
            oven = self.env.oven.pose.p[0, :2].cpu().numpy()
        else:
            others = [np.asarray(p)[:2] for n, p in self.positions.items() if n != obj]
            oven = np.asarray(self.oven_percept.position[:2] if self.oven_percept is not None else self.env.layout.oven_xy)
        margin = 0.10
        xs = np.linspace(x0 + margin, x1 - margin, 15)
        ys = np.linspace(y0 + margin, y1 - margin, 5)
        candidates = sorted(((x, y) for x in xs for y in ys), key=lambda c: math.hypot(c[0] - robot[0], c[1] - robot[1]))
        for x, y in candidates:
            c = np.array([x, y])
            if all(np.linalg.norm(c - o) >= 0.14 for o in others) and np.linalg.norm(c - oven) >= 0.42:
                return float(x), float(y)
        raise RuntimeError(f"no free spot for {obj} on the {place}")

    def constrain(self, constraints) -> None:
        """The user's constraints in force (the executive calls this before the first tick):
        a room the robot must not be in or go to becomes a forbidden region of the path planner."""
        from sim.navigation import forbidden_from_constraints, regions

        self.forbidden_regions = forbidden_from_constraints(constraints, regions(self.env.layout))

    # ---- people (the scenario) ----------------------------------------------------------------
    def disturb(self, say: str, acts=(), add=(), remove=()) -> None:
        """A person acts now: ``acts`` are (name, params) pairs of :mod:`sim.people`; ``add`` and
        ``remove`` the fluents the act is meant to change (reported in the event)."""
        from kejia_bt.events import Disturbance as DisturbanceEvent

        for act, params in acts:
            self.people.perform(act, params)
        event = DisturbanceEvent(self.tick, self.time, say, frozenset(add), frozenset(remove))
        for listener in self.listeners:
            listener(event)

    def _scenario_step(self) -> None:
        running = self.running_skill()
        if running is not None:
            key = id(running)
            self._running_ticks = {key: self._running_ticks.get(key, 0) + 1}
            elapsed = self._running_ticks[key]
            if elapsed == 1:
                self._failure_starts(running.action)
        else:
            self._running_ticks = {}
            elapsed = 0
            if self._undo_failure is not None:  # the action a failure was scripted for is over
                self._undo_failure()
                self._undo_failure = None
        action = running.action if running is not None else None
        stage = getattr(running, "phase", None) if running is not None else None
        for d in self.scenario.due(self.tick, action, elapsed, stage):
            self.disturb(d.say, self.people.acts_for(d), d.add, d.remove)

    _undo_failure = None

    def _failure_starts(self, action: str) -> None:
        """A scripted failure (:data:`sim.people.FAILURES`), acted out while the action runs: a
        person holds the door against open/close, the fingers jam during a grasp."""
        from sim.people import FAILURES

        reason = self.scenario.fail_now(action)
        if reason is None:
            return
        act, params = FAILURES[action.split("(")[0]]
        self.disturb(reason, [(act, params)])
        self._undo_failure = self.people.release_door if act == "hold_door" else lambda: self.people.jam_gripper(False)

    def _initial(self, act: str, params: dict) -> None:
        """An ``[initial]`` difference, set up before the robot looks (no hand: set directly)."""
        import torch

        if act in ("open_door", "close_door"):
            m = self.env.mechanics
            q = self.env.oven.get_qpos().clone()
            q[0, m.door_idx] = math.radians(80.0) if act == "open_door" else 0.0
            self.env.oven.set_qpos(q)
            self.env.oven.set_qvel(torch.zeros_like(q))
        else:
            self.people.perform(act, params)
        for _ in range(3):  # let it settle
            self.gym_env.step(self.ctl.action())

    def close(self) -> None:
        if self._owns_env:
            self.gym_env.close()

    #: metres from the head camera to the oven within which the door's state is read (from the
    #: table, 3.4 m away, a door ajar was read now open, now shut: the memory keeps the last
    #: reading from near instead)
    door_read_range = 2.0

    #: world seconds a percept stays fresh: the executive perceives every tick, and one look
    #: (render + perception) costs ~50-150 ms here, against ~3 ms for a control step
    perceive_period = 0.5

    def perceive(self) -> WorldState:
        """The percept (the World protocol): a new look at most every ``perceive_period`` seconds
        of world time; in between, the last look with the gripper and the base re-read."""
        if self._looked_at is not None and self.time - self._looked_at < self.perceive_period:
            return WorldState.of(self._proprioception(self.memory))
        return self.look()

    def look(self) -> WorldState:
        """Render the head camera now and update the memory (skills call this after pointing
        the head)."""
        t0 = _time.perf_counter()
        self._looked_at = self.time
        frame = self.faults.frame(HEAD_CAMERA, self.head_frame())  # what a knocked, noisy camera gives
        percept = perceive(frame, self.place_regions, self.env.oven_geom, oven_name=self.OVEN)
        self.last_percept = percept
        mem = self.memory
        seen_objects = {d.category for d in percept.detections if d.category}
        # places in view: an object remembered there but not seen is gone, if the spot where it
        # was is in the picture and not hidden behind something nearer
        for place in percept.seen_places:
            for obj in self.OBJECTS:
                if f"on({obj},{place})" in mem and obj not in seen_objects and self._should_see(frame, obj):
                    mem.discard(f"on({obj},{place})")
        inside = [d for d in percept.oven.contents if d.category] if percept.oven is not None else []
        for det in [*percept.detections, *inside]:
            if det.category:
                self.positions[det.category] = det.position.copy()
        seen_objects |= {d.category for d in inside}
        for obj in seen_objects:  # an object seen somewhere is nowhere else
            mem -= {f"on({obj},{p})" for p in self.places} | {f"in({obj},{self.OVEN})"}
        mem |= {f for f in percept.fluents if f.startswith("on(") or f.startswith("in(")}
        if percept.oven is not None:
            self.oven_percept = percept.oven
            if percept.oven.inside_seen >= 0.6:  # the cavity in view: what is not seen there is not in it
                mem -= {f"in({obj},{self.OVEN})" for obj in self.OBJECTS if obj not in seen_objects}
            if percept.oven.display in ("heating", "done") and percept.oven.door_angle is not None \
                    and percept.oven.door_angle < self.env.oven_spec.closed_angle:
                # the oven heats only with the food's container inside and the door shut: the
                # display says where the cup is while the door hides it
                for container in self.FOOD.values():
                    mem -= {f"on({container},{p})" for p in self.places}
                    mem.add(f"in({container},{self.OVEN})")
            R, t = frame.extrinsic[:, :3], frame.extrinsic[:, 3]
            camera_xy = (-R.T @ t)[:2]
            near = float(np.linalg.norm(np.asarray(percept.oven.position[:2]) - camera_xy)) <= self.door_read_range
            if percept.oven.door_angle is not None and near:
                mem -= {f"door_open({self.OVEN})", f"door_close({self.OVEN})"}
                mem |= {f for f in percept.fluents if f.startswith("door_")}
            if percept.oven.display is not None:
                was_heating = f"heating({self.OVEN})" in mem
                mem.discard(f"heating({self.OVEN})")
                if percept.oven.display == "heating":
                    mem.add(f"heating({self.OVEN})")
                if percept.oven.display == "done" or (was_heating and percept.oven.display == "idle"
                                                       and f"door_close({self.OVEN})" in mem):
                    for food, container in self.FOOD.items():
                        if f"in({container},{self.OVEN})" in mem:
                            mem.add(f"cooked({food})")
        self._proprioception(mem)
        self.perceive_seconds.append(_time.perf_counter() - t0)
        return WorldState.of(mem)

    def _proprioception(self, mem: set[str]) -> set[str]:
        """The gripper's state from its finger joints, the robot's place from its base pose;
        objects that vanished from view believed where the robot looked longest ago."""
        self._search(mem)
        holding = self.holding()
        for obj in self.OBJECTS:
            mem -= {f"inagent({obj})", f"outagent({obj})"}
            mem.add(f"inagent({obj})" if holding == obj else f"outagent({obj})")
            if holding == obj:
                mem -= {f"on({obj},{p})" for p in self.places} | {f"in({obj},{self.OVEN})"}
        mem -= {f"robot_at({p})" for p in self.places}
        mem.add(f"robot_at({self.nearest_place()})")
        return mem

    def _search(self, mem: set[str]) -> None:
        """An object that is not where it was believed and was not seen anywhere is believed on
        the place in view longest ago (never: first), a search the plan carries out: it goes
        there, the next look there confirms the object or moves the belief on. Only when every
        place is in view now does it stay nowhere (and the planner says the goal is out of reach)."""
        percept = self.last_percept
        if percept is not None and self._looked_at is not None and self._search_seen_at != self._looked_at:
            self._search_seen_at = self._looked_at
            for place in percept.seen_places:
                self._place_seen_at[place] = self._looked_at
        in_view = set(percept.seen_places) if percept is not None else set()
        for obj in self.OBJECTS:
            located = any(f"on({obj},{p})" in mem for p in self.places) or f"in({obj},{self.OVEN})" in mem
            if located or obj == self.held:
                continue
            candidates = [p for p in self.places if p not in in_view]
            if candidates:
                mem.add(f"on({obj},{min(candidates, key=lambda p: self._place_seen_at.get(p, -math.inf))})")

    _search_seen_at: float | None = None

    def _should_see(self, frame: Frame, obj: str) -> bool:
        pos = self.positions.get(obj)
        if pos is None:  # never seen where it is believed to be: the place is in view and empty of it
            return True
        u, v, depth = frame.project(pos)
        h, w = frame.depth.shape
        if depth <= 0 or not (2 <= u < w - 2 and 2 <= v < h - 2):
            return False
        measured = float(frame.depth[int(v), int(u)])
        return measured <= 0 or measured > depth - 0.05  # nothing nearer hides the spot

    # ---- sensing ------------------------------------------------------------------------------
    def qpos(self) -> np.ndarray:
        """The joint readings (the arm's through its encoders: see :mod:`sim.faults`)."""
        q = self._true_qpos()
        if self.faults.arm_faulty:
            q[Q_ARM] = self.faults.sense(q[Q_ARM])
        return q

    def _true_qpos(self) -> np.ndarray:
        return self.env.agent.robot.get_qpos()[0].cpu().numpy().astype(np.float64)

    def base_pose(self) -> tuple[float, float, float]:
        q = self.qpos()
        return float(q[Q_BASE[0]]), float(q[Q_BASE[1]]), float(q[Q_BASE[2]])

    def nearest_place(self) -> str:
        """The place nearest to where the robot believes it is: the localised pose of the
        navigation stack (:func:`sim.navigation.localised_pose`), not the true joints."""
        x, y, _ = self.localised_pose()
        return min(self.places, key=lambda p: math.hypot(self.places[p][0] - x, self.places[p][1] - y))

    def localised_pose(self) -> tuple[float, float, float]:
        """The base's pose in the map (= world) frame by the localiser (Monte Carlo localisation
        on the prior exploration's map, from the laser and the noisy odometry)."""
        from sim.navigation import localised_pose

        p = localised_pose(self)
        return p.x, p.y, p.theta

    def finger_gap(self) -> float:
        return float(self.qpos()[Q_FINGERS].sum())

    def holding(self) -> str | None:
        """The object in the gripper: the gripper was closed on ``held`` and the fingers stopped
        apart (an empty gripper closes fully)."""
        if self.held is None or self.ctl.finger > 0.01:
            return None
        return self.held if self.finger_gap() > 0.008 else None

    def head_frame(self) -> Frame:
        """The head camera's RGB-D picture now (rendered alone, the robot's links outside its
        view hidden meanwhile: :func:`sim.agent.capture`)."""
        from sim.agent import capture

        obs, params = capture(self.env, HEAD_CAMERA, depth=True)
        return Frame(rgb=obs["rgb"][0].cpu().numpy(), depth=obs["depth"][0, ..., 0].cpu().numpy().astype(np.float32) / 1000.0,
                     intrinsic=params["intrinsic_cv"][0].cpu().numpy().astype(np.float64),
                     extrinsic=params["extrinsic_cv"][0].cpu().numpy().astype(np.float64), time=self.time)

    def hand_image(self, size: int | None = None) -> np.ndarray:
        """The gripper camera's RGB picture (optionally resized to ``size`` x ``size``). At the
        small camera's size (64) the small camera renders it, mounted where the main one is now."""
        from sim.agent import HAND_CAMERA, HAND_CAMERA_SMALL, HAND_SMALL_SIZE, capture

        uid = HAND_CAMERA
        sensors = self.env._sensors
        if size == HAND_SMALL_SIZE and HAND_CAMERA_SMALL in sensors and sensors[HAND_CAMERA].config.width != size:
            uid = HAND_CAMERA_SMALL
            sensors[uid].camera.set_local_pose(sensors[HAND_CAMERA].camera._render_cameras[0].get_local_pose())
        rgb = capture(self.env, uid)[0]["rgb"][0].cpu().numpy()
        if size is not None and rgb.shape[0] != size:
            import cv2

            rgb = cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA)
        return rgb

    # ---- the navigation stack's interface (kejia_bt.navigation.interfaces.BaseController) -----
    def laser_scan(self):
        """A sweep of the simulated laser (PhysX raycasts at Fetch's laser_link)."""
        if not hasattr(self, "_laser"):
            from sim.laser import PhysxLaser

            self._laser = PhysxLaser(self.env)
        return self.faults.scan(self._laser.scan(time=self.time))

    def odometry(self):
        """Wheel odometry: the base joints' motion with a seeded drift (0.5 % long, turns 1 %
        short, random walks; :class:`sim.navigation.NoisyOdometry`), in its own odom frame."""
        from sim.navigation import odometry

        return odometry(self)

    def set_velocity(self, linear: float, angular: float, lateral: float = 0.0) -> None:
        self.ctl.base_v, self.ctl.base_w = float(linear), float(angular)  # a differential drive: no lateral

    def stop(self) -> None:
        self.set_velocity(0.0, 0.0)

    # ---- controllers ----------------------------------------------------------------------------
    def look_at(self, point) -> None:
        """Point the head camera at a world point (pan and tilt from the head's joints' poses)."""
        robot = self.env.agent.robot
        links = {link.name: link for link in robot.get_links()}
        pan_link = _link_pose(links, "head_pan_link")
        tilt_link = _link_pose(links, "head_tilt_link")
        x, y, yaw = self.base_pose()
        d = np.asarray(point, float) - pan_link[:3]
        pan = wrap(math.atan2(d[1], d[0]) - yaw)
        dt = np.asarray(point, float) - tilt_link[:3]
        tilt = math.atan2(-dt[2], math.hypot(dt[0], dt[1]))
        self.ctl.head = np.array([np.clip(pan, -1.5, 1.5), np.clip(tilt, -0.7, 1.4)])

    def ik(self, target, q_init=None, use_torso: bool = False, max_jump: float | None = None):
        self._kinematics()
        q = self.qpos() if q_init is None else q_init
        q = q.copy()
        q[Q_TORSO] = self.ctl.torso
        return self._kin.solve(target, q, use_torso=use_torso, max_jump=max_jump)

    def _kinematics(self):
        if not hasattr(self, "_kin"):
            from sim.kinematics import ArmKinematics

            self._kin = ArmKinematics(self.env.agent.robot)
        return self._kin

    def fk(self, q):
        """The gripper link's world pose for a full qpos."""
        return self._kinematics().fk(q)

    def collision_checker(self, margin: float = 0.005):
        """A :class:`sim.collision.ArmCollisionChecker` on the live scene (what the gripper
        holds moves with it), for motion planning: ``is_free(q_arm)``, ``path_free(a, b)``."""
        from sim.collision import ArmCollisionChecker

        held = self.holding()
        return ArmCollisionChecker(self.env, margin=margin, attached={held} if held else ())

    def arm_effort_error(self) -> float:
        """Largest gap between the arm's joint targets and positions (rad): a contact shows as
        a jump, the simulated counterpart of the paper's motor-current spike."""
        err = self.ctl.arm - self.qpos()[Q_ARM]
        for j in Controllers.CONTINUOUS:  # PhysX may report these wrapped to [-pi, pi)
            err[j] = wrap(err[j])
        return float(np.abs(err).max())


def _span(centre: float, size: float) -> tuple[float, float]:
    return centre - size / 2, centre + size / 2


def _link_pose(links: dict, suffix: str) -> np.ndarray:
    link = next(v for k, v in links.items() if k.endswith(suffix))
    return link.pose.raw_pose[0].cpu().numpy()


# ---- skills ----------------------------------------------------------------------------------------
class Navigate(Skill):
    """``navigate(P)``: the navigation stack (:class:`sim.navigation.NavigateInKitchen`): Monte
    Carlo localisation on the prior exploration's map, A* way points, VFH* from the live laser,
    one control step per tick; fails with "no path", "blocked", "lost" or "timed out". Regions
    named in ``world.forbidden_regions`` (e.g. ``["bedroom"]``) are kept out of."""

    name = "navigate"

    def __init__(self, world) -> None:
        super().__init__(world)
        from sim.navigation import NavigateInKitchen

        self._impl = NavigateInKitchen(world)

    def on_start(self) -> None:
        impl = self._impl
        impl.action, impl.args = self.action, self.args
        impl.on_start()
        self.feedback = impl.feedback

    def on_step(self) -> SkillStatus:
        status = self._impl.on_step()
        self.feedback, self.progress = self._impl.feedback, self._impl.progress
        if status is SkillStatus.FAILURE:
            return self.fail(self._impl.failure)
        return status

    def on_stop(self) -> None:
        self._impl.on_stop()


class Wait(Skill):
    """``wait(V)``: look at the oven and watch its display until it stops heating."""

    name = "wait"
    timeout = 120.0
    look_every = 10  # ticks between looks at the display

    def on_start(self) -> None:
        world: SapienWorld = self.world  # type: ignore[assignment]
        self.started = world.time
        self.ticks = 0
        _look_at_oven(world)

    def on_step(self) -> SkillStatus:
        world: SapienWorld = self.world  # type: ignore[assignment]
        self.ticks += 1
        if world.time - self.started > self.timeout:
            return self.fail(f"wait: still heating after {self.timeout:.0f} s")
        if self.ticks % self.look_every:
            return SkillStatus.RUNNING
        state = world.look()
        oven = world.last_percept.oven if world.last_percept else None
        if oven is None or oven.display is None:
            return self.fail("wait: the oven's display is not in view")
        self.feedback = f"waiting: display {oven.display}, {world.time - self.started:.1f} s"
        if not state.holds(f"heating({self.args[0]})"):
            return SkillStatus.SUCCESS
        return SkillStatus.RUNNING


def _look_at_oven(world: SapienWorld) -> None:
    oven = world.oven_percept
    if oven is not None:
        world.look_at([oven.position[0], oven.position[1], oven.top - 0.1])
    else:
        x, y = world.env.layout.oven_xy
        world.look_at([x, y, world.env.layout.counter_size[2] + 0.15])


class Press(Skill):
    """``press(B)``: look at the oven, put the closed gripper 10 cm in front of the perceived
    button by IK, advance along the button's axis until the arm meets resistance (or the travel
    is used up), back off, tuck the arm."""

    name = "press"
    standoff = 0.10  # m in front of the button before the approach
    finger_reach = 0.035  # m from gripper_link's origin to the closed finger tips
    approach_speed = 0.03  # m/s
    contact_error = 0.01  # rad of arm joint tracking error that means contact
    torso = 0.3
    timeout = 40.0

    def on_start(self) -> None:
        world: SapienWorld = self.world  # type: ignore[assignment]
        self.started = world.time
        self.phase = "look"
        self.wait_ticks = 8
        world.ctl.finger = GRIPPER_CLOSED
        world.ctl.torso = self.torso
        _look_at_oven(world)

    def _button(self, world: SapienWorld):
        oven = world.oven_percept
        g = world.env.oven_geom
        c, s = math.cos(oven.yaw), math.sin(oven.yaw)
        local = g.button_point()
        base = oven.top - (g.s.feet + g.s.height)
        point = np.array([oven.position[0] + local[0] * c - local[1] * s, oven.position[1] + local[0] * s + local[1] * c,
                          base + local[2]])
        return point, np.array([c, s, 0.0])

    def on_step(self) -> SkillStatus:
        from sim.kinematics import look_pose

        world: SapienWorld = self.world  # type: ignore[assignment]
        if world.time - self.started > self.timeout:
            self._retract(world)
            return self.fail(f"press: not done after {self.timeout:.0f} s")
        if self.wait_ticks > 0:
            self.wait_ticks -= 1
            return SkillStatus.RUNNING
        if self.phase == "look":
            world.look()
            if world.oven_percept is None:
                return self.fail("press: the oven is not in view")
            self.button, self.front = self._button(world)
            self.offset = self.standoff
            target = look_pose(self.button + self.front * (self.offset + self.finger_reach), -self.front)
            q = world.ik(target, use_torso=False)
            if q is None:
                return self.fail("press: the button is out of the arm's reach from here")
            world.ctl.arm_to(q[Q_ARM], speed=0.8)
            self.phase = "reach"
            self.feedback = "press: reaching in front of the button"
            return SkillStatus.RUNNING
        if self.phase == "reach":
            if not world.ctl.arm_settled() or world.arm_effort_error() > 0.02:
                return SkillStatus.RUNNING
            self.phase = "approach"
        if self.phase == "approach":
            if world.arm_effort_error() > self.contact_error and self.offset < 0.02:
                self.phase = "back"
                self.feedback = "press: contact"
                self.hold = 4
                return SkillStatus.RUNNING
            self.offset -= self.approach_speed * world.dt
            if self.offset < -0.012:  # past the button's travel and more: nothing met
                self.phase = "back"
                self.hold = 0
                return SkillStatus.RUNNING
            target = look_pose(self.button + self.front * (self.offset + self.finger_reach), -self.front)
            q = world.ik(target, q_init=_with_arm(world.qpos(), world.ctl.arm))
            if q is None:
                self._retract(world)
                return self.fail("press: lost IK on the approach")
            world.ctl.arm = q[Q_ARM]
            world.ctl.arm_goal = q[Q_ARM]
            self.feedback = f"press: {self.offset * 100:.1f} cm to the button"
            return SkillStatus.RUNNING
        if self.phase == "back":
            if self.hold > 0:
                self.hold -= 1
                return SkillStatus.RUNNING
            target = look_pose(self.button + self.front * (self.standoff + self.finger_reach), -self.front)
            q = world.ik(target)
            if q is not None:
                world.ctl.arm_to(q[Q_ARM], speed=0.5)
            self.phase = "tuck"
            return SkillStatus.RUNNING
        if self.phase == "tuck":
            if not world.ctl.arm_settled():
                return SkillStatus.RUNNING
            world.ctl.arm_to(TUCK_ARM, speed=0.8)
            self.phase = "check"
            return SkillStatus.RUNNING
        if self.phase == "check":
            if not world.ctl.arm_settled():
                return SkillStatus.RUNNING
            _look_at_oven(world)
            self.phase = "see"
            self.wait_ticks = 4
            return SkillStatus.RUNNING
        if self.phase == "see":
            world.look()
            oven = world.last_percept.oven if world.last_percept else None
            display = oven.display if oven is not None else None
            if display in ("heating", "done"):  # "done": a short heating already finished
                return SkillStatus.SUCCESS
            return self.fail(f"press: the display shows {display or 'nothing'}, not heating")
        return SkillStatus.RUNNING

    def _retract(self, world: SapienWorld) -> None:
        world.ctl.arm_to(TUCK_ARM, speed=0.5)

    def on_stop(self) -> None:
        self._retract(self.world)  # type: ignore[arg-type]


def _with_arm(q: np.ndarray, arm: np.ndarray) -> np.ndarray:
    q = q.copy()
    q[Q_ARM] = arm
    return q


SKILLS = {"navigate": Navigate, "wait": Wait, "press": Press}
from sim.manipulation import MANIPULATION_SKILLS  # noqa: E402  (they use this module's helpers)

SKILLS.update(MANIPULATION_SKILLS)
