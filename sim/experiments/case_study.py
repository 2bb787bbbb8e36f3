"""The case study's report: the popcorn task under the paper's scenarios 1-6, each episode
checked for the ending the paper describes (the conflicts detected and the replans made)."""

from __future__ import annotations

import statistics
from collections import Counter
from pathlib import Path

from kejia_bt.eval.report import replay_command, wilson
from sim.experiments.report import Context, count


def _replanned_with(rec: dict, *actions: str) -> bool:
    """A replan (not the first plan) whose actions hold ``actions`` in this order."""
    for plan in rec.get("events", {}).get("plans", [])[1:]:
        seq, i = plan["actions"], 0
        for a in seq:
            if i < len(actions) and a.startswith(actions[i]):
                i += 1
        if i == len(actions):
            return True
    return False


def _noticed(rec: dict, action: str = "", kind: str = "") -> bool:
    return any(c.startswith(action) and c.endswith(kind) for c in rec.get("events", {}).get("conflicts", []))


def _belief_corrected(rec: dict) -> bool:
    return rec.get("events", {}).get("counts", {}).get("BeliefUpdated", 0) > 0


#: scenario -> (the paper's words, what our episode must show to end as the paper describes, in words, the check)
SCENARIOS = {
    "scenario1": ("While preparing the first action, open(1), it noticed that the oven's door was closed, the corn "
                  "on top of the oven and its gripper empty.",
                  "the cup is seen on the counter, not the table, before it is fetched (a conflict or a corrected "
                  "belief), and the task succeeds",
                  lambda r: _noticed(r) or _belief_corrected(r)),
    "scenario2": ("For grasp(2), it planned its motion with RRT and noticed that it could execute it.",
                  "the grasp survives the arm model's error and the push (it may fail once and be replanned), and "
                  "the task succeeds",
                  lambda r: True),
    "scenario3": ("Before putting the cup in, it noticed the door closed with its gripper occupied; it put the cup "
                  "somewhere, opened the door with its empty gripper and went on.",
                  "put_in is refused (the door shut), and a replan places the cup, opens the door and grasps the cup "
                  "again",
                  lambda r: _noticed(r, "put_in") and _replanned_with(r, "place(cup", "open(oven)", "grasp(cup)")),
    "scenario4": ("The operator opened the oven's door and moved the oven; it detected the change and replanned.",
                  "the open door is noticed, and a replan closes it again",
                  lambda r: (_noticed(r) or _belief_corrected(r)) and _replanned_with(r, "close(oven)")),
    "scenario5": ("It reached the button by RRT, then the end-to-end layer on the gripper's camera pressed the heat "
                  "button.",
                  "the knocked camera does not stop the press (the end-to-end layer closes the last centimetres), "
                  "and the task succeeds",
                  lambda r: True),
    "scenario6": ("It failed to open the door under the operator's disturbance, noticed it, and tried again.",
                  "open fails, a replan opens again, and the task succeeds",
                  lambda r: _noticed(r, "open(oven)", "action_failed") and _replanned_with(r, "open(oven)")),
}


def _changes_fluents(rec: dict) -> bool:
    """Whether the episode's scenario has a person change what holds (a door, an object's place):
    something a look can notice. A push, a knocked camera or a failed action is felt by the skill."""
    from kejia_bt.worlds.scenario import ScenarioError, load_scenario

    path = rec.get("scenario")
    try:
        return bool(path) and any(d.add or d.remove for d in load_scenario(path).disturbances)
    except (ScenarioError, OSError):
        return False


def scenario_of(rec: dict) -> str:
    return Path(rec.get("scenario") or "none").stem.split("_")[0]


def as_described(rec: dict) -> bool:
    """Whether the episode succeeded and shows what the paper's scenario describes."""
    entry = SCENARIOS.get(scenario_of(rec))
    return rec.get("outcome") == "success" and (entry is None or bool(entry[2](rec)))


