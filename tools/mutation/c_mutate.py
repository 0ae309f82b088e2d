#!/usr/bin/env python3
"""Mutation testing of the C core (``csrc/*.c``) with universalmutator.

Run by ``make mutate-c`` (mk/mutate.mk).  For every source file:

1. ``mutate FILE c --noCheck`` (universalmutator's regexp rules for C) writes the mutants;
2. each mutant is compiled, in both precisions, with the strict flags of ``make lint-c``
   (``-Werror -pedantic``): a mutant that does not compile is *invalid* (stillborn) and is not
   counted; a mutant whose object code is byte-identical to the original's in both precisions
   is *equivalent (TCE)* -- trivial compiler equivalence: no test can tell it apart;
3. the C drivers (every tests/c/test_*.c: test_core, test_vsa, test_relay, test_mutants and the
   test_mutants_<block>.c files), linked against the
   mutant without sanitizers, double then float, each under a timeout: a failing, crashing or
   hanging driver kills the mutant (seconds per mutant);
4. only a mutant the drivers did not kill reaches the Python oracle: the two cffi modules are
   rebuilt from the mutated sources in a private copy of the package and the fast pytest files
   of that block run against it (``-x``, first failure kills).

Results are appended to ``OUT/results.jsonl`` as they come, keyed by the file's and the
mutant's SHA-256: an interrupted run resumes where it stopped, and survivors are run again (the
tests may have changed since); ``--fresh`` discards the earlier results.
``OUT/summary.json`` / ``summary.md`` hold the score per file, ``OUT/survivors.txt`` the diff
of every mutant still alive that ``tools/mutation/equivalent_c.txt`` does not explain.
Exit status: 0 done, 2 bad input (unknown file, tool missing), 1 the baseline drivers fail.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import datetime as _dt
import glob
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
HERE = os.path.dirname(os.path.abspath(__file__))
CC = os.environ.get("CC", "cc")
# make lint-c's flags: a mutant that the strict build rejects never reaches a test
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off",
          "-Wdouble-promotion", "-Wshadow", "-Wstrict-prototypes"]
OPT = ["-O1"]  # the objects that are linked are also the ones compared for TCE
# second C stage, only for the mutants the plain drivers did not kill: `make sanitize`'s build
SAN = ["-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]
SAN_ENV = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
PRECISIONS = {"double": [], "float": ["-DIJC_REAL_FLOAT"]}
# every C driver: test_core, test_vsa, test_relay, test_mutants and the test_mutants_<block>.c
# written for survivors (sorted: the fast mutant drivers first is not needed, each runs in ms)
DRIVERS = tuple(sorted(os.path.basename(p)[:-2] for p in glob.glob(os.path.join(ROOT, "tests", "c", "test_*.c"))))
# the fast pytest files that exercise each block through the cffi binding (second oracle)
PYTESTS = {
    "ijc_sat.c": ["tests/test_saturation.py"],
    "ijc_pi.c": ["tests/test_pi.py"],
    "ijc_svf.c": ["tests/test_svf.py"],
    "ijc_servo.c": ["tests/test_servo.py", "tests/test_servo_config.py",
                    "tests/test_adaptive.py",              # the servo's adaptive period (step_adaptive)
                    # ijc_servo_set_gains (the PIL frame test of that file needs the firmware: left out)
                    "tests/test_gain_schedule.py::test_next_command_is_the_old_gains_command",
                    "tests/test_gain_schedule.py::test_rejected_change_leaves_every_servo_untouched",
                    "tests/test_gain_schedule.py::test_adaptive_servo_refuses_a_gain_change"],
    "ijc_rls.c": ["tests/test_rls.py"],
    "ijc_adaptive.c": ["tests/test_adaptive.py"],
    "ijc_vsa.c": ["tests/test_vsa.py"],
    "ijc_relay.c": ["tests/test_ident.py"],
    "ijc_math.c": ["tests/test_vsa.py", "tests/test_adaptive.py"],
    # the host batch / analysis loops, reached through the block bindings that use them
    "ijc_host.c": ["tests/test_saturation.py", "tests/test_pi.py", "tests/test_svf.py", "tests/test_rls.py",
                   "tests/test_servo.py", "tests/test_vsa.py"],
}
MUTANTS_PY = "tests/test_mutants_c.py"
# the C drivers that exercise each block most directly run first (a mutant is usually killed by
# them at once); then the mutant drivers, then the rest; test_core (the slowest) last
C_FIRST = {
    "ijc_relay.c": ["test_relay", "test_mutants_relay"],
    "ijc_math.c": ["test_mutants_math", "test_vsa"],
    "ijc_vsa.c": ["test_vsa", "test_mutants_vsa"],
    "ijc_svf.c": ["test_mutants_svf"],
    "ijc_rls.c": ["test_mutants_rls"],
    "ijc_adaptive.c": ["test_mutants_adaptive"],
    "ijc_servo.c": ["test_mutants_servo"],
    "ijc_pi.c": ["test_mutants_pi"],
    "ijc_host.c": ["test_mutants_host", "test_mutants_rls"],
}


def driver_order(drivers, src_name: str) -> list[str]:
    first = [d for d in C_FIRST.get(src_name, []) if d in drivers]
    rest = sorted((d for d in drivers if d not in first), key=lambda d: (d == "test_core", d))
    return first + rest  # exact-value pytest cases written for survivors


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def run(cmd, timeout=None, cwd=None, env=None, cpu_limit=None):
    """(returncode, seconds, tail of output); returncode None on timeout.

    ``cpu_limit`` [s of CPU] (RLIMIT_CPU, SIGXCPU) is the per-mutant timeout of the drivers: CPU
    time does not grow with the machine's load as wall time does (a loaded machine must not
    "kill" a mutant); the wall ``timeout`` is only a generous backstop."""
    t0 = time.monotonic()
    pre = None
    if cpu_limit:
        import resource
        lim = max(1, int(cpu_limit + 0.999))

        def pre():
            resource.setrlimit(resource.RLIMIT_CPU, (lim, lim + 1))
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, timeout=timeout, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, preexec_fn=pre)
        if cpu_limit and p.returncode in (-24, -9):   # SIGXCPU / SIGKILL at the hard limit
            return None, time.monotonic() - t0, p.stdout[-2000:].decode("utf-8", "replace")
        return p.returncode, time.monotonic() - t0, p.stdout[-2000:].decode("utf-8", "replace")
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b"")[-2000:].decode("utf-8", "replace")
        return None, time.monotonic() - t0, out


def git_commit() -> str:
    """The last commit that changed csrc/ (the code measured), +dirty-csrc if it has local edits."""
    rc, _, out = run(["git", "-C", ROOT, "log", "-1", "--format=%H", "--", "csrc"])
    head = out.strip() if rc == 0 and out.strip() else "unknown"
    rc, _, dirty = run(["git", "-C", ROOT, "status", "--porcelain", "--", "csrc"])
    return head + ("+dirty-csrc" if rc == 0 and dirty.strip() else "")


# ----------------------------------------------------------------------------------------------
# build helpers
# ----------------------------------------------------------------------------------------------
def compile_obj(src: str, obj: str, prec: str, strict: bool = True, cwd_inc: str | None = None,
                san: bool = False):
    flags = (STRICT if strict else ["-std=c99", "-ffp-contract=off", "-w"]) + OPT + (SAN if san else [])
    inc = ["-I", os.path.join(ROOT, "csrc")]
    if cwd_inc:
        inc = ["-I", cwd_inc] + inc
    return run([CC, *flags, *PRECISIONS[prec], *inc, "-c", src, "-o", obj], timeout=120)


class Baseline:
    """Objects of the unmutated sources and of the drivers, per precision, in ``bdir``."""

    def __init__(self, bdir: str, sources: list[str]):
        self.bdir = bdir
        self.sources = sources  # every csrc/*.c (basenames)
        self.drivers = [d for d in DRIVERS if os.path.exists(os.path.join(ROOT, "tests", "c", d + ".c"))]
        self.obj_hash: dict[tuple[str, str], str] = {}
        self.run_time: dict[tuple[str, str], float] = {}

    def obj(self, prec: str, name: str, san: bool = False) -> str:
        return os.path.join(self.bdir, prec, name + (".san.o" if san else ".o"))

    def build(self) -> None:
        for prec in PRECISIONS:
            os.makedirs(os.path.join(self.bdir, prec), exist_ok=True)
            for s in self.sources:
                o = self.obj(prec, s[:-2])
                rc, _, out = compile_obj(os.path.join(ROOT, "csrc", s), o, prec)
                if rc != 0:
                    sys.exit(f"mutate-c: the unmutated csrc/{s} does not compile ({prec}):\n{out}")
                with open(o, "rb") as fh:
                    self.obj_hash[(prec, s)] = sha(fh.read())
            for d in self.drivers:
                rc, _, out = compile_obj(os.path.join(ROOT, "tests", "c", d + ".c"),
                                         self.obj(prec, d), prec, strict=False)
                if rc != 0:
                    sys.exit(f"mutate-c: tests/c/{d}.c does not compile ({prec}):\n{out}")
            for s in self.sources:
                rc, _, out = compile_obj(os.path.join(ROOT, "csrc", s), self.obj(prec, s[:-2], True),
                                         prec, san=True)
                if rc != 0:
                    sys.exit(f"mutate-c: csrc/{s} does not compile with sanitizers ({prec}):\n{out}")
            for d in self.drivers:
                rc, _, out = compile_obj(os.path.join(ROOT, "tests", "c", d + ".c"),
                                         self.obj(prec, d, True), prec, strict=False, san=True)
                if rc != 0:
                    sys.exit(f"mutate-c: tests/c/{d}.c does not compile with sanitizers ({prec}):\n{out}")
            for san in (False, True):
                for d in self.drivers:
                    exe = os.path.join(self.bdir, prec, d + (".san" if san else ""))
                    import resource
                    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
                    rc, t, out = self.link_run(prec, d, {}, exe, timeout=600, san=san)
                    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
                    if rc != 0:
                        sys.exit(f"mutate-c: baseline tests/c/{d}.c fails unmutated ({prec}):\n{out}")
                    # CPU of the link and the run together: an upper bound of the run's
                    self.run_time[(prec, d, san)] = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)

    def link_run(self, prec: str, driver: str, replace: dict[str, str], exe: str, timeout: float,
                 san: bool = False):
        objs = [replace.get(s, self.obj(prec, s[:-2], san)) for s in self.sources]
        rc, _, out = run([CC, *(SAN if san else []), self.obj(prec, driver, san), *objs, "-lm", "-o", exe],
                         timeout=120)
        if rc != 0:
            return "link", 0.0, out
        return run([exe], timeout=max(600.0, 50 * timeout), cwd=os.path.dirname(exe),
                   env=SAN_ENV if san else None, cpu_limit=timeout)

    def timeout(self, prec: str, driver: str, scale: float, san: bool = False) -> float:
        """CPU seconds: scale x the unmutated driver's CPU time, at least 1 s (CPU time, so the
        machine's load does not stretch it; the slowest driver takes 0.15 s unmutated)."""
        return max(1.0, scale * self.run_time[(prec, driver, san)])


