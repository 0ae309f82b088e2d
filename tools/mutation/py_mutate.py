#!/usr/bin/env python3
"""Mutation testing of the Python modules that hold the claims, with mutmut.

Run by ``make mutate-py`` (mk/mutate.mk).  The modules are split into groups
(``[tool.ijc_mutation.groups]`` of pyproject.toml), each with its own oracle: a small selection
of known-answer tests that pin that module's numbers (``tests``), run by mutmut in its own
mutants directory ``out/mutation/py/<group>/mutants/`` (tools/mutation/py_group.py).  mutmut
records which test reaches which function and runs only those tests against each mutant
(``-x``: the first failure kills).  Its results are kept in the ``.meta`` files beside the
copies, so an interrupted run resumes (``--fresh`` starts over).

``--files ijc_rt/design/gains.py ...`` runs a subset (the others keep their earlier results);
``--sample N`` tests at most N mutants per module, drawn with a fixed seed (the module path),
so that a resumed run draws the same ones.  Afterwards ``OUT/summary.json`` holds killed /
survived / equivalent per file and ``OUT/survivors.txt`` the diff of every survivor that
``tools/mutation/equivalent_py.txt`` does not explain.  A module with no result in this checkout
(its mutants directory was never made here, or holds no checked mutant) keeps its row of the earlier
``OUT/summary.json``, marked ``carried`` with the date and commit it was measured at (the table
says so), so that measuring a subset does not drop the other modules.  A mutant that no selected test reaches
("no tests") counts as a survivor; one that exceeds mutmut's CPU-time limit (a timeout) counts
as killed.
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


def mutmut_cmd(group: str) -> list[str]:
    """The command that runs mutmut for ``group`` (its files, tests and mutants directory)."""
    try:
        import mutmut  # noqa: F401
    except ImportError:
        print("mutate-py: mutmut not found (pip install '.[mutation]')", file=sys.stderr)
        sys.exit(2)
    return [sys.executable, os.path.join(HERE, "py_group.py"), group]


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


def read_meta(path: str) -> dict:
    """A mutmut .meta file (retried: a run of the same group may be rewriting it just now)."""
    for _ in range(50):
        try:
            with open(path, encoding="utf-8") as fh:
                return json.load(fh)
        except json.JSONDecodeError:
            time.sleep(0.1)
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def sample_keys(rel: str, keys: list[str], sample: int) -> list[str]:
    """The mutants of module ``rel`` that a run with ``--sample`` tests (all when 0 or fewer)."""
    keys = sorted(keys)
    if sample and len(keys) > sample:
        import random
        keys = sorted(random.Random(rel).sample(keys, sample))
    return keys


def pending_names(mdir: str, files: list[str], sample: int, unchecked_only: bool = False) -> list[str] | None:
    """Mutants of ``files`` (in the sample) without a result or that survived (None: not generated
    yet); with ``unchecked_only`` only those without a result."""
    out: list[str] = []
    for rel in files:
        meta = os.path.join(mdir, rel + ".meta")
        if not os.path.exists(meta):
            return None
        codes = read_meta(meta)["exit_code_by_key"]
        out += [k for k in sample_keys(rel, list(codes), sample)
                if codes[k] is None or (not unchecked_only and codes[k] in SURVIVED)]
    return out


def git_commit() -> str:
    """The last commit that changed ijc_rt/ (the code measured), +dirty-ijc_rt with local edits."""
    p = subprocess.run(["git", "-C", ROOT, "log", "-1", "--format=%H", "--", "ijc_rt"], capture_output=True, text=True)
    head = p.stdout.strip() or "unknown"
    d = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--", "ijc_rt"], capture_output=True, text=True)
    return head + ("+dirty-ijc_rt" if d.stdout.strip() else "")


def group_files(groups: dict[str, dict]) -> dict[str, str]:
    """module path -> its group (every module in exactly one group)."""
    owner: dict[str, str] = {}
    for g, spec in groups.items():
        for pat in spec["files"]:
            for p in sorted(glob.glob(os.path.join(ROOT, pat))):
                rel = os.path.relpath(p, ROOT)
                if not rel.endswith(".py"):
                    continue
                if rel in owner:
                    sys.exit(f"mutate-py: {rel} is in two groups ({owner[rel]}, {g})")
                owner[rel] = g
    return owner


def refresh_copies(mdir: str, cfg: dict, configured: set[str]) -> None:
    """mutmut copies the package once and never refreshes a file it did not mutate: bring those
    copies up to date (a merge since the last run), so the tests see the current code."""
    import filecmp
    for top in list(cfg["source_paths"]) + ["tests"]:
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


def run_group(group: str, files: list[str], args) -> int:
    """Generate (first time) and run the mutants of ``files`` of ``group``; mutmut's exit status.
    mutmut's output goes to ``out/mutation/py/<group>/run.log`` (groups may run at the same time)."""
    mdir = os.path.join(ROOT, "out", "mutation", "py", group, "mutants")
    os.makedirs(os.path.dirname(mdir), exist_ok=True)
    with open(os.path.join(os.path.dirname(mdir), "run.log"), "w") as log:
        return _run_group(group, files, args, mdir, log)


