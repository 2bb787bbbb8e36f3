"""What the robot believes about the kitchen: percepts merged into a memory, in the domain's fluents.

The executive compares a *complete* percept with its belief, but one look of the head camera
sees only part of the kitchen. :class:`Belief` keeps a memory of the observable fluents and
merges each look into it by what perception can tell:

* a place in view is re-read: objects seen there are ``on`` it; an object remembered there but
  not seen is gone, if the spot where it was is in the picture, nothing nearer hides it and it
  would fill enough pixels from here to be found (never seen, believed somewhere on the place:
  if most of the place is in the picture);
* a sighting is weighed by how well the object was seen (its pixels, its distance from the
  camera, cut off at the picture's edge): one that puts an object somewhere else than a better
  sighting did is doubted and left out, until the old spot is seen empty or a better sighting
  confirms the move (far objects at the edge of the picture, assigned to the
  wrong place, made the belief flicker while the robot drove); of several detections of one
  kind, the best counts;
* the oven's door is re-read when the oven is in view from near enough, its front from corner
  to corner and the door by its hinge well inside the picture, a change believed when two looks in a row read it (one oblique look from the
  driving robot read a shut door open), its display whenever it is in view (``heating`` while it glows; the heating over, shown "done" or gone dark with the
  door shut, is the domain's ``wait`` having happened: its effects come from the domain's rules);
* the cavity in view: what is not seen in it is not in it;
* the gripper's state from its fingers, the robot's place from the localised pose (proprioception);
* what contradicts what was just seen gives way by the **domain's own state constraints**
  (:meth:`kejia_bt.planning.planner.Planner.nearest_consistent`): a cup seen on the counter is
  no longer on the table, the display heating with the door shut means the food's container is
  inside; nothing of the kitchen's rules is written here;
* an object seen nowhere is believed where the robot looked longest ago (a search the plan
  carries out).

Everything out of view keeps its last perceived value (initially the prior: the instance's
state, what the user said). No ground truth is used.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from kejia_bt.planning.state import WorldState
from sim.perception import Frame, OvenPercept, Percept, PlaceRegion, Template, perceive
from sim.perception.oven import local_to_world

if TYPE_CHECKING:
    from kejia_bt.planning.planner import Planner
    from sim.robot.robot import Robot


class Sightings:
    """Where each object was seen best: the sighting the memory holds, and how good it was.

    :meth:`weigh` takes a look's sightings ``(object, fluent, quality, detection)``: of several of
    one object, the best; one that puts the object elsewhere than the remembered sighting (whose
    fluent the memory still holds) counts only when at least ``ratio`` as good; else it is
    doubted (counted in :attr:`doubted`) and left out. Elsewhere is another fluent, or the same
    place more than ``moved`` metres from the remembered spot (a detection's ``position``): the
    open door's slab taken for the bottle on the counter moved the bottle 70 cm along it.
    """

    def __init__(self, ratio: float = 1.2, moved: float = 0.15) -> None:
        self.ratio = ratio
        self.moved = moved
        self.held: dict[str, tuple[str, float]] = {}  # object -> (fluent, quality)
        self.where: dict[str, np.ndarray] = {}  # object -> the held sighting's position, where known
        self.doubted = 0

    def weigh(self, seen, mem: set[str]) -> list[tuple[str, object]]:
        best: dict[str, tuple[float, str, object]] = {}
        for obj, fluent, q, det in seen:
            if obj not in best or q > best[obj][0]:
                best[obj] = (q, fluent, det)
        out = []
        for obj, (q, fluent, det) in best.items():
            old = self.held.get(obj)
            position = getattr(det, "position", None)
            elsewhere = old is not None and (old[0] != fluent or not self.near(obj, position))
            if elsewhere and old[0] in mem and q < self.ratio * old[1]:
                self.doubted += 1
                continue
            self.held[obj] = (fluent, q if old is None or elsewhere else max(q, old[1]))
            self._remember(obj, position)
            out.append((fluent, det))
        return out

    def near(self, obj: str, position) -> bool:
        """Whether ``position`` is (about) where the held sighting of ``obj`` is, or either is unknown."""
        there = self.where.get(obj)
        if there is None or position is None:
            return True
        return float(np.linalg.norm(np.asarray(position, float) - there)) <= self.moved

    def _remember(self, obj: str, position) -> None:
        if position is None:
            self.where.pop(obj, None)
        else:
            self.where[obj] = np.asarray(position, float).copy()

    def put(self, obj: str, fluent: str, quality: float, position=None) -> None:
        """The robot itself put ``obj`` where ``fluent`` says (at ``position``, where known)."""
        self.held[obj] = (fluent, quality)
        self._remember(obj, position)

    def forget(self, obj: str) -> None:
        self.held.pop(obj, None)
        self.where.pop(obj, None)

    def get(self, obj: str) -> tuple[str, float] | None:
        return self.held.get(obj)


class Belief:
    """The robot's memory of the scene, updated by looks of the head camera.

    Args:
        robot: whose camera, gripper and joints are read.
        planner: the domain (its objects, ovens, state constraints and effects).
        surfaces: the places where objects stand (tables, counters) with their heights.
        places: the names of the places the robot can be at.
        where_am_i: the place nearest to the localised pose.
        oven_model: the oven's geometry (what perception fits to the picture).
        prior: what the robot believes before it looks.

    Attributes:
        memory: the believed observable fluents.
        positions: where each object was last seen (or put down), world x, y, z.
        axes: the long axis of each elongated object (a pen) as last seen, a horizontal unit vector.
        oven: the oven's last percept (pose, door, display), None before it was seen.
        last_percept: the last look's :class:`~sim.perception.Percept`.
        colours: each object's colour as last seen (named from its pixels), see :meth:`attributes`.
    """

    #: metres from the head camera to the oven within which the door's state is read (from the
    #: table, 3.4 m away, a door ajar was read now open, now shut: the memory keeps the last
    #: reading from near instead)
    door_read_range = 2.0
    #: rad beyond the oven's closed angle (either way) a door's reading must lie for one look to
    #: change the belief; nearer the threshold a changed door is believed when the next look
    #: reads it so too (the angle is read to ~0.05 rad: a shut door, 0 to 3 degrees, reads now
    #: shut, now ajar there). A door a person swung open reads tens of degrees: believed at the
    #: first look that shows it, not half a second later (the case study's scenario 4)
    door_decisive = 0.15
    #: share of the picture's width round the door's corners in which a point of the arm hides it
    arm_pad = 0.04
    #: world seconds a percept stays fresh: the executive perceives every tick, and one look
    #: (render + perception) costs ~50-150 ms here, against ~3 ms for a control step
    perceive_period = 0.5
    #: the share of the cavity's floor in view above which what is not seen inside is not inside
    cavity_seen = 0.6
    #: a sighting elsewhere than the remembered one counts when at least this share as good (above
    #: 1: better; at 0.5 a distractor on the table taken for the bottle and the bottle itself far
    #: on the counter took turns in the belief)
    contradict_ratio = 1.2
    #: m from the gripper within which a detection is what the hand holds (or is about to)
    hand_reach = 0.12
    #: pixels an object must be expected to fill where it is believed for a look that misses it
    #: to mean it is gone (perception finds objects from 15 pixels: the pen, 2 m away, fills
    #: about 20-30 and is missed now and then; it was believed gone and sought on the counter)
    gone_pixels = 45.0
    #: the share of a place's top a look must show, unhidden, for an object never seen and
    #: believed somewhere on it to be missed there (the far counter half in view hid the bottle
    #: at its end; from the table's place most of the table is in view: the cup moved away is missed)
    place_seen = 0.7
    #: how well the robot knows where it put something down itself (a sighting's quality is
    #: pixels, less with distance: a cup 1 m away fills ~2,000)
    put_quality = 4000.0
    #: the object models perception matches, by constant (None: :data:`sim.perception.TEMPLATES`;
    #: the kitchen with a second cup gives its model too: sim.world.kitchen_for)
    templates = None

    def __init__(self, robot: Robot, planner: Planner, surfaces: Sequence[PlaceRegion], places: Iterable[str],
                 where_am_i: Callable[[], str], oven_model, prior: WorldState | None = None) -> None:
        self.robot = robot
        self.planner = planner
        self.surfaces = list(surfaces)
        self.places = list(places)
        self.where_am_i = where_am_i
        self.oven_model = oven_model
        self.objects = [o for (o,) in planner.static("object", 1)]
        ovens = [v for (v,) in planner.static("oven", 1)]
        self.oven_name = ovens[0] if ovens else "oven"
        self.memory: set[str] = set(prior.fluents) if prior is not None else set()
        self.positions: dict[str, np.ndarray] = {}
        self.axes: dict[str, np.ndarray] = {}  # an elongated object's long axis as last seen (Detection.axis)
        self.colours: dict[str, str] = {}
        self.oven: OvenPercept | None = None
        self._oven_well_seen = False  # self.oven is of the whole oven, in the middle of a picture
        self.last_percept: Percept | None = None
        self.perceive_seconds: list[float] = []
        self._looked_at: float | None = None
        self._place_seen_at: dict[str, float] = {}  # world time each place was last in view
        self._search_seen_at: float | None = None
        self.sightings = Sightings(self.contradict_ratio)
        self._door_pending: set[str] = set()  # a door state read once against the memory
        self._hand = np.full(3, np.inf)  # the gripper's position at the last look
        self._arm = np.empty((0, 3))  # points along the arm at the last look (Robot.arm_points)
        self._apparent: dict[str, float] = {}  # object -> pixels x range^2 when last seen whole

    # ---- what the executive and the skills read -----------------------------------------------
    def perceive(self) -> WorldState:
        """The percept: a new look at most every ``perceive_period`` seconds of world time; in
        between, the last look with the gripper and the base re-read."""
        if self._looked_at is not None and self.robot.time - self._looked_at < self.perceive_period:
            return WorldState.of(self._proprioception(self.memory))
        return self.look()

    def look(self) -> WorldState:
        """Render the head camera now and update the memory (skills call this after pointing the head)."""
        t0 = _time.perf_counter()
        self._looked_at = self.robot.time
        frame = self.robot.head_frame()
        self._hand = np.asarray(self.robot.fk(self.robot.qpos()).p, float)  # where the gripper is for this look
        self._arm = self.robot.arm_points()
        percept = perceive(frame, self.surfaces, self.oven_model, oven_name=self.oven_name, templates=self.templates)
        self.last_percept = percept
        mem = self.memory
        seen_objects = {d.category for d in percept.detections if d.category}
        unknown = [d.position for d in percept.detections if not d.category]  # seen, not recognised
        for place in percept.seen_places:  # in view and not seen there: gone (unless hidden)
            for obj in self.objects:
                if f"on({obj},{place})" in mem and obj not in seen_objects and self._should_see(frame, obj, unknown, place):
                    mem.discard(f"on({obj},{place})")
        for obj in seen_objects:  # seen elsewhere, and its remembered spot in view without it: it moved
            spots = [d.position for d in percept.detections if d.category == obj]
            if not any(self.sightings.near(obj, p) for p in spots) and self._should_see(frame, obj, unknown):
                self.sightings.forget(obj)
        oven = percept.oven
        inside = [d for d in oven.contents if d.category] if oven is not None else []
        accepted = self._weigh(frame, [*percept.detections, *inside], mem)
        seen = set()
        for fluent, det in accepted:
            seen.add(fluent)
            self.positions[det.category] = det.position.copy()
            if det.axis is not None:
                self.axes[det.category] = det.axis.copy()
            else:
                self.axes.pop(det.category, None)
            self._learn_size(frame, det)
            if det.colour:
                self.colours[det.category] = det.colour
        mem |= seen
        finished = False
        if oven is not None:
            # the pose and door fitted to part of the oven (at the picture's edge, the hand in
            # front) are off: such a percept does not replace one of the whole oven
            well_seen = self._door_in_view(frame, oven)
            if self.oven is None or well_seen or not self._oven_well_seen:
                self.oven, self._oven_well_seen = oven, well_seen
            v = self.oven_name
            if oven.inside_seen >= self.cavity_seen:  # the cavity in view: what is not seen there is not in it
                mem -= {f"in({obj},{v})" for obj in self.objects if obj not in seen_objects | {d.category for d in inside}}
            if oven.door_angle is not None and self._near(frame, oven) and well_seen:
                door = {f for f in percept.fluents if f.startswith("door_")}
                if self._door_believed(door, oven.door_angle, mem):
                    mem -= {f"door_open({v})", f"door_close({v})"}
                    mem |= door
                    seen |= door
            if oven.display is not None:
                was_heating = f"heating({v})" in mem
                mem.discard(f"heating({v})")
                if oven.display == "heating":
                    mem.add(f"heating({v})")
                    seen.add(f"heating({v})")
                finished = oven.display == "done" or (was_heating and oven.display == "idle"
                                                      and f"door_close({v})" in mem)
        self._proprioception(mem)
        self._settle(mem, (seen & mem) | self._proprioceived(mem))
        if finished:
            self._heating_finished(mem)
        self.perceive_seconds.append(_time.perf_counter() - t0)
        return WorldState.of(mem)

    @property
    def oven_well_seen(self) -> bool:
        """Whether :attr:`oven` is from a look that held the whole oven and its door in the
        picture's middle, nothing of the arm in front (:meth:`_door_in_view`)."""
        return self.oven is not None and self._oven_well_seen

    def _door_believed(self, door: set[str], angle: float, mem: set[str]) -> bool:
        """Whether a well-seen look's door reading ``door`` (read at ``angle`` rad) is believed:
        it is as believed already, the look before read it so too, or it lies
        :attr:`door_decisive` beyond the oven's closed angle; else it waits for the next look."""
        closed = self.oven_model.s.closed_angle
        if door <= mem or door == self._door_pending or abs(angle - closed) >= self.door_decisive:
            self._door_pending = set()
            return True
        self._door_pending = door
        return False

    def attributes(self) -> list[str]:
        """What the objects look like, as the symbolic world's static facts say it (``colour(cup,blue)``),
        from what the camera saw: for the dialogue layer (``parse_command(..., attributes=...)``:
        "the red cup" is the cup seen red)."""
        return [f"colour({obj},{c})" for obj, c in sorted(self.colours.items())]

    def door_in_the_way(self) -> None:
        """A skill found the door too little open for the hand to go in (a person pushed it to,
        or the sweep left it short), by the angle it read: the memory holds the door shut, so
        the next plan opens it (the domain's ``door_open`` is "open enough to go in"). Without
        this, a shut door read with the carried cup in front of it was not believed (such a
        look does not change the door), and the plan was the refused ``put_in`` again."""
        v = self.oven_name
        self.memory -= {f"door_open({v})"}
        self.memory.add(f"door_close({v})")
        self._door_pending = set()
        self._settle(self.memory, {f"door_close({v})"} | self._proprioceived(self.memory))

    def put(self, obj: str, fluent: str, position: np.ndarray | None) -> None:
        """The hand let go of ``obj`` where the robot meant to put it: ``fluent`` holds (e.g.
        ``on(cup,counter)``, ``in(cup,oven)``) and the object is at ``position`` (where to look
        for it next); what that excludes gives way by the domain's constraints."""
        self.memory.add(fluent)
        self.sightings.put(obj, fluent, self.put_quality, position)
        self.memory -= {f"inagent({obj})"}
        self.memory.add(f"outagent({obj})")
        self._settle(self.memory, {fluent, f"outagent({obj})"})
        if position is not None:
            self.positions[obj] = np.asarray(position, float).copy()
        self.axes.pop(obj, None)  # (turned in the hand: not known until seen again)

    # ---- merging ------------------------------------------------------------------------------
    def _weigh(self, frame: Frame, detections, mem: set[str]) -> list[tuple[str, object]]:
        """The sightings of this look that count, as (fluent, detection) (see :class:`Sightings`)."""
        # what is between the fingers is the hand's (lifted, it stands over the counter's height in
        # the picture: a cup being carried was read on the counter)
        # and what the hand holds is in the hand: a detection of its kind elsewhere is something else
        # (a distractor on the far table taken for the carried cup)
        hand = self._hand
        held = self.robot.holding()
        seen = [(det.category, f"on({det.category},{det.place})" if det.place else f"in({det.category},{self.oven_name})",
                 self.quality(frame, det), det) for det in detections
                if det.category and det.category != held
                and np.linalg.norm(np.asarray(det.position, float) - hand) > self.hand_reach]
        return self.sightings.weigh(seen, mem)

    @staticmethod
    def quality(frame: Frame, det) -> float:
        """How well ``det`` was seen: its pixels, less beyond 1.5 m (as 1/range^2), a third at
        the picture's edge (the object may be cut off)."""
        rng = float(np.linalg.norm(np.asarray(det.position, float) - frame.camera_position()))
        q = float(det.pixels) * min(1.0, (1.5 / max(rng, 0.1)) ** 2)
        u, v, depth = frame.project(det.position)
        h, w = frame.depth.shape
        if depth <= 0 or not (0.05 * w <= u < 0.95 * w and 0.05 * h <= v < 0.95 * h):
            q /= 3.0
        return q

    def _settle(self, mem: set[str], seen: set[str]) -> None:
        """Make the memory consistent with the domain, keeping what was just seen (fluents the
        domain does not have, such as a place it does not name, pass through untouched)."""
        known = self.planner.fluents
        state = WorldState.of(mem & known)
        if self.planner.consistent(state):
            return
        nearest = self.planner.nearest_consistent(state, keep=seen & known)
        if nearest is not None:
            mem -= known
            mem |= nearest.fluents

    def _heating_finished(self, mem: set[str]) -> None:
        """The display says the heating is over: the domain's ``wait`` happened (its effects:
        the food in the oven is cooked), applied by the domain's own rules to the state it
        happened in (heating, so the door shut then); the door stays as it is believed now."""
        v = self.oven_name
        known = self.planner.fluents
        before = WorldState.of((mem & known) | {f"heating({v})"})
        if not self.planner.consistent(before):
            before = self.planner.nearest_consistent(before, keep={f"heating({v})"}) or before
        after = self.planner.apply(before, f"wait({v})")
        if after is not None:
            door = {f for f in mem if f.startswith("door_")}
            mem -= known
            mem |= {f for f in after.fluents if not f.startswith("door_")} | door
            self._settle(mem, door | {f for f in mem if f.startswith("cooked(")})

    def _near(self, frame: Frame, oven: OvenPercept) -> bool:
        camera_xy = frame.camera_position()[:2]
        return float(np.linalg.norm(np.asarray(oven.position[:2]) - camera_xy)) <= self.door_read_range

    def _door_in_view(self, frame: Frame, oven: OvenPercept) -> bool:
        """The oven's front from corner to corner and its door by the hinge well inside the
        picture (:meth:`_door_extent`), and the hand not in front of it. At the picture's edge the door's angle is read from a sliver of the oven:
        a door wide open was read shut so, from beside the cup; and from a base turned away with
        the oven at the left edge, the open door out of the picture and the panel in it, the door
        was read shut and the oven 2-11 cm beside where it stands."""
        h, w = frame.depth.shape
        for point in self._door_extent(oven):
            u, v, depth = frame.project(point)
            if not (depth > 0 and 0.03 * w <= u < 0.97 * w and 0.03 * h <= v < 0.97 * h):
                return False
        return not self._hand_in_front(frame, oven)

    def _door_extent(self, oven: OvenPercept) -> list[np.ndarray]:
        """World points a look must hold to read the door, at the oven's middle height: both
        front corners (the hinge's among them) and the door's first quarter from the hinge when
        it stands wide open (close in, its free edge then comes out of the picture's bottom
        corner: the reading holds while the slab by the hinge is seen)."""
        g = self.oven_model
        local = [(g.face_x, g.y0), (g.face_x, g.y1), (g.face_x + 0.25 * g.door_len, g.y0)]
        return [np.array([x, y, oven.top - g.s.height / 2]) for x, y in local_to_world(local, oven)]

    def _hand_in_front(self, frame: Frame, oven: OvenPercept) -> bool:
        """Whether the hand (holding a cup up, reaching) or the arm behind it is between the camera
        and the oven's front: it hides part of the oven, whose pose and door are then fitted to what
        is left (a shut door read 52 degrees open and the oven 16 cm nearer, with the cup carried
        before it; the door at 80 degrees read 55 while the hand put the cup in, the forearm before
        the door, and the tuck then planned round a door where there was none). The hand counts
        near the oven's middle in the picture and nearer than it; the arm, over the door
        (:meth:`_arm_before_door`)."""
        if not np.isfinite(self._hand).all():  # (no look yet)
            return False
        g = self.oven_model
        h, w = frame.depth.shape
        centre = np.array([oven.position[0], oven.position[1], oven.top - g.s.height / 2])
        u, v, depth = frame.project(centre)
        hu, hv, hdepth = frame.project(self._hand)
        if 0 < hdepth < depth and abs(hu - u) < 0.3 * w and abs(hv - v) < 0.35 * h:
            return True
        return self._arm_before_door(frame, oven)

    def _arm_before_door(self, frame: Frame, oven: OvenPercept) -> bool:
        """Whether a point of the arm (:attr:`_arm`, the gripper among them) lies in the picture over the
        door, as this look reads it or as it was believed, and nearer than the door: an open door
        stands out beside the oven, where the forearm of a hand reaching into the oven, or
        holding a cup in front of it, hides it. The door's region is the box round its four
        corners in the picture, widened by :attr:`arm_pad` of its width (the arm's thickness)."""
        g = self.oven_model
        h, w = frame.depth.shape
        believed = self.oven
        angles = {a for a in (oven.door_angle, believed.door_angle if believed is not None else None) if a is not None}
        corners = []
        for theta in angles:
            edge = (g.face_x + g.door_len * math.sin(theta), g.y0 + g.door_len * math.cos(theta))
            for x, y in local_to_world(np.array([(g.face_x, g.y0), edge]), oven):
                corners += [np.array([x, y, oven.top]), np.array([x, y, oven.top - g.s.height])]
        if not corners:
            return False
        uvd = np.array([frame.project(c) for c in corners])
        uvd = uvd[uvd[:, 2] > 0]
        if not len(uvd):
            return False
        pad = self.arm_pad * w
        u0, u1 = uvd[:, 0].min() - pad, uvd[:, 0].max() + pad
        v0, v1 = uvd[:, 1].min() - pad, uvd[:, 1].max() + pad
        far = float(uvd[:, 2].max())
        for point in self._arm:
            pu, pv, pdepth = frame.project(point)
            if 0 < pdepth < far and u0 <= pu <= u1 and v0 <= pv <= v1 and 0 <= pu < w and 0 <= pv < h:
                return True
        return False

    def _proprioceived(self, mem: set[str]) -> set[str]:
        holding = self.robot.holding()
        out = {f"inagent({o})" if holding == o else f"outagent({o})" for o in self.objects}
        return out | {f for f in mem if f.startswith("robot_at(")}

    def _proprioception(self, mem: set[str]) -> set[str]:
        """The gripper's state from its finger joints, the robot's place from the localised pose;
        objects that vanished from view believed where the robot looked longest ago."""
        self._search(mem)
        holding = self.robot.holding()
        for obj in self.objects:
            mem -= {f"inagent({obj})", f"outagent({obj})"}
            mem.add(f"inagent({obj})" if holding == obj else f"outagent({obj})")
            if holding == obj:
                mem -= {f"on({obj},{p})" for p in self.places} | {f"in({obj},{self.oven_name})"}
                self.sightings.forget(obj)
        mem -= {f"robot_at({p})" for p in self.places}
        mem.add(f"robot_at({self.where_am_i()})")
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
        for obj in self.objects:
            located = any(f"on({obj},{p})" in mem for p in self.places) or f"in({obj},{self.oven_name})" in mem
            if located or obj == self.robot.held:
                continue
            candidates = [p for p in self.places if p not in in_view and f"on({obj},{p})" in self.planner.fluents]
            if candidates:
                mem.add(f"on({obj},{min(candidates, key=lambda p: self._place_seen_at.get(p, -math.inf))})")
                # where it was seen last is not where it is sought: a look there judges it by the
                # place's top (_should_see), and a grasp does not reach for the old spot (the cup
                # gone from the counter, sought on the table, was reached for on the counter from
                # 37 stances round the table: "no IK")
                self.positions.pop(obj, None)
                self.axes.pop(obj, None)
                self.sightings.forget(obj)

    def _should_see(self, frame: Frame, obj: str, unknown=(), place: str = "") -> bool:
        """Whether this look would have recognised ``obj`` where it is believed to be (not seeing
        it there then means it is gone): the spot in the picture, not hidden, near enough to fill
        :attr:`gone_pixels`. Never seen, it is believed somewhere on ``place``: most of the
        place's top (:attr:`place_seen`) must then be in the picture, unhidden (a far counter
        half in view hid the bottle at its end: it was believed gone and sought on the table)."""
        h, w = frame.depth.shape
        camera = frame.camera_position()
        pos = self.positions.get(obj)
        if pos is None:
            region = next((r for r in self.surfaces if r.name == place), None)
            if region is None:
                return True  # (a place without a surface: nothing to go by)
            grid = [np.array([x, y, region.height]) for x in np.linspace(region.x[0], region.x[1], 9)
                    for y in np.linspace(region.y[0], region.y[1], 5)]
            seen = []
            for c in grid:
                u, v, depth = frame.project(c)
                if depth > 0 and 0.02 * w <= u < 0.98 * w and 0.02 * h <= v < 0.98 * h:
                    measured = float(frame.depth[int(v), int(u)])
                    if measured <= 0 or measured > depth - 0.05:  # (not hidden by something nearer)
                        seen.append(c)
            if len(seen) < self.place_seen * len(grid):
                return False
            far = max(float(np.linalg.norm(c - camera)) for c in seen)
            return self._expected_pixels(frame, obj, far) >= self.gone_pixels
        hand = self._hand
        if np.linalg.norm(np.asarray(pos, float) - hand) < 1.5 * self.hand_reach:
            return False  # the hand is at it (it just let go): the picture shows hand and object as one
        if any(np.linalg.norm(np.asarray(p, float)[:2] - np.asarray(pos, float)[:2]) < 0.08 for p in unknown):
            return False  # something is there, not recognised (cut by the picture's edge, half hidden)
        u, v, depth = frame.project(pos)
        if depth <= 0 or not (0.05 * w <= u < 0.95 * w and 0.05 * h <= v < 0.95 * h):
            return False  # (at the edge of the picture it is cut: seen, it may not be recognised)
        if self._expected_pixels(frame, obj, float(np.linalg.norm(np.asarray(pos, float) - camera))) < self.gone_pixels:
            return False  # too small from here to be found every time
        measured = float(frame.depth[int(v), int(u)])
        return measured <= 0 or measured > depth - 0.05  # nothing nearer hides the spot

    def _expected_pixels(self, frame: Frame, obj: str, distance: float) -> float:
        """About how many pixels ``obj`` fills ``distance`` m from the camera: by its model (its
        largest face), or fewer as it was last seen whole (pixels x range^2: the pen lying end on
        filled half its model's face, was expected at 1.6 m with 51 pixels, missed with fewer,
        and believed gone); without a model, enough to be seen."""
        t = Template.of(obj, self.templates)
        if t is None:
            return float("inf")
        face = t.length * max(t.width, t.height)
        f = float(frame.intrinsic[0, 0])
        model = face * f * f
        return min(model, self._apparent.get(obj, model)) / max(distance, 0.1) ** 2

    def _learn_size(self, frame: Frame, det) -> None:
        """Remember how large ``det``'s object looks (pixels x range^2: the head camera's) when it
        is seen whole: inside the picture, not at its edge."""
        rng = float(np.linalg.norm(np.asarray(det.position, float) - frame.camera_position()))
        u, v, depth = frame.project(det.position)
        h, w = frame.depth.shape
        if depth > 0 and 0.1 * w <= u < 0.9 * w and 0.1 * h <= v < 0.9 * h:
            self._apparent[det.category] = det.pixels * rng * rng
