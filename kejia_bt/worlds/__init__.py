"""Worlds the executive can run in, by kind (:mod:`.registry`): ``symbolic`` is pure Python and
built in; ``sapien`` lives in ``sim/`` and comes in as a plugin (``sim/plugin.py``)."""
