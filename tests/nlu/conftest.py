"""Worlds the dialogue tests understand commands in: (domain, instance) pairs."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOMAINS = ROOT / "domains"
FIXTURES = Path(__file__).resolve().parent / "fixtures"

WORLDS = {
    "kitchen": (DOMAINS / "kitchen.lp", None),  # the lexicon's default instance: instances/popcorn.lp
    "popcorn": (DOMAINS / "kitchen.lp", DOMAINS / "instances" / "popcorn.lp"),
    "two_cups": (DOMAINS / "kitchen.lp", FIXTURES / "two_cups.lp"),
    "household": (DOMAINS / "household.lp", DOMAINS / "instances" / "coffee.lp"),
}