# ----------------------------------------------------------------------------------------------
# the Python oracle: cffi modules rebuilt from the mutated sources in a private package copy
# ----------------------------------------------------------------------------------------------
def find_build_module() -> str:
    for cand in ("ijc_rt/core/_build.py", "ijc_rt/_build.py"):
        if os.path.exists(os.path.join(ROOT, cand)):
            return cand
    sys.exit("mutate-c: no ijc_rt/_build.py or ijc_rt/core/_build.py")


def make_scratch(wdir: str) -> str:
    """A copy of the package, tests and simulator (with their built kernels) for one worker."""
    dst = os.path.join(wdir, "repo")
    if os.path.isdir(dst):
        return dst
    ign = shutil.ignore_patterns("__pycache__", ".hypothesis", "*.egg-info")
    for d in ("ijc_rt", "firmware_sim", "tests", "csrc", "mk", "docs", "sweeps", "bench"):
        if os.path.isdir(os.path.join(ROOT, d)):
            shutil.copytree(os.path.join(ROOT, d), os.path.join(dst, d), ignore=ign, symlinks=True)
    for f in ("pyproject.toml", "setup.py", "Makefile", "README.md"):
        if os.path.exists(os.path.join(ROOT, f)):
            shutil.copy2(os.path.join(ROOT, f), dst)
    return dst


