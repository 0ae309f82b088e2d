"""Plots a controls engineer can read: on every panel a unit on the y axis, a legend
when it has more than one line, no empty panel; reference and actual share the position axes;
events labelled.  The figures are captured at ``plt.close``."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ijc_rt import scenario as S  # noqa: E402

SHIPPED = Path(__file__).resolve().parents[1] / "firmware_sim" / "scenarios"


@pytest.fixture
def figures(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    got: list[Any] = []
    real = plt.close

    def close(fig: Any = None) -> None:
        got.append(fig)
        real(fig)

    monkeypatch.setattr(plt, "close", close)
    return got


def _check_panels(fig: Any) -> None:
    for a in fig.axes:
        lines = [ln for ln in a.get_lines() if not ln.get_label().startswith("_")]
        assert a.get_lines() or a.collections, f"empty panel {a.get_title()!r}"
        assert "[" in a.get_ylabel() and "]" in a.get_ylabel(), f"no unit: {a.get_ylabel()!r}"
        if len(lines) > 1:
            assert a.get_legend() is not None, f"no legend on {a.get_ylabel()!r}"


def test_scenario_plot(figures: list[Any], tmp_path: Path) -> None:
    r = S.run(S.load(SHIPPED / "thesis_5_3.toml"), progress=False)
    S.plot(r, str(tmp_path / "p.png"))
    (fig,) = figures
    _check_panels(fig)
    top = [a for a in fig.axes if a.get_title().startswith("joint")]
    assert len(top) == 3
    for a in top:
        labels = [ln.get_label() for ln in a.get_lines()]
        assert {"reference", "actual"} <= set(labels) and "grasp 5.4 kg" in labels
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_demo_plot(figures: list[Any], tmp_path: Path) -> None:
    from ijc_rt.studies.demo import DemoSetup, plot_demo, run_demo

    s = DemoSetup()
    _, log, names = run_demo(s)
    plot_demo(log, names, s, str(tmp_path / "d.png"))
    _check_panels(figures[-1])
    assert any("clipped" in a.get_title() for a in figures[-1].axes)