def _run_group(group: str, files: list[str], args, mdir: str, log) -> int:
    env = dict(os.environ)
    env.pop("CI", None)
    if args.fresh:
        shutil.rmtree(mdir, ignore_errors=True)
    names = pending_names(mdir, files, args.sample)
    if names is None:
        # generation pass: mutmut writes the mutants, their .meta files and the test stats, then
        # stops at a filter that matches no mutant (its assertion); the sample is drawn from the
        # .meta files afterwards, so only the sampled mutants are run
        log.write(f"## {group}: generating mutants\n")
        log.flush()
        subprocess.run(mutmut_cmd(group) + ["run", "--max-children", str(args.jobs), "__generate_only__"],
                       cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=env)
        names = pending_names(mdir, files, args.sample)
        if names is None:
            return 1
    else:
        refresh_copies(mdir, args.cfg, set(args.owner))
    if not names:
        print(f"mutate-py: {group}: every sampled mutant has a result and none survived; nothing to run")
        return 0
    for attempt in range(2):
        print(f"mutate-py: {group}: running {len(names)} mutants of {' '.join(files)}", flush=True)
        log.write(f"## {group}: running {len(names)} mutants\n")
        log.flush()
        rc = subprocess.run(mutmut_cmd(group) + ["run", "--max-children", str(args.jobs), *names],
                            cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=env).returncode
        if rc != 0:
            return rc
        # mutmut discards the verdicts that edited tests may change (of the functions they reach)
        # when it starts; those it was not asked for are left without a result: run them now
        names = [n for n in pending_names(mdir, files, args.sample, unchecked_only=True)]
        if not names:
            break
    return 0


