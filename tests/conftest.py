"""Shared pytest configuration: hypothesis profiles, the ``make test`` policy on skips, the order seed.

Hypothesis profiles (``HYPOTHESIS_PROFILE``): ``default`` (plain ``pytest``: new random examples each
run), ``ci`` (what ``make test`` and CI run: the same profile, derandomized, so a red run repeats) and
``thorough`` (``make test-thorough``: 20 times the examples).  A test's ``@settings`` asks for
``max_examples=examples(n)`` (``helpers.examples``): ``n`` scaled by the profile's ``max_examples``/100.

``IJC_RT_REQUIRE_ALL=1`` (set by ``make test``, which installs every tool and extra first): a test
that would skip because something is missing fails instead, naming what is missing.  A plain
``pytest`` outside ``make test`` may still skip.

The order is random (pytest-randomly); the seed is printed at the end of every run.

Parallel runs (pytest-xdist, ``make test`` runs ``-n 2 --dist loadgroup --no-loadscope-reorder``):
each test module is one work unit (its module fixtures are computed once, on one worker), and the
modules that drive ``make`` in the checkout's build tree (``build/cross``: firmware images, the
cross report, the wheel build) share one unit, :data:`BUILD_TREE`, so that no two processes rebuild
or rewrite the same files at once. Every worker writes the order it ran to
``build/test-order/<worker>.txt``: ``pytest -p no:randomly $(cat build/test-order/gw0.txt)`` replays
one worker's sequence. ``IJC_RT_TEST_TIMES=DIR`` writes each test's wall and CPU seconds (its own
process and the subprocesses it waited for) to ``DIR/<worker>.jsonl`` (``tools/test_times.py`` sums
them).
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

_COMMON: dict[str, Any] = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("default", max_examples=100, **_COMMON)
settings.register_profile("ci", max_examples=100, derandomize=True, **_COMMON)
settings.register_profile("thorough", max_examples=2000, **_COMMON)
# nothing here reads CI: make test sets HYPOTHESIS_PROFILE=ci itself, so CI and a developer run the same
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

REQUIRE_ALL = os.environ.get("IJC_RT_REQUIRE_ALL", "") not in ("", "0")
ROOT = Path(__file__).resolve().parents[1]
#: the test modules that run ``make`` (or build the wheel) in the checkout: one xdist work unit, so
#: they run one after the other on one worker (``tests/test_xdist_groups.py`` checks the list)
BUILD_TREE = frozenset({"test_pil.py", "test_pil_vsa.py", "test_pil_relay.py", "test_pil_thesis.py",
                        "test_porting_doc.py", "test_export_c.py", "test_gain_schedule.py",
                        "test_installed_wheel.py", "test_cli_ux.py", "test_toolchain_size.py",
                        "test_mutants_py_sweep.py"})   # names the pil target (refused, not run): kept safe
TIMES = os.environ.get("IJC_RT_TEST_TIMES", "")


def _worker(config: pytest.Config) -> str:
    return str(getattr(config, "workerinput", {}).get("workerid", "main"))


def xdist_group_of(path: Path) -> str:
    """The xdist work unit of a test module: :data:`BUILD_TREE`'s shared one, else the module."""
    return "build_tree" if path.name in BUILD_TREE else path.stem


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """One xdist group per module (the build-tree modules share one); the order is left as
    pytest-randomly drew it.  Without xdist a mark that nothing reads."""
    for item in items:
        item.add_marker(pytest.mark.xdist_group(xdist_group_of(item.path)))


ORDER = ROOT / "build" / "test-order"


def pytest_sessionstart(session: pytest.Session) -> None:
    """The controller (or a plain run) clears the order files of the run before."""
    if not hasattr(session.config, "workerinput"):
        for f in ORDER.glob("*.txt"):
            f.unlink()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Any:
    """Append the test to the order file; under ``IJC_RT_TEST_TIMES`` record its wall and CPU time."""
    w = _worker(item.config)
    ORDER.mkdir(parents=True, exist_ok=True)
    with open(ORDER / f"{w}.txt", "a", encoding="utf-8") as fh:
        fh.write(item.nodeid + "\n")
    t0, c0 = time.perf_counter(), os.times()
    yield
    if TIMES:
        c1 = os.times()
        row = {"test": item.nodeid, "worker": w, "unit": xdist_group_of(item.path), "wall": time.perf_counter() - t0,
               "cpu": (c1.user - c0.user) + (c1.system - c0.system),
               "cpu_children": (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)}
        Path(TIMES).mkdir(parents=True, exist_ok=True)
        with open(Path(TIMES) / f"{w}.jsonl", "a", encoding="utf-8") as fh:
            fh.write(json.dumps(row) + "\n")


def _skip_reason(rep: Any) -> str:
    lr = rep.longrepr
    return str(lr[2] if isinstance(lr, tuple) and len(lr) == 3 else lr).removeprefix("Skipped: ")


def _as_failure(rep: Any) -> None:
    rep.outcome = "failed"
    rep.longrepr = (f"IJC_RT_REQUIRE_ALL=1 (make test installs every tool and extra before pytest), "
                    f"so this skip is a broken install: {_skip_reason(rep)}")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[Any]) -> Any:
    """Under ``IJC_RT_REQUIRE_ALL``: a skipped test (not an xfail) is reported as failed."""
    outcome = yield
    rep = outcome.get_result()
    if REQUIRE_ALL and rep.skipped and not hasattr(rep, "wasxfail"):
        _as_failure(rep)


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector: pytest.Collector) -> Any:
    """Under ``IJC_RT_REQUIRE_ALL``: a module skipped at import (``importorskip``) is a collection error."""
    outcome = yield
    rep = outcome.get_result()
    if REQUIRE_ALL and rep.skipped:
        _as_failure(rep)


def pytest_terminal_summary(terminalreporter: Any, exitstatus: int, config: pytest.Config) -> None:
    """Print the order seed (also under ``-q``, where pytest-randomly's header is not shown)."""
    seed = getattr(config.option, "randomly_seed", None)
    if config.pluginmanager.has_plugin("randomly") and isinstance(seed, int):
        terminalreporter.write_line(f"test order: random, seed {seed} (the same order: "
                                    f"pytest --randomly-seed={seed}; file order: pytest -p no:randomly)")
    if REQUIRE_ALL:
        n = len(terminalreporter.stats.get("skipped", []))
        terminalreporter.write_line(f"IJC_RT_REQUIRE_ALL=1: {n} skipped")
