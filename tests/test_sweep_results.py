"""Today's sweep engine gives the rows the engine gave before its rework (cached designs,
tables re-read per point, copy-on-write documents), bit for bit: the reference rows in
``tests/data/sweep_reference.json`` were written by the engine of commit d9d15a1
(``tests/sweep_reference.py``)."""
from __future__ import annotations

import json

import pytest

pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sweep_reference as REF  # noqa: E402

from ijc_rt.sweep.batch import clear_caches  # noqa: E402


@pytest.fixture(scope="module")
def now() -> dict:
    clear_caches()
    return REF.run_all()


@pytest.mark.parametrize("name", sorted(REF.DOCS))
def test_rows_equal_the_saved_rows_of_the_previous_engine(now, name):
    saved = json.loads(REF.DATA.read_text())[name]
    rows = now[name]
    assert [r["point"] for r in rows] == [r["point"] for r in saved]
    for got, want in zip(rows, saved):
        # an error row's reason now also names the exception type and where (issue 22)
        keys = set(want) - ({"reason"} if want["status"] == "error" else set())
        assert {k: got[k] for k in keys} == {k: want[k] for k in keys}, f"{name} point {want['point']}"


def test_the_reference_covers_refusals_and_every_sweep_kind():
    saved = json.loads(REF.DATA.read_text())
    statuses = {r["status"] for rows in saved.values() for r in rows}
    assert statuses == {"ok", "refused"}
    assert sum(len(v) for v in saved.values()) == 40