def carry_over(path: str, per: dict[str, dict], configured: set[str]) -> list[str]:
    """Add to ``per`` the rows of the earlier summary at ``path`` for configured modules without a
    result now (each marked ``carried`` with its own measurement date and commit); their names."""
    if not os.path.exists(path):
        return []
    with open(path, encoding="utf-8") as fh:
        prev = json.load(fh)
    got = []
    for rel, c in prev.get("files", {}).items():
        if rel in per or rel not in configured:
            continue
        c = dict(c)
        c.setdefault("carried", {"date": prev.get("date", "?"), "commit": prev.get("commit", "?")})
        per[rel] = c
        got.append(rel)
    return got


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", default="", help="space-separated module paths or folders (default: all configured)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "mutation", "py"))
    ap.add_argument("-j", "--jobs", type=int, default=1)
    ap.add_argument("--sample", type=int, default=0,
                    help="at most this many mutants per module, fixed seed (0: all)")
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args(argv)
    if args.sample < 0:
        print(f"mutate-py: --sample must be >= 0, got {args.sample}", file=sys.stderr)
        return 2
    data = tomllib.load(open(os.path.join(ROOT, "pyproject.toml"), "rb"))["tool"]
    args.cfg = data["mutmut"]
    sys.path.insert(0, HERE)
    from py_group import groups as _groups
    groups = _groups()
    args.owner = owner = group_files(groups)
    files = args.files.split()
    bad = [f for f in files if os.path.normpath(f) not in owner and
           not any(c.startswith(f.rstrip("/") + "/") for c in owner)]
    if bad:
        print(f"mutate-py: not among the configured modules ({', '.join(sorted(owner))}): "
              f"{' '.join(bad)}", file=sys.stderr)
        return 2
    selected = sorted(c for c in owner if not files or any(
        c == os.path.normpath(f) or c.startswith(f.rstrip("/") + "/") for f in files))
    os.makedirs(args.out, exist_ok=True)
    t0 = time.monotonic()
    if not args.report_only:
        for g in groups:
            gf = [f for f in selected if owner[f] == g]
            if not gf:
                continue
            rc = run_group(g, gf, args)
            if rc != 0:
                tail = open(os.path.join(ROOT, "out", "mutation", "py", g, "run.log"), errors="replace").read()[-3000:]
                print(f"mutate-py: mutmut run of group {g} failed (exit {rc}):\n{tail}", file=sys.stderr)
                return 1
    wall = time.monotonic() - t0
    eq = load_equivalents()
    per: dict[str, dict] = {}
    survivors: list[tuple[str, str]] = []
    stale: list[str] = []
    for rel in sorted(owner):
        meta = os.path.join(ROOT, "out", "mutation", "py", owner[rel], "mutants", rel + ".meta")
        if not os.path.exists(meta):
            continue
        data = read_meta(meta)
        mod = rel[:-3].replace("/", ".") + "."
        stale += [n for n in eq if n.startswith(mod) and (n not in data["exit_code_by_key"]
                                                          or data["exit_code_by_key"][n] in KILLED)]
        c = {"tested": 0, "killed": 0, "survived": 0, "no_tests": 0, "not_checked": 0,
             "equivalent_listed": 0, "generated_by_tool": len(data["exit_code_by_key"])}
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
                survivors.append((owner[rel], name))
        if not c["tested"]:
            continue   # not run yet (a subset of other modules)
        c["non_equivalent"] = c["tested"] - c["equivalent_listed"]
        c["score"] = round(100.0 * c["killed"] / c["non_equivalent"], 1) if c["non_equivalent"] else None
        c["group"] = owner[rel]
        per[rel] = c
    carried = carry_over(os.path.join(args.out, "summary.json"), per, set(owner))
    tot = {k: sum(c[k] for c in per.values()) for k in
           ("tested", "killed", "survived", "no_tests", "not_checked", "equivalent_listed", "non_equivalent")}
    tot["score"] = round(100.0 * tot["killed"] / tot["non_equivalent"], 1) if tot["non_equivalent"] else None
    summ = {"tool": "mutmut", "commit": git_commit(),
            "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "wall_seconds": round(wall, 1), "load": open("/proc/loadavg").read().split()[:3],
            "files": per, "total": tot, "stale_equivalents": stale, "carried": carried,
            "report_only": bool(args.report_only)}
    with open(os.path.join(args.out, "summary.json"), "w") as fh:
        json.dump(summ, fh, indent=1)
    with open(os.path.join(args.out, "survivors.txt"), "w") as fh:
        fh.write("# mutmut survivors not listed in tools/mutation/equivalent_py.txt\n")
        for g in groups:
            names = [n for gg, n in survivors if gg == g]
            if names:
                p = subprocess.run(mutmut_cmd(g) + ["show-many", *names], cwd=ROOT, capture_output=True, text=True)
                fh.write(p.stdout + "\n")
    for f, c in sorted(per.items()):
        if "carried" in c:
            print(f"  {f:34s} (carried: measured {c['carried']['date']}, commit {c['carried']['commit'][:12]}) "
                  f"score {c['score']} %")
            continue
        print(f"  {f:34s} killed {c['killed']:4d} / non-equivalent {c['non_equivalent']:4d}  "
              f"(equivalent listed {c['equivalent_listed']}, survived {c['survived']}, of which "
              f"no tests {c['no_tests']}; not checked {c['not_checked']})  score {c['score']} %")
    for n in stale:
        print(f"mutate-py: warning: {n} is listed in equivalent_py.txt but is killed or no longer exists "
              "(the code changed): remove or re-check it")
    print(f"mutate-py: {tot['killed']} / {tot['non_equivalent']} killed = {tot['score']} %, "
          f"{tot['survived']} survivors in {os.path.relpath(args.out, ROOT)}/survivors.txt ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
