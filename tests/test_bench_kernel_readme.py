"""README.md's rig-vs-kernel table is the generated region of bench/kernel_speed.json, never typed."""
import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _mod():
    spec = importlib.util.spec_from_file_location("kernel_speed", ROOT / "bench" / "kernel_speed.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_readme_region_is_the_json():
    m = _mod()
    text = (ROOT / "README.md").read_text()
    data = ROOT / "bench" / "kernel_speed.json"
    assert (m.BEGIN in text) == data.exists(), "README region and bench/kernel_speed.json go together"
    if data.exists():
        region = text[text.index(m.BEGIN):text.index(m.END) + len(m.END)]
        assert region == m.readme_region(json.loads(data.read_text())), \
            "README.md kernel_speed region is stale: run bench/kernel_speed.py --readme bench/kernel_speed.json"


def test_region_rewrite_replaces_only_the_region(tmp_path):
    m = _mod()
    row = {"batch": 7, "periods": 150, "full_cpu_s": 0.5, "full_wall_s": 0.75, "lean_cpu_s": 0.25,
           "lean_wall_s": 0.3, "bare_cpu_s": 0.2, "bare_wall_s": 0.4, "ratio": 0.4, "lean_ratio": 0.8,
           "x_bare": 2.5, "lean_x_bare": 1.25}
    res = {"duration_s": 1.5, "mode": "auto", "repeat": 3, "machine": {"cores": 2, "cpu": "x"},
           "loadavg_before": [1.0, 2.0, 3.0], "loadavg_after": [4.0, 5.0, 6.0], "rows": [row]}
    p = tmp_path / "R.md"
    p.write_text("head\n")
    m.write_readme(res, p)
    m.write_readme({**res, "repeat": 5}, p)
    t = p.read_text()
    assert t.startswith("head\n") and t.count(m.BEGIN) == 1 and "interleaved, best of 5" in t and "best of 3" not in t
    assert "| 7 | 0.5000 | 0.7500 | 0.2500 | 0.3000 | 0.2000 | 0.4000 | 0.40 | 0.80 | 2.5x | 1.2x |" in t
    assert "load average 1.0 / 2.0 / 3.0 before, 4.0 / 5.0 / 6.0 after" in t
