"""docs/tuning.md: every command output and table in it is what the commands print today."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_tuning_walkthrough_outputs_are_current():
    r = subprocess.run([sys.executable, str(ROOT / "docs" / "gen_tuning_md.py"), "--check"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
