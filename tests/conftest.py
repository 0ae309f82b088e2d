"""Shared pytest configuration: hypothesis profiles, the ``make test`` policy on skips, the order seed.

Hypothesis profiles (``HYPOTHESIS_PROFILE``): ``default`` (plain ``pytest``: new random examples each
run), ``ci`` (what ``make test`` and CI run: the same profile, derandomized, so a red run repeats) and
``thorough`` (``make test-thorough``: 20 times the examples).  A test's ``@settings`` asks for
``max_examples=examples(n)`` (``helpers.examples``): ``n`` scaled by the profile's ``max_examples``/100.

``IJC_RT_REQUIRE_ALL=1`` (set by ``make test``, which installs every tool and extra first): a test
that would skip because something is missing fails instead, naming what is missing.  A plain
``pytest`` outside ``make test`` may still skip.

The order is random (pytest-randomly); the seed is printed at the end of every run.
"""
from __future__ import annotations

import os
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
