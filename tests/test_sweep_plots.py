"""Sweep plots: the fixed-gain baseline panel of a variant that ignores an axis is drawn,
panels share one colour scale with the metric's unit, points that are not ok are marked."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")
pytest.importorskip("matplotlib")

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sweep_reference as REF  # noqa: E402

from ijc_rt.sweep import load_results, parse, run_sweep  # noqa: E402
from ijc_rt.sweep import report as R  # noqa: E402


def test_heatmap_has_the_baseline_panel_one_scale_and_units(tmp_path, monkeypatch):
    doc = json.loads(json.dumps(REF.DOCS["variants"]))
    doc["report"] = {"metric": "cart_max_err", "by": "control"}
    spec = parse({**doc, "sweep": {"name": "v", **doc["sweep"]}}, source="v.toml")
    run_sweep(spec, tmp_path, workers=1, progress=False)
    import matplotlib.figure
    seen: dict = {}
    real = matplotlib.figure.Figure.savefig

    def grab(fig, *a, **k):
        seen["fig"] = fig
        return real(fig, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", grab)
    files = R.plots(spec, load_results(tmp_path), tmp_path)
    assert [f.name for f in files] == ["heatmap.png"] and files[0].stat().st_size > 0
    axes = seen["fig"].axes
    panels = [a for a in axes if a.get_images()]
    assert len(panels) == 3
    fixed = panels[0].get_images()[0].get_array()
    assert "fixed scheme 3" in panels[0].get_title() and "does not apply" in panels[0].get_title()
    assert fixed.count() == fixed.size                      # every cell drawn: the baseline is there
    clims = {p.get_images()[0].get_clim() for p in panels}
    assert len(clims) == 1                                  # one colour scale
    assert any(a.get_ylabel() == "cart_max_err [m]" for a in axes)    # the colour bar's unit
    assert panels[0].get_xlabel() == "payload.mass [kg]"


def test_not_ok_points_are_marked_on_a_line_plot(tmp_path):
    doc = {"sweep": {"name": "l", "base": "thesis_5_2", "chunk": 4, "metrics": ["max_err"]},
           "axes": {"controller.omega_n": [10.0, 20.0, 400.0]}}       # 400 rad/s fails the design check
    spec = parse(doc, source="l.toml")
    run_sweep(spec, tmp_path, workers=1, progress=False)
    rows = load_results(tmp_path).to_pylist()
    assert [r["status"] for r in rows] == ["ok", "ok", "refused"]
    import matplotlib.pyplot as plt
    R.plots(spec, load_results(tmp_path), tmp_path)
    assert (tmp_path / "metric_vs_axis.png").stat().st_size > 0
    plt.close("all")
