"""The weights the paper's end-to-end experiments run with, and how each is made.

Table 1's ablations, Fig. 4's sweep over the number of pictures and Fig. 5's pretrained network
are each a ``kejia collect`` and a ``kejia train`` away from nothing. :data:`RECIPES` lists them
per experiment; ``kejia experiment NAME --weights`` makes the missing ones (the data files in
``--data``, default a folder under the system's temporary directory), each with its provenance
beside it (the commands, the data's seed, the commits, the accuracies), into
``sim/end_to_end/weights/paper/``. The full method's weights are the shipped ones
(``sim/end_to_end/weights/TARGET.pt``: 3000 pictures, every randomisation).
"""

from __future__ import annotations

import shlex
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from sim.trials.grasp import PAPER_WEIGHTS, SMALL

#: what each of Table 1's ablations leaves out of the data (the flags of kejia collect)
ABLATIONS = {"no_background": ("--no-background", "--no-light"), "no_gripper_view": ("--no-gripper",),
             "no_camera": ("--no-camera",)}
FIG4_IMAGES = (250, 500, 1000, 2000, 5000)  # (3000: the shipped weights)
FIG4_TARGET = FIG5_TARGET = "bottle"
PRETRAINED_FROM = "cup"  # Fig. 5's pretrained network starts from the cup's weights (another target)
FINE_TUNE_LR = 1e-4  # (the paper's 1e-6 moves Adam's weights by ~1e-6 a step: nothing in two minutes here)


@dataclass(frozen=True)
class Recipe:
    """One weights file: the data it is trained on (a kejia collect: its file name and flags)
    and the training (kejia train's flags besides the data and --out)."""

    out: str  # the weights' file name in PAPER_WEIGHTS
    data: str  # the data file's name in the data folder
    collect: tuple[str, ...]
    train: tuple[str, ...] = ()

    @property
    def path(self) -> Path:
        return PAPER_WEIGHTS / self.out


#: the pen is trained from the cup's weights of the same method, at the rate from scratch (as its
#: shipped weights are: pretraining on another target, Section 6.3). From scratch its thin shape,
#: a few pixels beside the palm, often left the start dead (the previous move alone learnt) and
#: the network weak: pen kitchens 2, 5, 8 (30 starts, the camera moved), within 5 mm 23/30
#: from the cup's weights, 15/30 from scratch (22/30 at the camera's narrower 0.8 rad field)
PEN_FROM = "cup"
PEN_LR = 1e-3


def pen_start(method: str) -> tuple[str, ...]:
    """kejia train's flags that start the pen's weights of ``method`` from the cup's."""
    from sim.end_to_end.network import shipped

    start = shipped(PEN_FROM) if method == "full" else PAPER_WEIGHTS / f"{PEN_FROM}_{method}.pt"
    return ("--pretrained", str(start), "--lr", str(PEN_LR))


def _table1() -> list[Recipe]:
    return [Recipe(f"{t}_{m}.pt", f"{t}_{m}.h5", (t, "--images", "3000", "--seed", "0", *flags),
                   pen_start(m) if t == "pen" else ())
            for t in SMALL for m, flags in ABLATIONS.items()]


#: Fig. 4's weights are trained alike: as many pictures shown as the full method's 30 epochs of
#: 3000 (more epochs on fewer pictures). At 30 epochs each, 1000 pictures saw a third of the
#: full method's steps (validation 77.0 % vs 84.2 %). kejia train's 110 s time limit cut the
#: small files short too (1000 pictures: 46 of its 90 epochs, 36,800 pictures shown against the
#: full method's 69,600): Fig. 4's limit is :data:`FIG4_TIME_LIMIT`, a guard only
FIG4_SHOWN = 30 * 3000
FIG4_TIME_LIMIT = 400.0


def fig4_epochs(images: int) -> int:
    return max(30, round(FIG4_SHOWN / images))


def _fig4() -> list[Recipe]:
    t = FIG4_TARGET
    return [Recipe(f"{t}_full_{n}.pt", f"{t}_full_5000.h5", (t, "--images", "5000", "--seed", "0"),
                   ("--images", str(n), "--epochs", str(fig4_epochs(n)), "--time-limit", str(FIG4_TIME_LIMIT)))
            for n in FIG4_IMAGES]


def _fig5() -> list[Recipe]:
    from sim.end_to_end.network import shipped

    t = FIG5_TARGET
    return [Recipe(f"{t}_pretrained.pt", f"{t}_full_5000.h5", (t, "--images", "5000", "--seed", "0"),
                   ("--images", "3000", "--pretrained", str(shipped(PRETRAINED_FROM)), "--lr", str(FINE_TUNE_LR)))]


RECIPES = {"table1": _table1, "fig4": _fig4, "fig5": _fig5}


def default_data_folder() -> Path:
    return Path(tempfile.gettempdir()) / "kejia-experiment-data"


def missing(experiment: str) -> list[Recipe]:
    return [r for r in RECIPES.get(experiment, list)() if not r.path.is_file()]


def make(experiment: str, data: Path | None = None, *, force: bool = False, progress: bool = True) -> list[Path]:
    """Make the weights ``experiment`` needs (the missing ones; every one with ``force``);
    returns the files written. Each step is a ``kejia`` command, printed before it runs."""
    todo = RECIPES.get(experiment, list)() if force else missing(experiment)
    folder = Path(data) if data else default_data_folder()
    folder.mkdir(parents=True, exist_ok=True)
    PAPER_WEIGHTS.mkdir(parents=True, exist_ok=True)
    written = []
    for k, r in enumerate(todo, 1):
        h5 = folder / r.data
        quiet = () if progress else ("--quiet",)
        if not h5.is_file():
            _kejia(["collect", *r.collect, "--out", str(h5), *quiet], f"[{k}/{len(todo)}] data for {r.out}")
        _kejia(["train", str(h5), *r.train, "--out", str(r.path), *quiet], f"[{k}/{len(todo)}] {r.out}")
        written.append(r.path)
    return written


def _kejia(args: list[str], what: str) -> None:
    command = ["kejia", *args]
    print(f"{what}: {' '.join(shlex.quote(a) for a in command)}", file=sys.stderr, flush=True)
    t = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", "import sys; from kejia_bt.cli import main; sys.exit(main())", *args])
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed (exit {done.returncode})")
    print(f"  {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
