"""What each simulated kitchen has: its env id and the objects it puts in the scene.

Each kitchen env declares its contents here (``sim/env/kitchen.py``: :data:`KITCHEN`,
``sim/env/two_cups.py``: :data:`TWO_CUPS`; the env's ``objects`` are these, which the sim tests
check), and :class:`sim.world.SapienWorld` makes the kitchen whose objects cover the instance's
(:func:`kitchen_for`). This module imports nothing of the simulator (``import sim`` loads SAPIEN),
so what a kitchen has, and which kitchen an instance gets, can be read without building one.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from kejia_bt.errors import KejiaError


@dataclass(frozen=True)
class Contents:
    """A kitchen env, the module that registers it, and the objects in it (the constants of the
    instance's ``object(O)``).

    ``models``: an object with no model of its own among perception's templates
    (:data:`sim.perception.TEMPLATES`), as (the object whose model has its shape, its colour as
    RGB in 0..1): the spare cup is the cup's shape in red.
    """

    env_id: str
    module: str
    objects: tuple[str, ...]
    models: Mapping[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)


#: the default kitchen: the popcorn case study's cup, bottle, pen and box
KITCHEN = Contents("KejiaKitchen-v1", "sim.env.kitchen", ("cup", "bottle", "pen", "box"))
#: the second cup's colour (the first is blue)
SPARE_CUP_RGB = (0.90, 0.10, 0.14)
#: the kitchen with a second cup, a red one, on the table (issue 17)
TWO_CUPS = Contents("KejiaKitchenTwoCups-v1", "sim.env.two_cups", (*KITCHEN.objects, "spare_cup"),
                    {"spare_cup": ("cup", SPARE_CUP_RGB)})
#: every kitchen, the default first
KITCHENS: tuple[Contents, ...] = (KITCHEN, TWO_CUPS)


def kitchen_for(objects: Iterable[str], where: str = "the instance",
                kitchens: Iterable[Contents] = KITCHENS) -> Contents:
    """The kitchen whose objects cover ``objects`` (an instance's), the one with the fewest
    objects the instance does not name (of those, the first): the popcorn instance's cup, bottle,
    pen and box are the default kitchen, an instance with ``spare_cup`` the kitchen with two cups.

    Raises:
        KejiaError: no kitchen has all of them (one line naming the objects none has).
    """
    wanted = set(objects)
    kitchens = tuple(kitchens)
    covering = [k for k in kitchens if wanted <= set(k.objects)]
    if covering:
        return min(covering, key=lambda k: len(set(k.objects) - wanted))
    everywhere = {o for k in kitchens for o in k.objects}
    missing = sorted(wanted - everywhere)
    if missing:
        what = f"no simulated kitchen has {_listed(missing)}"
    else:  # each is in some kitchen, but no kitchen has them all
        what = f"no simulated kitchen has all of {_listed(sorted(wanted))}"
    has = "; ".join(f"{k.env_id}: {', '.join(k.objects)}" for k in kitchens)
    raise KejiaError(f"{where}: {what} (the kitchens have {has})")


def _listed(names: list[str]) -> str:
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


__all__ = ["KITCHEN", "KITCHENS", "SPARE_CUP_RGB", "TWO_CUPS", "Contents", "kitchen_for"]
