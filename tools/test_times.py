"""Where the time of a pytest run goes: sums the per-test rows that ``IJC_RT_TEST_TIMES=DIR`` makes
``tests/conftest.py`` write (``DIR/<worker>.jsonl``: wall, CPU of the test process, CPU of the
subprocesses it waited for), per module and per worker, as Markdown.

    IJC_RT_TEST_TIMES=build/times .venv/bin/python -m pytest -n 2 --dist loadgroup
    .venv/bin/python tools/test_times.py build/times [--top 15] [--workers 2]

CPU seconds are the load-independent figure (the wall of a loaded machine is CPU / share of a core);
a worker's CPU sum is what its wall would be on an idle core of the same speed.  ``--workers N``
estimates the pytest wall on N idle cores: the work units of ``make test`` (``conftest.xdist_group_of``)
dealt in random orders (as pytest-randomly shuffles the modules) to whichever worker is free first,
each unit costing its CPU seconds; printed as the best, median, 90th percentile and worst of 1000
orders.
"""
from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def load(d: Path) -> list[dict]:
    rows = [json.loads(ln) for f in sorted(d.glob("*.jsonl")) for ln in f.read_text(encoding="utf-8").splitlines()
            if ln.strip()]
    if not rows:
        raise SystemExit(f"test_times: no rows in {d}/*.jsonl (run pytest with IJC_RT_TEST_TIMES={d})")
    return rows


def cpu(r: dict) -> float:
    return r["cpu"] + r["cpu_children"]


def report(rows: list[dict], top: int) -> str:
    mods: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0, 0.0, 0])
    work: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0, 0])
    for r in rows:
        m = mods[r["test"].split("::")[0].removeprefix("tests/")]
        m[0] += cpu(r)
        m[1] += r["cpu_children"]
        m[2] += r["wall"]
        m[3] += 1
        w = work[r["worker"]]
        w[0] += cpu(r)
        w[1] += r["wall"]
        w[2] += 1
    total = sum(cpu(r) for r in rows)
    out = [f"{len(rows)} tests, {total:.0f} CPU-s in all (tests only: collection and start-up not included)", "",
           "| module | tests | CPU-s | of which subprocesses | share | wall s |", "|---|---:|---:|---:|---:|---:|"]
    for name, (c, ch, wl, n) in sorted(mods.items(), key=lambda kv: -kv[1][0])[:top]:
        out.append(f"| `{name}` | {n} | {c:.1f} | {ch:.1f} | {100 * c / total:.1f} % | {wl:.1f} |")
    rest = sorted(mods.items(), key=lambda kv: -kv[1][0])[top:]
    if rest:
        out.append(f"| {len(rest)} other modules | {sum(v[3] for _, v in rest)} | {sum(v[0] for _, v in rest):.1f} | "
                   f"{sum(v[1] for _, v in rest):.1f} | {100 * sum(v[0] for _, v in rest) / total:.1f} % | "
                   f"{sum(v[2] for _, v in rest):.1f} |")
    out += ["", "| worker | tests | CPU-s | wall s |", "|---|---:|---:|---:|"]
    for name, (c, wl, n) in sorted(work.items()):
        out.append(f"| {name} | {n} | {c:.1f} | {wl:.1f} |")
    out += ["", "| slowest tests | CPU-s | wall s |", "|---|---:|---:|"]
    for r in sorted(rows, key=lambda r: -cpu(r))[:top]:
        out.append(f"| `{r['test'].removeprefix('tests/')}` | {cpu(r):.1f} | {r['wall']:.1f} |")
    return "\n".join(out)


def simulate(rows: list[dict], workers: int, orders: int = 1000) -> tuple[float, ...]:
    """(largest unit, best, median, 90th percentile, worst) of the summed unit CPU-s of the busiest worker."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from conftest import xdist_group_of     # the grouping make test uses

    units: dict[str, float] = defaultdict(float)
    for r in rows:
        units[r.get("unit") or xdist_group_of(Path(r["test"].split("::")[0]))] += cpu(r)
    spans = []
    for seed in range(orders):
        order = list(units.values())
        random.Random(seed).shuffle(order)
        load = [0.0] * workers
        for c in order:
            load[load.index(min(load))] += c
        spans.append(max(load))
    spans.sort()
    return max(units.values()), spans[0], statistics.median(spans), spans[int(0.9 * len(spans))], spans[-1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path, help="the IJC_RT_TEST_TIMES folder")
    ap.add_argument("--top", type=int, default=15, help="modules and tests listed (default 15)")
    ap.add_argument("--workers", type=int, default=0, help="also estimate the wall on this many idle cores")
    a = ap.parse_args(argv)
    if not a.dir.is_dir():
        print(f"test_times: {a.dir} is not a folder", file=sys.stderr)
        return 2
    rows = load(a.dir)
    print(report(rows, a.top))
    if a.workers > 0:
        big, lo, med, p90, hi = simulate(rows, a.workers)
        print(f"\nestimate on {a.workers} idle cores (units dealt in 1000 random orders; the largest unit "
              f"{big:.0f} CPU-s): busiest worker {lo:.0f} / {med:.0f} / {p90:.0f} / {hi:.0f} CPU-s "
              "(best / median / 90th percentile / worst)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
