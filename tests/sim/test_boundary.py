"""kejia_bt never imports the simulator (sapien, mani_skill, torch) at import time."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_kejia_bt_and_its_cli_import_no_simulator():
    code = (
        "import sys, kejia_bt, kejia_bt.cli, kejia_bt.world\n"
        "kejia_bt.cli.build_parser()\n"
        "bad = sorted(m for m in ('sapien', 'mani_skill', 'torch', 'sim') if m in sys.modules)\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "", f"imported at import time: {out.stdout.strip()}"
