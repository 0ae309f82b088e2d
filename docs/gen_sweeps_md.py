"""Regenerate the key tables of docs/sweeps.md from the sweep file spec (ijc_rt/sweep/spec.py).

Each ``<!-- table: NAME -->`` ... ``<!-- end -->`` region is rewritten from the dicts of
:mod:`ijc_rt.sweep.spec` (``SWEEP_FIELDS``, ``DIST_FIELDS``, ``VARIANT_FIELDS``,
``REPORT_FIELDS``, ``METRICS``/``METRIC_DOCS``), so the document cannot drift from the parser
(``tests/test_sweep_docs.py`` checks that it did not).  Run: ``python docs/gen_sweeps_md.py``
(``--check``: exit 1 when the file is stale).
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

from ijc_rt.sweep import spec as S

DOC = Path(__file__).resolve().with_name("sweeps.md")


def tables() -> dict[str, list[str]]:
    """Every generated table by name, as Markdown lines."""
    out = {"sweep": ["| key | type | default | meaning |", "|---|---|---|---|"]
           + [f"| `{k}` | {t} | {d} | {m} |" for k, (t, d, m) in S.SWEEP_FIELDS.items()],
           "dist": ["| field | meaning |", "|---|---|"] + [f"| `{k}` | {m} |" for k, m in S.DIST_FIELDS.items()],
           "variant": ["| field | meaning |", "|---|---|"]
           + [f"| `{k}` | {m} |" for k, m in S.VARIANT_FIELDS.items()],
           "report": ["| key | meaning |", "|---|---|"] + [f"| `{k}` | {m} |" for k, m in S.REPORT_FIELDS.items()],
           "metrics": ["| metric | columns | unit | meaning |", "|---|---|---|---|"]
           + [f"| `{k}` | {'`' + k + '_j1` `_j2` `_j3`' if pj else '`' + k + '`'} | {u} | {S.METRIC_DOCS.get(k, '')} |"
              for k, (pj, u) in S.METRICS.items()]}
    return out


def regenerate(text: str) -> str:
    """``text`` with every generated region rewritten (prose kept)."""
    tabs = tables()

    def sub(m: re.Match[str]) -> str:
        return f"<!-- table: {m.group(1)} -->\n" + "\n".join(tabs[m.group(1)]) + "\n<!-- end -->"

    return re.sub(r"<!-- table: (\w+) -->\n.*?<!-- end -->", sub, text, flags=re.S)


if __name__ == "__main__":
    new = regenerate(DOC.read_text(encoding="utf-8"))
    if "--check" in sys.argv:
        sys.exit(0 if new == DOC.read_text(encoding="utf-8") else 1)
    DOC.write_text(new, encoding="utf-8")
