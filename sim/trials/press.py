"""The press trial (the paper's Table 2): ``press(button)`` on a shut oven with the cup inside,
by a method, under a condition, in the kitchen of a seed.

Methods (:attr:`sim.skills.press.Press.method`): ``open_loop`` (the perceived button's pose,
then along its axis until resistance: the paper's baseline), ``marker`` (that approach closed
on an ArUco marker on the gripper seen by the head camera: the paper's closed-loop baseline; the
marker is put on the gripper for these trials only), ``levine`` (the end-to-end stage with
Levine et al.'s network structure trained on the same minute of data: the paper's full
end-to-end baseline) and ``end_to_end`` (ours: Algorithm 3 on the gripper camera for the last
centimetres).

Conditions:

* ``undisturbed``;
* ``pushed``: 1 degree of gear backlash in every arm joint, and a person shoves the shoulder
  (60 N m for 0.3 s) as the closing stage starts;
* ``cameras``: the head camera turned 2 degrees in yaw and 1 in pitch, the gripper camera 3 and
  2, off their calibration.

With ``start_within_m`` > 0 the robot starts at a random free pose that far from the oven at
most (0.8 m at least, facing anywhere) and drives to the counter first (Table 2's set-up);
with 0 it starts at the counter. Success is the simulator's: the oven heats (its display), and
the skill's own verdict is recorded beside it.
"""

from __future__ import annotations

import numpy as np

from sim.trials.common import at, kitchen, run_skill, start_near

METHODS = ("open_loop", "marker", "levine", "end_to_end")
CONDITIONS = ("undisturbed", "pushed", "cameras")
PARAMS = {"start_within_m": 0.0, "limit_s": 90.0}  # (the trial's parameters, their defaults)


def disturb(world, condition: str):
    """Set up ``condition``; what a person does while the skill runs (None: nothing)."""
    people = world.people
    if condition == "pushed":
        people.backlash("all", 1.0)
        pushed = []

        def shove(skill) -> None:
            if not pushed and skill.phase in ("end-to-end", "approach"):  # (the closing stage's first step)
                people.push_arm("shoulder_pan", 60.0, 0.3)
                pushed.append(world.time)

        return shove
    if condition == "cameras":
        people.turn_camera("head", yaw_deg=2.0, pitch_deg=1.0)
        people.turn_camera("hand", yaw_deg=3.0, pitch_deg=2.0)
    return None


def press_trial(seed: int, method: str, condition: str, start_within_m: float = 0.0, limit_s: float = 90.0) -> dict:
    """One press (see the module); the trial's record."""
    with kitchen(seed) as world:
        world.people.put_in_oven("cup")
        out: dict = {}
        if start_within_m > 0:
            oven = world.env.oven.pose.p[0].cpu().numpy()
            rng = np.random.default_rng([seed, 2])
            out["start"] = [round(v, 3) for v in start_near(world, oven[:2], start_within_m, rng)]
            drove, why, _ = run_skill(world, "navigate(counter)", limit_s)
            if drove != "success":
                return {**out, "success": False, "reason": f"the drive to the counter: {why}", "stage": "navigate",
                        "world_s": round(world.time, 2)}
        else:
            at(world, "counter")
        if method == "marker":
            from sim.robot.marker import GripperMarker

            world.robot.marker = GripperMarker(world.env)
        during = disturb(world, condition)
        t0 = world.time
        skill = world.skill("press(button)")
        skill.method = method
        said, why, _ = run_skill(world, "press(button)", limit_s, during=during, skill=skill)
        m = world.env.mechanics
        heats = bool(m.heating[0] or m.done[0])
        return {**out, "success": heats, "reason": "" if heats else (why or "the skill said it pressed; the oven does not heat"),
                "skill_said": said, "false_success": said == "success" and not heats,
                "guard_fired": len(getattr(skill, "guard_fired", [])), "guard_reasons": list(getattr(skill, "guard_fired", [])),
                "stages": list(getattr(skill, "end_to_end_log", [])), "press_world_s": round(world.time - t0, 2),
                **_marker_counts(skill),
                "world_s": round(world.time, 2)}


def _marker_counts(skill) -> dict:
    """How often the marker approach saw the marker (its pictures), for the closed-loop method."""
    from sim.skills.marker_approach import MarkerApproach

    steps = [p for p in getattr(skill, "steps", []) if isinstance(p, MarkerApproach)]
    if not steps:
        return {}
    return {"marker_seen": sum(p.sightings for p in steps), "marker_missed": sum(p.misses for p in steps)}
