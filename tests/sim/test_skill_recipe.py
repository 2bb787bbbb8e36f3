"""sim/README.md's recipe for a new skill works as written: the example skill registers and runs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.sim

README = Path(__file__).resolve().parents[2] / "sim" / "README.md"


def _recipe_code() -> str:
    text = README.read_text()
    section = text[text.index("## Adding a skill"):]
    section = section[:section.index("\n## ", 3)] if "\n## " in section[3:] else section
    code = re.search(r"```python\n(.*?)```", section, flags=re.S)
    assert code, "the recipe has a python example"
    return "\n".join(line[3:] if line.startswith("   ") else line for line in code.group(1).splitlines())


def test_the_recipe_s_skill_runs_at_the_table(kitchen):
    from kejia_bt.skills.base import SkillStatus
    from sim.skills.sequence import ArmSkill
    from sim.world import SapienWorld

    namespace: dict = {}
    exec(compile(_recipe_code(), str(README), "exec"), namespace)
    wipe = namespace["Wipe"]
    assert issubclass(wipe, ArmSkill) and wipe.name == "wipe"
    world = SapienWorld.around(kitchen, seed=0)
    world.skills.register("wipe", wipe)
    skill = world.skill("wipe(table)")
    skill.start("wipe(table)")
    hand = []
    for _ in range(2000):  # until the wipe is done (the tuck after it is the shared home(), tested elsewhere)
        status = skill.step()
        if status is not SkillStatus.RUNNING or skill.phase == "retract":
            break
        if skill.phase == "wipe":
            hand.append(world.robot.fk(world.robot.qpos()).p)
        world.step()
    assert status is SkillStatus.RUNNING and skill.phase == "retract", skill.failure
    assert [p.label for p in skill.steps][:2] == ["over the surface", "wipe"]
    table = world.kitchen.surface("table")
    swept = np.linalg.norm(np.asarray(hand[-1][:2]) - np.asarray(hand[0][:2]))
    assert 0.15 < swept < 0.25 and all(table.height < p[2] < table.height + 0.12 for p in hand)
    skill.stop()
    bad = world.skill("wipe(floor)")
    bad.start("wipe(floor)")
    for _ in range(200):
        status = bad.step()
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    assert status is SkillStatus.FAILURE and "no surface floor" in bad.failure
