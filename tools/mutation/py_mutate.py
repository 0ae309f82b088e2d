#!/usr/bin/env python3
"""Mutation testing of the Python modules that hold the claims, with mutmut.

Run by ``make mutate-py`` (mk/mutate.mk).  The modules and their oracle (targeted test files)
are set in ``[tool.mutmut]`` of pyproject.toml; mutmut copies the package to
``out/mutation/py/mutants/``, records which test reaches which function, and runs only those
tests against each mutant (``-x``: the first failure kills).  mutmut keeps its results in the
``.meta`` files beside the copies, so an interrupted run resumes (``--fresh`` starts over).

``--files ijc_rt/design/gains.py ...`` runs a subset (the others keep their earlier results).
Afterwards ``OUT/summary.json`` holds killed / survived / equivalent per file and
``OUT/survivors.txt`` the diff of every survivor that ``tools/mutation/equivalent_py.txt``
does not explain.  A mutant that no selected test reaches ("no tests") counts as a survivor.
Exit status: 0 done, 2 bad input, 1 mutmut failed (its clean run of the tests failed, say).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import glob
import json
import os
import shutil
import subprocess
import sys
import time
import tomllib

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
HERE = os.path.dirname(os.path.abspath(__file__))
KILLED = {1, 3, 36, 37, -24, 24, 152, 255, -11, -9}  # killed, timeout, segfault (mutmut's codes)
SURVIVED = {0: "survived", 33: "no tests", 5: "no tests"}


def mutmut_exe() -> str:
    exe = shutil.which("mutmut", path=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    if not exe:
        print("mutate-py: mutmut not found (pip install '.[mutation]')", file=sys.stderr)
        sys.exit(2)
    return exe


def module_glob(path: str) -> str:
    mod = path[:-3].replace("/", ".") if path.endswith(".py") else path.rstrip("/").replace("/", ".")
    return mod + ".*"


def load_equivalents() -> dict[str, str]:
    eq: dict[str, str] = {}
    p = os.path.join(HERE, "equivalent_py.txt")
    if os.path.exists(p):
        for raw in open(p, encoding="utf-8"):
            if raw.strip() and not raw.startswith("#"):
                name, _, reason = raw.rstrip("\n").partition("\t")
                if not reason:
                    sys.exit(f"mutate-py: {p}: expected mutant<TAB>reason: {raw!r}")
                eq[name.strip()] = reason
    return eq


def pending_names(mdir: str, files: list[str], sample: int) -> list[str] | None:
    """Mutants of ``files`` without a result or that survived (None: not generated yet)."""
    out: list[str] = []
    for f in files:
        paths = [f] if f.endswith(".py") else sorted(
            os.path.relpath(p, mdir)[:-5] for p in glob.glob(os.path.join(mdir, f, "**", "*.py.meta"), recursive=True))
        for rel in paths:
            meta = os.path.join(mdir, rel + ".meta")
            if not os.path.exists(meta):
                return None
            keys = sorted(json.load(open(meta, encoding="utf-8"))["exit_code_by_key"].items())
            if sample and len(keys) > sample:
                import random
                keys = sorted(random.Random(rel).sample(keys, sample))
            out += [k for k, code in keys if code is None or code in SURVIVED]
    return out


def git_commit() -> str:
    """The last commit that changed ijc_rt/ (the code measured), +dirty-ijc_rt with local edits."""
    p = subprocess.run(["git", "-C", ROOT, "log", "-1", "--format=%H", "--", "ijc_rt"], capture_output=True, text=True)
    head = p.stdout.strip() or "unknown"
    d = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--", "ijc_rt"], capture_output=True, text=True)
    return head + ("+dirty-ijc_rt" if d.stdout.strip() else "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", default="", help="space-separated module paths (default: all configured)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "mutation", "py"))
    ap.add_argument("-j", "--jobs", type=int, default=1)
    ap.add_argument("--sample", type=int, default=0,
                    help="at most this many mutants per module, fixed seed (0: all)")
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args(argv)
    cfg = tomllib.load(open(os.path.join(ROOT, "pyproject.toml"), "rb"))["tool"]["mutmut"]
    mdir = os.path.join(ROOT, cfg["mutants_dir"])
    files = args.files.split()
    configured = set()
    for pat in cfg["only_mutate"]:
        configured |= set(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, pat)) if p.endswith(".py"))
    bad = [f for f in files if os.path.normpath(f) not in configured and
           not any(c.startswith(f.rstrip("/") + "/") for c in configured)]
    if bad:
        print(f"mutate-py: not among the configured modules ({', '.join(cfg['only_mutate'])}): "
              f"{' '.join(bad)}", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    t0 = time.monotonic()
    if args.fresh:
        shutil.rmtree(mdir, ignore_errors=True)
    if not args.report_only and os.path.isdir(mdir):
        # mutmut copies the package once and never refreshes a file it did not mutate: bring
        # those copies up to date (a merge since the last run), so the tests see the current code
        import filecmp
        for top in cfg["source_paths"]:
            for dirpath, _, names in os.walk(os.path.join(ROOT, top)):
                for n in names:
                    src = os.path.join(dirpath, n)
                    rel = os.path.relpath(src, ROOT)
                    dst = os.path.join(mdir, rel)
                    if rel in configured or "__pycache__" in rel:
                        continue
                    if not os.path.exists(dst) or not filecmp.cmp(src, dst, shallow=False):
                        os.makedirs(os.path.dirname(dst), exist_ok=True)
                        shutil.copy2(src, dst)
    if not args.report_only:
        # mutmut re-runs every mutant named on its command line and skips the others that have
        # a result: name the ones without a result and the survivors (the tests may have
        # changed), so that a run resumes; the first run (no .meta yet) names the module globs
        names = pending_names(mdir, files or sorted(configured), args.sample)
        if names is None:
            names = [module_glob(f) for f in files] if files else []
        elif not names:
            print("mutate-py: every mutant has a result and none survived; nothing to run")
        cmd = [mutmut_exe(), "run", "--max-children", str(args.jobs), *names]
        env = dict(os.environ)
        env.pop("CI", None)
        rc = 0
        if names != []:
            with open(os.path.join(args.out, "run.log"), "w") as log:
                rc = subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=env).returncode
        if rc != 0:
            tail = open(os.path.join(args.out, "run.log"), errors="replace").read()[-3000:]
            print(f"mutate-py: mutmut run failed (exit {rc}):\n{tail}", file=sys.stderr)
            return 1
    wall = time.monotonic() - t0
    eq = load_equivalents()
    per: dict[str, dict] = {}
    survivors: list[str] = []
    for meta in sorted(glob.glob(os.path.join(mdir, "ijc_rt", "**", "*.py.meta"), recursive=True)):
        rel = os.path.relpath(meta, mdir)[: -len(".meta")]
        if rel not in configured:
            continue
        data = json.load(open(meta, encoding="utf-8"))
        c = {"tested": 0, "killed": 0, "survived": 0, "no_tests": 0, "not_checked": 0,
             "equivalent_listed": 0}
        for name, code in sorted(data["exit_code_by_key"].items()):
            if code is None:
                c["not_checked"] += 1
                continue
            c["tested"] += 1
            if code in KILLED:
                c["killed"] += 1
            elif name in eq:
                c["equivalent_listed"] += 1
            else:
                c["survived"] += 1
                if code in (33, 5):
                    c["no_tests"] += 1
                survivors.append(name)
        if not c["tested"]:
            continue   # not run yet (a subset or a sample of other modules)
        c["non_equivalent"] = c["tested"] - c["equivalent_listed"]
        c["score"] = round(100.0 * c["killed"] / c["non_equivalent"], 1) if c["non_equivalent"] else None
        per[rel] = c
    tot = {k: sum(c[k] for c in per.values()) for k in
           ("tested", "killed", "survived", "no_tests", "not_checked", "equivalent_listed", "non_equivalent")}
    tot["score"] = round(100.0 * tot["killed"] / tot["non_equivalent"], 1) if tot["non_equivalent"] else None
    summ = {"tool": "mutmut", "commit": git_commit(),
            "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "wall_seconds": round(wall, 1), "load": open("/proc/loadavg").read().split()[:3],
            "files": per, "total": tot}
    with open(os.path.join(args.out, "summary.json"), "w") as fh:
        json.dump(summ, fh, indent=1)
    with open(os.path.join(args.out, "survivors.txt"), "w") as fh:
        fh.write("# mutmut survivors not listed in tools/mutation/equivalent_py.txt\n")
        for name in survivors:
            p = subprocess.run([mutmut_exe(), "show", name], cwd=ROOT, capture_output=True, text=True)
            fh.write(f"## {name}\n{p.stdout}\n")
    for f, c in per.items():
        print(f"  {f:34s} killed {c['killed']:4d} / non-equivalent {c['non_equivalent']:4d}  "
              f"(equivalent listed {c['equivalent_listed']}, survived {c['survived']}, of which "
              f"no tests {c['no_tests']}; not checked {c['not_checked']})  score {c['score']} %")
    print(f"mutate-py: {tot['killed']} / {tot['non_equivalent']} killed = {tot['score']} %, "
          f"{tot['survived']} survivors in {os.path.relpath(args.out, ROOT)}/survivors.txt ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
