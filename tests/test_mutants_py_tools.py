"""The mutation tooling's bookkeeping (tools/mutation/py_mutate.py, readme.py): rows of modules not
measured in this checkout are carried from the earlier summary with their own date, and the
table says so."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

TOOLS = Path(__file__).resolve().parents[1] / "tools" / "mutation"


def load(name):
    spec = importlib.util.spec_from_file_location(f"_mut_{name}", TOOLS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def row(k, ne):
    return {"tested": ne, "killed": k, "survived": ne - k, "no_tests": 0, "not_checked": 0, "equivalent_listed": 0,
            "generated_by_tool": ne, "non_equivalent": ne, "score": round(100.0 * k / ne, 1)}


def test_carry_over_keeps_earlier_rows_of_unmeasured_configured_modules_with_their_date(tmp_path):
    pm = load("py_mutate")
    prev = {"date": "2026-12-01 10:00 UTC", "commit": "a" * 40,
            "files": {"m/a.py": row(1, 2), "m/b.py": row(3, 4), "m/gone.py": row(5, 5),
                      "m/c.py": dict(row(2, 2), carried={"date": "2026-11-01 09:00 UTC", "commit": "b" * 40})}}
    p = tmp_path / "summary.json"
    p.write_text(json.dumps(prev))
    per = {"m/a.py": row(2, 2)}
    got = pm.carry_over(str(p), per, {"m/a.py", "m/b.py", "m/c.py"})
    assert sorted(got) == ["m/b.py", "m/c.py"]
    assert per["m/a.py"] == row(2, 2)                                   # measured now: this run's row
    assert per["m/b.py"]["carried"] == {"date": "2026-12-01 10:00 UTC", "commit": "a" * 40}
    assert per["m/c.py"]["carried"]["date"] == "2026-11-01 09:00 UTC"   # carried twice: still its own date
    assert "m/gone.py" not in per                                       # no longer configured: dropped
    assert pm.carry_over(str(tmp_path / "none.json"), per, set()) == []


def test_the_table_marks_a_carried_row_with_its_date_and_commit():
    rd = load("readme")
    summ = {"tool": "mutmut", "date": "2026-12-21 18:00 UTC", "commit": "c" * 40, "wall_seconds": 5.0,
            "load": ["1.0", "1.0", "1.0"],
            "files": {"m/a.py": row(2, 2), "m/b.py": dict(row(3, 4), carried={"date": "2026-12-01 10:00 UTC",
                                                                              "commit": "a" * 40})},
            "total": dict(row(5, 6), equivalent_listed=0)}
    lines = rd.table(summ, "py").splitlines()
    assert "| `m/a.py` | 2 | 2 | 100.0 % | 0 + 0 | 0 | 0 |" in lines
    assert f"| `m/b.py` (measured 2026-12-01 10:00 UTC, code of `{'a' * 12}`) | 3 | 4 | 75.0 % | 0 + 0 | 1 | 0 |" in lines
