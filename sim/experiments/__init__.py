"""The paper's experiments (Section 7) re-run in the simulated kitchen: ``kejia experiment NAME``.

Each experiment is a suite of ``kejia eval`` (``bench/suites/...``: it runs on Ray in parallel,
resumes after a crash or Ctrl-C, and scales to a cluster with ``--address``) and a report that
puts our figures beside the paper's: ``bench/results/paper/NAME.md`` and ``NAME.png``, with the
command, the seeds and the commit. ``--quick`` runs a reduced suite in minutes (for CI-sized
checks); its report says so.

An experiment is an :class:`Experiment` in :data:`EXPERIMENTS`; its module has
``report(records, context) -> list[str]`` (the Markdown lines after the common header; it draws
its figure to ``context.picture``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SUITES = ROOT / "bench" / "suites"
RESULTS = ROOT / "bench" / "results" / "paper"


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str  # what the paper calls it
    suite: Path
    quick: Path
    module: str  # sim.experiments.<module>: its report()


EXPERIMENTS = {e.name: e for e in (
    Experiment("table1", "Table 1: grasp quality of the end-to-end layer by method (Section 7.1)",
               SUITES / "paper" / "table1.toml", SUITES / "paper" / "table1_quick.toml", "table1"),
    Experiment("fig4", "Fig. 4: grasp quality against the number of training pictures (Section 7.1)",
               SUITES / "paper" / "fig4.toml", SUITES / "paper" / "fig4_quick.toml", "fig4"),
    Experiment("fig5", "Fig. 5: grasp quality against the start's distance, with and without pretrained weights "
                       "(Section 7.1)",
               SUITES / "paper" / "fig5.toml", SUITES / "paper" / "fig5_quick.toml", "fig5"),
    Experiment("table2", "Table 2: pressing the oven's heat button (Section 7.2)",
               SUITES / "paper" / "table2.toml", SUITES / "paper" / "table2_quick.toml", "table2"),
    Experiment("case-study", "The case study: popcorn under scenarios 1-6 (Section 7.3)",
               SUITES / "case_study.toml", SUITES / "case_study_quick.toml", "case_study"),
)}