# the package's own cffi builder, at -O0 (x86-64 SSE arithmetic with -ffp-contract=off gives the
# same IEEE results at every -O level; the mutant build only has to be quick)
BUILD_SNIPPET = r"""
import sys
path, dest = sys.argv[1], sys.argv[2]
src = open(path).read().replace('"-O2"', '"-O0"')
g = {"__file__": path, "__name__": "_mut_build"}
exec(compile(src, path, "exec"), g)
for name, obj in list(g.items()):
    if name.startswith("ffi_") and hasattr(obj, "compile"):
        obj.compile(tmpdir=dest, verbose=False)
"""


def pytest_oracle(scratch: str, src_name: str, mutant_text: bytes, timeout: float) -> tuple[str, str]:
    target = os.path.join(scratch, "csrc", src_name)
    orig = open(os.path.join(ROOT, "csrc", src_name), "rb").read()
    with open(target, "wb") as fh:
        fh.write(mutant_text)
    try:
        env = dict(os.environ, PYTHONPATH=scratch, PYTHONDONTWRITEBYTECODE="1")
        env.pop("CI", None)
        rc, _, out = run([sys.executable, "-c", BUILD_SNIPPET,
                          os.path.join(scratch, find_build_module()), scratch],
                         timeout=600, cwd=scratch, env=env)
        if rc != 0:
            return "invalid", "cffi build failed: " + out[-300:]
        files = list(PYTESTS.get(src_name, []))
        if os.path.exists(os.path.join(scratch, MUTANTS_PY)):
            files.append(MUTANTS_PY)
        if not files:
            return "survived", ""
        rc, _, out = run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                          "-p", "no:randomly", "-o", "addopts=", *files],
                         timeout=timeout, cwd=scratch, env=env)
        if rc is None:
            return "killed", "pytest timeout"
        if rc == 0:
            return "survived", ""
        if rc == 1:
            fails = [l for l in out.splitlines() if l.startswith("FAILED")]
            return "killed", "pytest " + (fails[0][7:] if fails else out.strip().splitlines()[-1])
        return "killed", f"pytest exit {rc}"
    finally:
        with open(target, "wb") as fh:
            fh.write(orig)


