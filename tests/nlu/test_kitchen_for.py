"""Which simulated kitchen ``kejia run --world sapien`` makes for an instance, and how the robot
knows its things (issue 17's kitchen with two cups).

Each kitchen env declares its objects in ``sim/env/contents.py``; the world makes the kitchen
whose objects cover the instance's (the fewest others: the popcorn instance gets the default
kitchen), and refuses, in one line, an instance with objects no kitchen has. An object a kitchen
declares like another (the spare cup: the cup's shape, in red) is perceived by that one's model,
round like the cup. The declarations and the models are plain data, loaded here from their files:
no simulator is imported (``import sim`` loads SAPIEN), except in the one test through the CLI.
"""

from __future__ import annotations

import importlib.util
import sys

import pytest

from kejia_bt.errors import KejiaError

from .conftest import DOMAINS, FIXTURES, ROOT


def _load(name: str, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # (dataclasses look their module up)
    spec.loader.exec_module(module)
    return module


contents = _load("kejia_contents_under_test", ROOT / "sim" / "env" / "contents.py")
frame = _load("kejia_frame_under_test", ROOT / "sim" / "perception" / "frame.py")
colour = _load("kejia_colour_under_test_k", ROOT / "sim" / "perception" / "colour.py")


def _objects(instance) -> list[str]:
    from kejia_bt.planning.planner import Planner

    return [o for (o,) in Planner(DOMAINS / "kitchen.lp", instance).static("object", 1)]


def test_the_popcorn_instance_gets_the_default_kitchen():
    objects = _objects(DOMAINS / "instances" / "popcorn.lp")
    assert contents.kitchen_for(objects).env_id == "KejiaKitchen-v1"
    assert contents.kitchen_for(_objects(DOMAINS / "instances" / "popcorn_flat.lp")).env_id == "KejiaKitchen-v1"
    assert contents.kitchen_for(["cup"]).env_id == "KejiaKitchen-v1"  # fewer objects: the kitchen has more


def test_an_instance_with_the_spare_cup_gets_the_kitchen_with_two_cups():
    kitchen = contents.kitchen_for(_objects(FIXTURES / "two_cups_seen.lp"))
    assert kitchen.env_id == "KejiaKitchenTwoCups-v1" and kitchen.module == "sim.env.two_cups"
    assert kitchen.models == {"spare_cup": ("cup", contents.SPARE_CUP_RGB)}


def test_the_choice_is_by_the_declarations():
    a = contents.Contents("A-v1", "a", ("cup", "mug"))
    b = contents.Contents("B-v1", "b", ("cup", "plate"))
    c = contents.Contents("C-v1", "c", ("cup", "mug", "plate"))
    assert contents.kitchen_for(["mug"], kitchens=(a, b, c)).env_id == "A-v1"
    assert contents.kitchen_for(["mug", "plate"], kitchens=(a, b, c)).env_id == "C-v1"
    with pytest.raises(KejiaError, match=r"^x\.lp: no simulated kitchen has all of mug and plate \(the kitchens"):
        contents.kitchen_for(["mug", "plate"], "x.lp", kitchens=(a, b))


def test_objects_no_kitchen_has_are_named_in_one_line():
    with pytest.raises(KejiaError) as exc:
        contents.kitchen_for(["cup", "mug", "plate"], "mugs.lp")
    message = str(exc.value)
    assert message.startswith("mugs.lp: no simulated kitchen has mug and plate (the kitchens have KejiaKitchen-v1: ")
    assert "\n" not in message and "spare_cup" in message


def test_a_model_made_from_the_cups_is_round_like_the_cup():
    cup = frame.TEMPLATES["cup"]
    spare = colour.in_colour(cup, contents.SPARE_CUP_RGB)
    assert spare.round and spare.length == cup.length and spare.hue != cup.hue
    models = {**frame.TEMPLATES, "spare_cup": spare}
    assert frame.Template.of("spare_cup", models).round and not frame.Template.of("box", models).round
    assert frame.Template.of("spare_cup") is None and frame.Template.of(None, models) is None
    assert frame.ROUND == ("cup", "bottle")  # the default objects that are round, by their models


def test_kejia_run_refuses_a_kitchen_that_is_not_there(tmp_path, capsys):
    pytest.importorskip("mani_skill", reason="the sim extra (sapien, mani-skill) is not installed")
    from kejia_bt.cli import main

    (tmp_path / "mugs.lp").write_text(
        "place(table). place(counter). oven(oven). located(oven,counter). button(button,oven).\n"
        "object(cup). food(corn,cup). object(mug).\n"
        "h(robot_at(table),0). h(on(cup,table),0). h(outagent(cup),0). h(on(mug,table),0). h(outagent(mug),0).\n"
        "h(door_close(oven),0).\ngoal(cooked(corn)).\n")
    tree = tmp_path / "mugs.xml"
    tree.write_text(
        '<root BTCPP_format="4" main_tree_to_execute="T"><BehaviorTree ID="T">'
        f'<Plan name="p" domain="{DOMAINS / "kitchen.lp"}" instance="mugs.lp" goal="cooked(corn)"/>'
        "</BehaviorTree></root>\n")
    assert main(["run", str(tree), "--world", "sapien"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no simulated kitchen has mug (the kitchens have" in err and "Traceback" not in err
