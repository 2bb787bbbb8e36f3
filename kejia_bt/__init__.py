"""KeJia-BT: ASP plans compiled into behaviour trees that replan when people get in the way.

Importing the package needs neither a simulator nor torch: the planner, the compiler, the
executive and the CLI stand on clingo and py_trees alone; ``sim/`` and the learning code are
imported lazily where they are used.
"""

__version__ = "0.1.0"
