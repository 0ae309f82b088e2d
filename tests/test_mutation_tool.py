"""tools/mutation/c_mutate.py: which surviving mutants an entry of equivalent_c.txt explains.

An entry names one mutant by file, line and mutated text.  When an edit elsewhere moved the line,
the entry is found by its text alone (and a warning asks for the line number); but a mutated text
such as ``if (0==1) return u->flags;`` is the mutant of many lines, so an entry whose own line
still yields its text must not explain a mutant of another line (it did once: the entry for
ijc_rls.c line 262 hid the killable mutant of line 285)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TEXT = "if (0==1) return u->flags;"


@pytest.fixture()
def cm(monkeypatch: pytest.MonkeyPatch):
    spec = importlib.util.spec_from_file_location("c_mutate_under_test", ROOT / "tools" / "mutation" / "c_mutate.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # a fake source: the entry's original line (262) and another line with the same mutant (285)
    src = [""] * 300
    src[261] = "if (!ijc_finite(a)) return u->flags;"
    src[284] = "if (!ijc_finite(u->th[i])) return u->flags;"
    monkeypatch.setitem(mod._SRC_LINES, "fake.c", src)
    return mod


def result(line: int, orig: str) -> dict:
    return {"file": "fake.c", "id": line, "line": line, "orig": orig, "mutant": TEXT}


def test_entry_explains_its_own_mutant_only(cm) -> None:
    eq = {("fake.c", 262, TEXT): "reason"}
    cm._CURRENT.update({("fake.c", 262, TEXT), ("fake.c", 285, TEXT)})
    assert cm.is_listed(eq, result(262, "if (!ijc_finite(a)) return u->flags;"))
    assert not cm.is_listed(eq, result(285, "if (!ijc_finite(u->th[i])) return u->flags;"))


def test_moved_entry_found_by_text_with_a_warning(cm, capsys: pytest.CaptureFixture[str]) -> None:
    # the source changed: line 262 no longer yields the text, the original line is now line 285
    eq = {("fake.c", 262, TEXT): "reason"}
    cm._CURRENT.add(("fake.c", 285, TEXT))
    assert cm.is_listed(eq, result(285, "if (!ijc_finite(u->th[i])) return u->flags;"))
    assert "update its line number" in capsys.readouterr().err
