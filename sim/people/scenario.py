"""The scenario files' vocabulary in the simulated kitchen: which physical acts make a fluent change
true, how a scripted failure is acted out, and a check of a whole scenario before the run.

The fluent changes of a disturbance (``add``/``remove``, the format the symbolic world uses)
are acted out where their meaning is physical: ``door_open(oven)`` -> ``open_door``,
``door_close(oven)`` -> ``close_door``, ``on(O,P)`` -> ``move_object``, ``in(O,oven)`` ->
``put_in_oven``, an object removed from every place -> ``take_away``. Anything else (a person
cannot make ``cooked(corn)`` true) is a :class:`~kejia_bt.worlds.scenario.ScenarioError` when
the world loads the scenario, not in the middle of a run.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

from kejia_bt.errors import close_matches
from kejia_bt.skills.base import parse_action
from kejia_bt.worlds.scenario import Disturbance, Scenario, ScenarioError
from sim.people.acts import People
from sim.robot.faults import joint_index

#: how a scripted failure ([[failure]]) of an action is acted out while the action runs
FAILURES = {
    "open": ("hold_door", {"deg": 0.0, "seconds": 600.0}),  # a person holds the door shut
    "close": ("hold_door", {"deg": 80.0, "seconds": 600.0}),  # ... or open
    "grasp": ("jam_gripper", {}),  # the fingers do not close
}

ACTS: dict[str, Callable] = {name: getattr(People, name) for name in (
    "open_door", "close_door", "hold_door", "move_oven", "move_object", "put_in_oven", "take_away",
    "push_arm", "offset_joint", "backlash", "turn_camera", "jam_gripper", "sensor_noise", "person")}


def fluent_acts(add, remove, places) -> list[tuple[str, dict]]:
    """The physical acts that make fluent changes true (raises ValueError for one that has none)."""
    add, remove = [_norm(f) for f in add], [_norm(f) for f in remove]
    acts: list[tuple[str, dict]] = []
    moved: set[str] = set()
    for fluent in add:
        name, args = parse_action(fluent)
        if fluent == "door_open(oven)":
            acts.append(("open_door", {}))
        elif fluent == "door_close(oven)":
            acts.append(("close_door", {}))
        elif name == "on" and len(args) == 2 and args[1] in places:
            acts.append(("move_object", {"object": args[0], "place": args[1]}))
            moved.add(args[0])
        elif name == "in" and args == (args[0], "oven"):
            acts.append(("put_in_oven", {"object": args[0]}))
            moved.add(args[0])
        else:
            raise ValueError(f"the simulator cannot make {fluent} true (it acts out door_open, door_close, on(O,P), in(O,oven))")
    for fluent in remove:
        name, args = parse_action(fluent)
        if fluent in ("door_open(oven)", "door_close(oven)"):
            if not any(a in ("open_door", "close_door") for a, _ in acts):
                raise ValueError(f"removing {fluent} needs its opposite added (door_open/door_close)")
        elif fluent == "heating(oven)":  # the oven stops heating when its door opens
            if not any(a == "open_door" for a, _ in acts):
                raise ValueError("the simulator stops the heating only by opening the door (add door_open(oven))")
        elif name in ("on", "in") and len(args) == 2:
            if args[0] not in moved:
                acts.append(("take_away", {"object": args[0]}))
                moved.add(args[0])
        else:
            raise ValueError(f"the simulator cannot make {fluent} false")
    return acts


def check_scenario(scenario: Scenario, places, objects, has_person: bool = True) -> None:
    """Raise a located ScenarioError for anything the simulator cannot act out."""
    where = scenario.path or "scenario"
    for i, d in enumerate(scenario.disturbances, 1):
        at = f"{where}: [[disturbance]] {i} ({d.say})"
        try:
            acts = fluent_acts(d.add, d.remove, places)
        except ValueError as exc:
            raise ScenarioError(f"{at}: {exc}") from None
        if d.act is not None:
            acts.append((d.act, dict(d.params)))
        for act, params in acts:
            _check_act(at, act, params, objects, places, has_person)
    try:
        fluent_acts(scenario.initial_add, scenario.initial_remove, places)
    except ValueError as exc:
        raise ScenarioError(f"{where}: [initial]: {exc}") from None
    for i, f in enumerate(scenario.failures, 1):
        name = f.action.split("(")[0]
        if name not in FAILURES:
            raise ScenarioError(f"{where}: [[failure]] {i}: the simulator acts out failures of "
                                f"{', '.join(FAILURES)} only, not {f.action}; script a disturbance instead")


def _check_act(at: str, act: str, params: dict, objects, places, has_person: bool) -> None:
    if act not in ACTS:
        raise ScenarioError(f"{at}: no act {act!r}{close_matches(act, ACTS)} (acts: {', '.join(ACTS)})")
    sig = inspect.signature(ACTS[act])
    names = [p for p in sig.parameters if p != "self"]
    for key, value in params.items():
        if key not in names:
            raise ScenarioError(f"{at}: {act} has no parameter {key!r}{close_matches(key, names)} (it takes {', '.join(names)})")
        default = sig.parameters[key].default
        if default is not inspect.Parameter.empty and isinstance(default, float) and not isinstance(value, int | float):
            raise ScenarioError(f"{at}: {act}: {key} must be a number, not {value!r}")
    missing = [p for p in names if sig.parameters[p].default is inspect.Parameter.empty and p not in params]
    if missing:
        raise ScenarioError(f"{at}: {act} needs {', '.join(missing)}")
    if "object" in params and params["object"] not in objects:
        raise ScenarioError(f"{at}: {act}: no object {params['object']!r}{close_matches(str(params['object']), objects)}")
    if params.get("place") and params["place"] not in places:
        raise ScenarioError(f"{at}: {act}: no place {params['place']!r}{close_matches(str(params['place']), places)}")
    if "joint" in params and params["joint"] != "all":
        try:
            joint_index(str(params["joint"]))
        except Exception as exc:
            raise ScenarioError(f"{at}: {act}: {exc}") from None
    if act == "turn_camera" and params.get("camera", "head") not in ("head", "hand", "gripper"):
        raise ScenarioError(f"{at}: turn_camera: camera is 'head' or 'hand', not {params['camera']!r}")
    if act == "person" and not has_person:
        raise ScenarioError(f"{at}: this kitchen has no person to place")


def acts_for(d: Disturbance, places) -> list[tuple[str, dict]]:
    """The physical acts of a disturbance: its fluent changes' and its own ``act``."""
    acts = fluent_acts(d.add, d.remove, places)
    if d.act is not None:
        acts.append((d.act, dict(d.params)))
    return acts


def _norm(fluent: str) -> str:
    return fluent.replace(" ", "")
