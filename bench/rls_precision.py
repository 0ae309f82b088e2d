"""Resets and tracking errors of every thesis run in float and double (the RLS numerics table).

For each experiment of chapter 5 (thesis_5_2, 5_3, 5_4_1, 5_4_2) and each variant, run the
shipped scenario in both host builds of the C core and print, per joint: the covariance
resets/scalings of the run (samples with the IJC_ST_AD_COV status bit) and the largest
joint-side position error [mrad].  ``--json FILE`` writes the table.

    .venv/bin/python bench/rls_precision.py [--fact FORM] [--json out.json]
"""
from __future__ import annotations

import argparse
import warnings
import json
import sys
import tomllib

import numpy as np

from ijc_rt.core.constants import St
from ijc_rt.studies import thesis_runs as TR


def variants(exp: str) -> list[str]:
    raw = tomllib.loads((TR.S.SCENARIO_DIR / TR.FILES[exp]).read_text(encoding="utf-8"))
    return list(raw.get("variants", {}))


def measure(exp: str, variant: str, precision: str, form: str | None) -> dict[str, list[float]]:
    over: dict = {"controller": {"precision": precision}}
    if form is not None:
        over["controller"]["adaptive"] = {"fact": form}
    s = TR.scenario(exp, variant, over)
    r = TR.S.run(s, progress=False)
    st = np.asarray(r.log.status)[:, 0, :]
    resets = [int(np.count_nonzero(st[:, j] & int(St.AD_COV))) for j in range(st.shape[1])]
    e = TR.errors(r)
    err = [1e3 * e.max(j + 1, 0.0) for j in range(st.shape[1])]
    return {"resets": resets, "err_mrad": err}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json")
    ap.add_argument("--fact", default=None)
    ap.add_argument("--exp", nargs="*", default=list(TR.FILES))
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")     # the 5.4 runs warn about the stroke: not the point here
    rows = []
    for exp in a.exp:
        for v in variants(exp):
            d = measure(exp, v, "double", a.fact if v != "fixed" else None)
            f = measure(exp, v, "float", a.fact if v != "fixed" else None)
            rows.append({"exp": exp, "variant": v, "double": d, "float": f})
            print(f"{exp:6s} {v:14s} resets d {d['resets']} f {f['resets']}  "
                  f"err d {[round(x, 3) for x in d['err_mrad']]} f {[round(x, 3) for x in f['err_mrad']]}",
                  flush=True)
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
