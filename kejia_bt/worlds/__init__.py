"""Worlds the executive can run in. ``symbolic`` is pure Python; ``sapien`` lives in ``sim/``."""
