"""In the simulated kitchen with two cups, "the red cup" is the cup the head camera sees red.

``KejiaKitchenTwoCups-v1`` (sim/env/two_cups.py) adds a red cup to the table; the instance
(fixtures/two_cups_seen.lp) states no colours. The robot looks once; perception names each
detected object's colour from its pixels, the belief reports them as the symbolic world's static
facts (``colour(O,C)``), and the dialogue layer reads the descriptions with them.
"""

from __future__ import annotations

import pytest

from kejia_bt.nlu import NoReferentError, parse_command

from .conftest import DOMAINS, FIXTURES

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

KITCHEN = DOMAINS / "kitchen.lp"
TWO_CUPS = FIXTURES / "two_cups_seen.lp"


@pytest.fixture(scope="module")
def world():
    import gymnasium as gym

    import sim.env.two_cups as two_cups
    from sim.perception import TEMPLATES
    from sim.perception.colour import in_colour
    from sim.world import SapienWorld

    env = gym.make(two_cups.ENV_ID, obs_mode="none")
    w = SapienWorld(str(KITCHEN), str(TWO_CUPS), env=env, seed=0)
    # the robot's models: the spare cup is the cup's shape in the spare cup's colour
    w.belief.templates = {**TEMPLATES, "spare_cup": in_colour(TEMPLATES["cup"], two_cups.SPARE_CUP_RGB)}
    w.perceive()
    yield w
    w.close()


def test_the_belief_reports_the_colours_seen(world):
    state = world.perceive()
    assert {"on(cup,table)", "on(spare_cup,table)"} <= set(state.fluents)
    seen = world.belief.attributes()
    assert "colour(spare_cup,red)" in seen and "colour(cup,blue)" in seen
    assert "colour(pen,pink)" in seen and "colour(box,teal)" in seen


def test_the_red_cup_is_the_one_seen_red(world):
    seen = world.belief.attributes()
    assert parse_command("pick up the red cup", KITCHEN, TWO_CUPS, attributes=seen).goals == ["inagent(spare_cup)"]
    assert parse_command("put the blue cup on the counter", KITCHEN, TWO_CUPS,
                         attributes=seen).goals == ["on(cup,counter)"]
    with pytest.raises(NoReferentError):  # nothing in the instance says which cup is red
        parse_command("pick up the red cup", KITCHEN, TWO_CUPS)
