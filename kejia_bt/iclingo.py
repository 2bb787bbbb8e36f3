"""Run a domain and instance standalone, as clingo's own application does (``#include <incmode>``).

``python -m clingo`` (pyclingo) replaces clingo's main loop with "ground base, solve" and so
ignores incremental mode; this is clingo's default application, which honours it::

    python -m kejia_bt.iclingo domains/kitchen.lp domains/instances/popcorn.lp
"""

import sys

from clingo.application import Application, clingo_main


class _IClingo(Application):
    program_name = "kejia-iclingo"


def main(argv: list[str] | None = None) -> int:
    return clingo_main(_IClingo(), sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