# ----------------------------------------------------------------------------------------------
# one mutant
# ----------------------------------------------------------------------------------------------
_BASE: Baseline | None = None
_ARGS = None


def _init_worker(base: Baseline, args) -> None:
    global _BASE, _ARGS
    _BASE, _ARGS = base, args
    try:
        os.nice(args.nice)
    except OSError:
        pass


def test_mutant(job: dict) -> dict:
    base, args = _BASE, _ARGS
    assert base is not None
    t0 = time.monotonic()
    wdir = os.path.join(args.work, f"w{os.getpid()}")
    os.makedirs(wdir, exist_ok=True)
    src_name, mpath = job["file"], job["path"]
    text = open(mpath, "rb").read()
    msrc = os.path.join(wdir, src_name)
    with open(msrc, "wb") as fh:
        fh.write(text)
    res = dict(job, status="survived", killer="")

    def done(status: str, why: str) -> dict:
        res.update(status=status, killer=why, seconds=round(time.monotonic() - t0, 3))
        return res

    # double first: most mutants are rejected by the compiler or killed by the double drivers,
    # and then the float build is never compiled
    objs: dict[str, str] = {}
    same: dict[str, bool] = {}
    for prec in PRECISIONS:
        o = os.path.join(wdir, f"{src_name[:-2]}_{prec}.o")
        rc, _, out = compile_obj(msrc, o, prec, cwd_inc=wdir)
        if rc != 0:
            first = next((l for l in out.splitlines() if "error" in l), out.strip()[:200])
            return done("invalid", f"does not compile ({prec}): {first[-160:]}")
        objs[prec] = o
        with open(o, "rb") as fh:
            same[prec] = sha(fh.read()) == base.obj_hash[(prec, src_name)]
        if not same[prec]:
            for d in driver_order(base.drivers, src_name):
                exe = os.path.join(wdir, f"{d}_{prec}")
                rc, _, out = base.link_run(prec, d, {src_name: o}, exe,
                                           timeout=base.timeout(prec, d, args.timeout_scale))
                if rc != 0:
                    why = "timeout" if rc is None else ("link error" if rc == "link" else f"exit {rc}")
                    fails = [l for l in out.splitlines() if l.startswith("FAIL")]
                    return done("killed", f"c:{d}:{prec} {why}" + (f" {fails[0][5:][:160]}" if fails else ""))
    if all(same.values()):
        return done("equivalent", "TCE: object code identical to the original (-O1, double and float)")
    for prec in PRECISIONS:
        o = os.path.join(wdir, f"{src_name[:-2]}_{prec}.san.o")
        rc, _, out = compile_obj(msrc, o, prec, cwd_inc=wdir, san=True)
        if rc != 0:
            res.update(status="invalid", killer=f"does not compile with sanitizers ({prec})")
            res["seconds"] = round(time.monotonic() - t0, 3)
            return res
        for d in driver_order(base.drivers, src_name):
            exe = os.path.join(wdir, f"{d}_{prec}.san")
            rc, _, out = base.link_run(prec, d, {src_name: o}, exe, san=True,
                                       timeout=base.timeout(prec, d, args.timeout_scale, True))
            if rc != 0:
                why = "timeout" if rc is None else f"exit {rc}"
                hit = [l for l in out.splitlines() if "runtime error" in l or "ERROR: AddressSanitizer" in l
                       or l.startswith("FAIL")]
                res.update(status="killed", killer=f"c:{d}:{prec}:asan+ubsan {why}" + (f" {hit[0][:160]}" if hit else ""))
                res["seconds"] = round(time.monotonic() - t0, 3)
                return res
    if args.pytest:
        scratch = make_scratch(wdir)
        status, why = pytest_oracle(scratch, src_name, text, args.pytest_timeout)
        res.update(status=status, killer=why)
    res["seconds"] = round(time.monotonic() - t0, 3)
    return res


