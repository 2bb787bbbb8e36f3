"""Shared fixtures: paths of the shipped domains and of the tiny test domains."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOMAINS = ROOT / "domains"
FIXTURES = Path(__file__).resolve().parent / "fixtures"


@pytest.fixture
def kitchen() -> tuple[Path, Path]:
    return DOMAINS / "kitchen.lp", DOMAINS / "instances" / "popcorn.lp"


@pytest.fixture
def household() -> tuple[Path, Path]:
    return DOMAINS / "household.lp", DOMAINS / "instances" / "coffee.lp"


@pytest.fixture
def lights() -> tuple[Path, Path]:
    return FIXTURES / "lights.lp", FIXTURES / "lights_instance.lp"
