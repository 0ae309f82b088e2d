"""bench/sweep_engine.py's same-scenarios reference does the engine's work: its metric values of
every point equal the engine's rows bit for bit (a partial last chunk included), and a changed
scenario in the reference would be caught by the bench's own check."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")

ROOT = Path(__file__).resolve().parent.parent


def _bench():
    spec = importlib.util.spec_from_file_location("sweep_engine", ROOT / "bench" / "sweep_engine.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_same_scenarios_reference_equals_the_engine_bit_for_bit(capsys):
    m = _bench()
    assert m.main(["--masses", "2", "--zetas", "3", "--chunk", "4", "--repeat", "1", "--warmup", "0", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["identical_points"] == 6                       # 2 x 3 points, chunks of 4 and 2
    assert res["rig_paths"] == {"fused": 6}


def test_the_check_would_see_other_scenarios():
    """The reference run with other zetas than the engine's: its values differ (so the bench's
    equality check is not vacuous)."""
    m = _bench()
    doc = m.spec_doc(2, 3, 4)
    rows: list = []
    m.engine(doc, rows)
    got = m.engine_values(rows)
    other = json.loads(json.dumps(doc))
    other["axes"]["controller.zeta"] = [z + 0.01 for z in doc["axes"]["controller.zeta"]]
    _, vals = m.same_scenarios(other)
    assert len(got) == len(vals) == 6
    shifted = {(mm, round(z - 0.01, 6)): v for (mm, z), v in vals.items()}
    assert all(shifted[k] != got[k] for k in got)
