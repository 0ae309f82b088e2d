"""The parallel run of ``make test`` (pytest-xdist, ``--dist loadgroup``): the modules that drive
``make`` or build the wheel in the checkout share one work unit (``conftest.BUILD_TREE``), so that
two workers never rebuild or rewrite ``build/cross`` at once; every other module is its own unit."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import BUILD_TREE, xdist_group_of

HERE = Path(__file__).resolve().parent
#: what puts a module on the build tree: ``make`` run in the checkout, the PIL firmware (``pil``
#: builds it with ``make cross-fw``), the helper that installs the toolchain, a wheel build
_TOUCHES = re.compile(r"""["']make["']|\bpil\b|pil_toolchain|["']wheel["']|apt-get""")


def _touching() -> set[str]:
    return {p.name for p in HERE.glob("test_*.py")
            if p.name != Path(__file__).name and _TOUCHES.search(p.read_text(encoding="utf-8"))}


def test_every_module_that_touches_the_build_tree_is_in_the_shared_unit() -> None:
    touching = _touching()
    assert {"test_pil.py", "test_porting_doc.py", "test_installed_wheel.py"} <= touching   # the detector works
    assert touching <= BUILD_TREE, f"add to conftest.BUILD_TREE: {sorted(touching - BUILD_TREE)}"
    assert all((HERE / n).exists() for n in BUILD_TREE), sorted(n for n in BUILD_TREE if not (HERE / n).exists())


def test_groups_are_one_per_module_and_one_shared() -> None:
    assert xdist_group_of(HERE / "test_pil.py") == xdist_group_of(HERE / "test_porting_doc.py") == "build_tree"
    assert xdist_group_of(HERE / "test_fmu.py") == "test_fmu"
    assert xdist_group_of(HERE / "test_fmu.py") != xdist_group_of(HERE / "test_servo.py")


def test_each_item_carries_its_group(request: pytest.FixtureRequest) -> None:
    (mark,) = list(request.node.iter_markers("xdist_group"))
    assert mark.args == ("test_xdist_groups",)