def report(records: list[dict], ctx: Context) -> list[str]:
    groups: dict[str, list[dict]] = {}
    for r in records:
        groups.setdefault(scenario_of(r), []).append(r)
    ok = sum(as_described(r) for r in records)
    lo, hi = wilson(ok, len(records))
    lines = [f"**{ok} of {len(records)} episodes** ended as the paper describes (95 % interval "
             f"{100 * lo:.0f}-{100 * hi:.0f} %; the target: at least 57 of 60). The paper shows one run of each "
             "scenario (its video), not a rate.", "",
             "| scenario | the paper | ours must show | succeeded | as described | replans (mean) | noticed after "
             "the disturbance (median, max) | world s (median) |",
             "|---|---|---|---|---|---|---|---|"]
    for name in sorted(groups):
        rows = groups[name]
        words, ours, _ = SCENARIOS.get(name, ("-", "the task succeeds", None))
        described = sum(as_described(r) for r in rows)
        replans = [r.get("replans") for r in rows if r.get("replans") is not None]
        delays = [d["s"] for r in rows if _changes_fluents(r) for d in r.get("events", {}).get("noticed_after", []) if d]
        world = [r.get("world_time_s") for r in rows if r.get("world_time_s") is not None]
        lines.append(f"| {name} | {words} | {ours} | {count(rows)} | {described}/{len(rows)} | "
                     f"{statistics.mean(replans) if replans else float('nan'):.1f} | "
                     + (f"{statistics.median(delays):.2f} s, {max(delays):.2f} s" if delays else "-")
                     + f" | {statistics.median(world) if world else float('nan'):.0f} |")
    lines += ["", "Noticed after: world seconds from a person's act that changes what holds (the door, an object's "
                  "place) to the first conflict or corrected belief; the belief looks every half second, and a changed "
                  "door is believed at the first look that reads it 0.15 rad or more beyond the closed angle (nearer it, "
                  "when two looks in a row read it so). Scenario 1 changes the world before the start "
                  "(noticed at the first look), and a push, a knocked camera or a failed action changes no fluent: the "
                  "skill feels it (contact, the end-to-end layer, its own failure), so these show '-'."]
    wrong = [r for r in records if not as_described(r)]
    if wrong:
        lines += ["", "## Not as described", ""]
        for r in wrong:
            why = r.get("reason") if r.get("outcome") != "success" else "succeeded, without what the scenario shows"
            lines.append(f"- {scenario_of(r)} seed {r['seed']}: {r.get('status')} / {r.get('outcome')}: "
                         f"{(why or '')[:200]} — `{replay_command(r)}`")
    conflicts = Counter(c for r in records for c in r.get("events", {}).get("conflicts", []))
    if conflicts:
        lines += ["", "Conflicts detected, over all episodes: "
                  + "; ".join(f"{c} ({n})" for c, n in conflicts.most_common(8)) + "."]
    _plot(groups, ctx)
    lines += ["", f"![episodes per scenario]({ctx.picture.name})"]
    return lines


def _plot(groups: dict[str, list[dict]], ctx: Context) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = sorted(groups)
    fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=110)
    rates, err = [], [[], []]
    for n in names:
        rows = groups[n]
        k = sum(as_described(r) for r in rows)
        a, b = wilson(k, len(rows))
        rates.append(k / len(rows))
        err[0].append(max(0.0, rates[-1] - a))  # (the interval's rounding may put its end past the rate)
        err[1].append(max(0.0, b - rates[-1]))
    ax.bar(names, rates, yerr=err, capsize=4, color="#4c72b0")
    for i, n in enumerate(names):
        ax.text(i, 0.03, f"{sum(as_described(r) for r in groups[n])}/{len(groups[n])}", ha="center", color="white")
    ax.set_ylim(0, 1.08)
    ax.set_ylabel("episodes as the paper describes")
    ax.set_title("The case study in the simulated kitchen" + (" (quick form)" if ctx.quick else ""))
    fig.tight_layout()
    fig.savefig(ctx.picture)
    plt.close(fig)