# ----------------------------------------------------------------------------------------------
# generation, bookkeeping, report
# ----------------------------------------------------------------------------------------------
def mutate_tool() -> str:
    exe = shutil.which("mutate", path=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    if not exe:
        print("mutate-c: universalmutator's `mutate` not found (pip install '.[mutation]')", file=sys.stderr)
        sys.exit(2)
    return exe


def generate(src_name: str, mdir: str) -> list[dict]:
    """The mutants of csrc/src_name (regenerated when the source changed)."""
    src = os.path.join(ROOT, "csrc", src_name)
    digest = sha(open(src, "rb").read())
    stamp = os.path.join(mdir, ".source_sha256")
    if not (os.path.exists(stamp) and open(stamp).read().strip() == digest):
        shutil.rmtree(mdir, ignore_errors=True)
        os.makedirs(mdir)
        tmp = tempfile.mkdtemp(prefix="umgen")
        shutil.copy2(src, tmp)
        rc, _, out = run([mutate_tool(), src_name, "c", "--noCheck", "--mutantDir", mdir],
                         cwd=tmp, timeout=600)
        shutil.rmtree(tmp, ignore_errors=True)
        if rc != 0:
            sys.exit(f"mutate-c: universalmutator failed on {src_name}:\n{out}")
        with open(stamp, "w") as fh:
            fh.write(digest + "\n")
    orig_lines = open(src, encoding="utf-8").read().splitlines()
    jobs = []
    pat = re.compile(re.escape(src_name[:-2]) + r"\.mutant\.(\d+)\.c$")
    for p in glob.glob(os.path.join(mdir, "*.c")):
        m = pat.search(os.path.basename(p))
        if not m:
            continue
        mlines = open(p, encoding="utf-8", errors="replace").read().splitlines()
        line = next((i + 1 for i, (a, b) in enumerate(zip(orig_lines, mlines)) if a != b),
                    min(len(orig_lines), len(mlines)))
        jobs.append({"file": src_name, "id": int(m.group(1)), "path": p, "line": line,
                     "orig": orig_lines[line - 1].strip() if line <= len(orig_lines) else "",
                     "mutant": mlines[line - 1].strip() if line <= len(mlines) else "",
                     "source_sha": digest, "mutant_sha": sha(open(p, "rb").read())})
    jobs.sort(key=lambda j: j["id"])
    return jobs


def load_equivalents(path: str) -> dict[tuple[str, int, str], str]:
    """file<TAB>line<TAB>mutated line<TAB>reason (id and the line number are for people; the
    mutated text and the line identify the mutant)."""
    eq: dict[tuple[str, int, str], str] = {}
    if not os.path.exists(path):
        return eq
    for raw in open(path, encoding="utf-8"):
        if not raw.strip() or raw.startswith("#"):
            continue
        parts = raw.rstrip("\n").split("\t")
        if len(parts) < 5:
            sys.exit(f"mutate-c: {path}: expected file<TAB>id<TAB>line<TAB>mutant<TAB>reason: {raw!r}")
        eq[(parts[0], int(parts[2]), parts[3].strip())] = parts[4]
    return eq


_SRC_LINES: dict[str, list[str]] = {}
_MOVED_WARNED: set[tuple[str, int, int]] = set()
# (file, line, mutated text) of every mutant generated from the current source of each file
# generated in this run (main fills it): an entry whose own line still yields its text has not
# moved, so it is not matched by text to another line ("if (0==1) return u->flags;" is the
# mutant of many lines)
_CURRENT: set[tuple[str, int, str]] = set()


def is_listed(eq: dict[tuple[str, int, str], str], r: dict) -> bool:
    """Is result r an equivalent mutant listed in eq?  By file, line and mutated text; when the
    source moved (an edit elsewhere in the file shifted the lines), by file and mutated text
    alone, if exactly one entry of the file has that text and the mutant's original line occurs
    once in the current source (so the text names one place); such a match is reported, so that
    the entry's line number gets updated."""
    f, line, mut = r["file"], r["line"], r["mutant"]
    if (f, line, mut) in eq:
        return True
    lines = [k[1] for k in eq if k[0] == f and k[2] == mut]
    if len(lines) != 1:
        return False
    if (f, lines[0], mut) in _CURRENT:
        return False
    if f not in _SRC_LINES:
        src = os.path.join(ROOT, "csrc", f)
        _SRC_LINES[f] = [l.strip() for l in open(src, encoding="utf-8")] if os.path.exists(src) else []
    if _SRC_LINES[f].count(r.get("orig", "")) != 1:
        return False
    if (f, lines[0], line) not in _MOVED_WARNED:
        _MOVED_WARNED.add((f, lines[0], line))
        print(f"mutate-c: equivalent_c.txt: the {f} entry of line {lines[0]} matches the mutant now "
              f"at line {line} (same mutated text): update its line number", file=sys.stderr)
    return True


def summarize(results: list[dict], files: list[str], out: str, commit: str, wall: float) -> dict:
    eq_listed = load_equivalents(os.path.join(HERE, "equivalent_c.txt"))
    per: dict[str, dict] = {}
    surv_lines: list[str] = []
    for f in files:
        rs = [r for r in results if r["file"] == f]
        if not rs:
            continue
        c = {"tested": len(rs), "invalid": 0, "equivalent_tce": 0, "equivalent_listed": 0,
             "killed": 0, "killed_c": 0, "killed_py": 0, "survived": 0}
        for r in sorted(rs, key=lambda r: r["id"]):
            s = r["status"]
            if s == "invalid":
                c["invalid"] += 1
            elif s == "equivalent":
                c["equivalent_tce"] += 1
            elif s == "killed":
                c["killed"] += 1
                c["killed_c" if r["killer"].startswith("c:") else "killed_py"] += 1
            elif is_listed(eq_listed, r):
                c["equivalent_listed"] += 1
            else:
                c["survived"] += 1
                surv_lines.append(f"{f}\t{r['id']}\t{r['line']}\t{r['mutant']}\n"
                                  f"    - {r['orig']}\n    + {r['mutant']}\n")
        c["valid"] = c["tested"] - c["invalid"]
        c["non_equivalent"] = c["valid"] - c["equivalent_tce"] - c["equivalent_listed"]
        c["score"] = round(100.0 * c["killed"] / c["non_equivalent"], 1) if c["non_equivalent"] else None
        per[f] = c
    tot = {k: sum(c[k] for c in per.values()) for k in
           ("tested", "invalid", "valid", "equivalent_tce", "equivalent_listed", "killed",
            "killed_c", "killed_py", "survived", "non_equivalent")}
    tot["score"] = round(100.0 * tot["killed"] / tot["non_equivalent"], 1) if tot["non_equivalent"] else None
    summ = {"tool": "universalmutator", "commit": commit,
            "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "wall_seconds": round(wall, 1), "load": open("/proc/loadavg").read().split()[:3],
            "files": per, "total": tot}
    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(summ, fh, indent=1)
    with open(os.path.join(out, "survivors.txt"), "w") as fh:
        fh.write("# file\tid\tline\tmutated line   (not killed, not listed in tools/mutation/equivalent_c.txt)\n")
        fh.writelines(surv_lines)
    return summ


def sample_size(spec: str, f: str) -> int:
    spec = spec.strip()
    if "=" not in spec:
        return int(spec or 0)
    for part in spec.split(","):
        name, _, n = part.partition("=")
        if os.path.basename(name.strip()) == f:
            return int(n)
    return 0


def focus_ranges(spec: str, f: str) -> list[tuple[int, int]]:
    """file=A-B+C-D,... -> [(A, B), (C, D)] for file f (inclusive line ranges)."""
    out = []
    for part in spec.split(","):
        name, _, rs = part.strip().partition("=")
        if name and os.path.basename(name.strip()) == f:
            for r in rs.split("+"):
                a, _, b = r.partition("-")
                out.append((int(a), int(b or a)))
    return out


def only_ids(spec: str, f: str) -> set[int]:
    """file=ID+ID,... -> the ids given for file f."""
    out: set[int] = set()
    for part in spec.split(","):
        name, _, ids = part.strip().partition("=")
        if name and os.path.basename(name.strip()) == f:
            out |= {int(i) for i in ids.split("+") if i.strip()}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", default="", help="space-separated csrc/*.c (default: all)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "mutation", "c"))
    ap.add_argument("-j", "--jobs", type=int, default=1)
    ap.add_argument("--timeout-scale", type=float, default=10.0,
                    help="per-mutant driver timeout = this x the unmutated CPU time (>= 2 CPU s)")
    ap.add_argument("--pytest-timeout", type=float, default=300.0)
    ap.add_argument("--no-pytest", dest="pytest", action="store_false")
    ap.add_argument("--nice", type=int, default=0, help="extra niceness of the workers")
    ap.add_argument("--sample", default="0",
                    help="test only N mutants per file, drawn with a fixed seed (0: all); "
                         "N or file=N,file=N,... (files not named: all)")
    ap.add_argument("--focus", default="",
                    help="file=A-B+C-D,...: an extra sample of --focus-n mutants drawn (same seed scheme) "
                         "only from these line ranges, on top of --sample (e.g. the U-D update)")
    ap.add_argument("--focus-n", type=int, default=60)
    ap.add_argument("--only", default="",
                    help="file=ID+ID,...: run just these mutants (by universalmutator id) again, whatever the "
                         "sample; the other results are kept (e.g. the survivors after a new test)")
    ap.add_argument("--fresh", action="store_true", help="discard earlier results of these files")
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args(argv)

    all_src = sorted(os.path.basename(p) for p in glob.glob(os.path.join(ROOT, "csrc", "*.c")))
    files = [os.path.basename(f) for f in args.files.split()] or all_src
    bad = [f for f in files if f not in all_src]
    if bad:
        print(f"mutate-c: not a csrc/*.c file: {' '.join(bad)}", file=sys.stderr)
        return 2
    args.out = os.path.abspath(args.out)
    os.makedirs(args.out, exist_ok=True)
    args.work = tempfile.mkdtemp(prefix="mutc_", dir=os.environ.get("TMPDIR", "/tmp"))
    res_path = os.path.join(args.out, "results.jsonl")
    results: dict[tuple[str, int], dict] = {}
    if os.path.exists(res_path):
        for raw in open(res_path, encoding="utf-8"):
            if raw.strip():
                r = json.loads(raw)
                results[(r["file"], r["id"])] = r
    t0 = time.monotonic()
    commit = git_commit()
    jobs: list[dict] = []
    gen_counts: dict[str, int] = {}
    eq_listed = load_equivalents(os.path.join(HERE, "equivalent_c.txt"))
    for f in files:
        js = generate(f, os.path.join(args.out, "mutants", f[:-2]))
        ids = {j["id"] for j in js}
        _CURRENT.update((f, j["line"], j["mutant"]) for j in js)
        gen_counts[f] = len(js)
        # results of another version of the file are dropped (a sample that leaves an id out
        # would otherwise keep its verdict on the old source in the summary)
        cur_sha = js[0]["source_sha"] if js else None
        for k in [k for k in results if k[0] == f and results[k].get("source_sha") != cur_sha]:
            results.pop(k)
        only = only_ids(args.only, f)
        n = sample_size(args.sample, f)
        if args.only:
            js = [j for j in js if j["id"] in only]
        elif n and len(js) > n:
            import random
            pool = js
            js = random.Random(f).sample(pool, n)
            rng = focus_ranges(args.focus, f)
            if rng:   # weight the sample toward the step/update code: more mutants from these lines
                chosen = {j["id"] for j in js}
                inside = [j for j in pool if any(a <= j["line"] <= b for a, b in rng) and j["id"] not in chosen]
                js += random.Random(f + ":focus").sample(inside, min(args.focus_n, len(inside)))
            js = sorted(js, key=lambda j: j["id"])
        for j in js:
            old = results.get((f, j["id"]))
            # a survivor listed as equivalent is not run again (it can only survive)
            if old and old["status"] == "survived" and is_listed(eq_listed, old) \
                    and old.get("mutant_sha") == j["mutant_sha"]:
                continue
            # survivors are always run again: the tests may have changed since
            if args.report_only:
                continue
            if args.fresh or args.only or not old or old.get("source_sha") != j["source_sha"] \
                    or old.get("mutant_sha") != j["mutant_sha"] or old["status"] == "survived" \
                    or "timeout" in old.get("killer", ""):
                results.pop((f, j["id"]), None)
                jobs.append(j)
        # results of mutants no longer generated are dropped
        for k in [k for k in results if k[0] == f and k[1] not in ids]:
            results.pop(k)
    if not args.report_only and jobs:
        base = Baseline(os.path.join(args.work, "base"), all_src)
        base.build()
        print(f"mutate-c: {len(jobs)} mutants to run ({len(results)} resumed) on {commit[:12]}, "
              f"-j{args.jobs}; drivers: {', '.join(base.drivers)}", flush=True)
        done = 0
        with open(res_path, "a", encoding="utf-8") as log, \
                cf.ProcessPoolExecutor(args.jobs, initializer=_init_worker, initargs=(base, args)) as ex:
            for r in ex.map(test_mutant, jobs, chunksize=4):
                r["commit"] = commit
                r["oracle"] = "c+pytest" if args.pytest else "c"
                results[(r["file"], r["id"])] = r
                log.write(json.dumps(r) + "\n")
                log.flush()
                done += 1
                if done % 100 == 0 or r["status"] == "survived":
                    tag = "SURVIVED " + f"{r['file']}:{r['line']} {r['mutant']}" if r["status"] == "survived" else ""
                    print(f"  {done}/{len(jobs)} {tag}", flush=True)
    # rewrite the log without superseded lines (not in --report-only: a run may be appending)
    if not args.report_only:
        with open(res_path, "w", encoding="utf-8") as log:
            for k in sorted(results):
                log.write(json.dumps(results[k]) + "\n")
    shutil.rmtree(args.work, ignore_errors=True)
    # the summary covers every file with results (a MUTATE_FILES subset adds to earlier runs)
    done_files = sorted({r["file"] for r in results.values()} | set(files))
    # the code measured: the csrc commit(s) the results were run on
    commits = sorted({r.get("commit", commit) for r in results.values()})
    summ = summarize(list(results.values()), done_files, args.out, " ".join(c[:12] for c in commits),
                     time.monotonic() - t0)
    # which oracle decided the survivors: the pytest stage only runs for what the C drivers leave
    # alive, so a C-only verdict of "survived" is an upper bound of the survivors
    summ["survivor_oracle"] = sorted({r.get("oracle", "not recorded") for r in results.values()
                                      if r["status"] == "survived"}) or ["none survived"]
    prev = os.path.join(args.out, "summary.prev.json")
    ran = bool(jobs) and not args.report_only
    if not ran and os.path.exists(prev):   # nothing ran: keep when and how long the last real run took
        old = json.load(open(prev))
        summ.update(date=old["date"], wall_seconds=old["wall_seconds"], load=old["load"])
    for f in summ["files"]:
        # how many mutants universalmutator wrote for the file (a sample tests fewer)
        summ["files"][f]["generated_by_tool"] = len(glob.glob(os.path.join(args.out, "mutants", f[:-2], "*.c")))
    with open(os.path.join(args.out, "summary.json"), "w") as fh:
        json.dump(summ, fh, indent=1)
    if ran:
        shutil.copy(os.path.join(args.out, "summary.json"), prev)
    for f, c in summ["files"].items():
        print(f"  {f:16s} killed {c['killed']:4d} / non-equivalent {c['non_equivalent']:4d}"
              f"  (equivalent {c['equivalent_tce']} TCE + {c['equivalent_listed']} listed, "
              f"invalid {c['invalid']}, survived {c['survived']})  score {c['score']} %")
    t = summ["total"]
    print(f"mutate-c: {t['killed']} / {t['non_equivalent']} killed = {t['score']} %, "
          f"{t['survived']} survivors in {os.path.relpath(args.out, ROOT)}/survivors.txt "
          f"({summ['wall_seconds']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
