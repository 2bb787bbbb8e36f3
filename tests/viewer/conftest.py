"""Shared by the episode tests: recorded symbolic runs, and a headless Chromium for the viewer.

The browser is Debian's ``chromium`` (scripts/system.d/40-chromium.sh installs it); where it
is missing the browser tests skip with a reason, except under CI (``$CI`` set), where they fail.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from kejia_bt.cli import main
from kejia_bt.episode.replay import fresh_planners

ROOT = Path(__file__).resolve().parents[2]
TREE = ROOT / "trees" / "popcorn.xml"
SCENARIOS = ROOT / "scenarios"
SCENARIO3 = SCENARIOS / "scenario3_door_closed_before_put_in.toml"


def record(tmp: Path, scenario: Path | None = SCENARIO3, *extra: str, name: str = "run.jsonl") -> Path:
    """Run the popcorn tree symbolically and return its episode record."""
    log = tmp / name
    argv = ["run", str(TREE), "--log", str(log), *extra]
    if scenario is not None:
        argv += ["--scenario", str(scenario)]
    with fresh_planners():  # as kejia run in a new process
        assert main(argv) in (0, 1)
    return log


@pytest.fixture(scope="session")
def scenario3_episode(tmp_path_factory) -> Path:
    return record(tmp_path_factory.mktemp("episode"))


@pytest.fixture(scope="session")
def browser():
    from kejia_bt.viewer.headless import Browser, BrowserError, find_chromium

    if find_chromium() is None:
        message = "Debian's chromium is not installed (scripts/system.d/40-chromium.sh installs it; make test runs it)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    try:
        b = Browser()
    except BrowserError as exc:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"chromium does not start here: {exc}")
    yield b
    b.close()
