"""The simulated kitchen's trial kinds for ``kejia eval`` (:mod:`kejia_bt.eval.trials`): one
skill, by a method, under a condition, in the kitchen of a seed. Registered in ``pyproject.toml``
(group ``kejia_bt.trials``); the simulator is imported when a trial runs, not here."""

from __future__ import annotations

from kejia_bt.eval.trials import TrialKind
from sim.trials import grasp, press

PRESS = TrialKind(
    "press",
    run=press.press_trial,
    methods=press.METHODS,
    conditions=press.CONDITIONS,
    params=press.PARAMS,
    description="press(button) on the shut oven with the cup inside; success: the oven heats (Table 2)",
)

GRASP = TrialKind(
    "grasp",
    run=grasp.grasp_trial,
    methods=grasp.METHODS,
    conditions=grasp.CONDITIONS,
    params=grasp.PARAMS,
    description="Algorithm 3 alone from near a small object's grasp position; graded by the final sideways "
                "distance (Table 1, Figs. 4-5)",
)
