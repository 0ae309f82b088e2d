"""bench/README.md's sweep figures are the generated region of bench/sweep_dask.json, never typed."""
import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _mod():
    spec = importlib.util.spec_from_file_location("sweep_dask", ROOT / "bench" / "sweep_dask.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_readme_region_is_the_json():
    m = _mod()
    text = (ROOT / "bench" / "README.md").read_text()
    data = ROOT / "bench" / "sweep_dask.json"
    assert (m.BEGIN in text) == data.exists(), "README region and bench/sweep_dask.json go together"
    if data.exists():
        region = text[text.index(m.BEGIN):text.index(m.END) + len(m.END)]
        assert region == m.readme_region(json.loads(data.read_text())), \
            "bench/README.md sweep region is stale: run bench/sweep_dask.py --readme bench/sweep_dask.json"


def test_region_rewrite_replaces_only_the_region(tmp_path):
    m = _mod()
    run = {"execute_s": 2.0, "chunks": 4, "prepare_s": 0.5, "worker_cpu_s": [2.0], "cpu_s": 2.1,
           "scenarios_per_cpu_s": 100.0}
    row = {"chunk": 7, "in_process": {"execute_s": 1.5, "scenarios_per_cpu_s": 120.0}, "dask_1": run,
           "dask_2": {**run, "execute_s": 1.25, "scenarios_per_cpu_s": 90.0},
           "speedup_2_vs_1": 1.6, "work_per_cpu_2_vs_1": 0.9, "overhead_per_chunk_s": 0.125,
           "overhead_per_chunk_cpu_s": 0.025}
    res = {"n": 28, "machine": {"cores": 2, "cpu": "x"}, "loadavg_before": ["1.5"], "loadavg_after": ["2"],
           "rows": [row]}
    p = tmp_path / "R.md"
    p.write_text("head\n")
    m.write_readme(res, p)
    m.write_readme({**res, "n": 29}, p)
    t = p.read_text()
    assert t.startswith("head\n") and t.count(m.BEGIN) == 1 and "29 Stanford" in t and "28 Stanford" not in t
    assert "| 7 | 4 | 120 | 100 | 90 | 0.90 | 1.60x | 25 | 0.5 |" in t
    assert "0.5 free cores" in t and "too few" in t          # 2 cores, load 1.5
    m.write_readme({**res, "machine": {"cores": 8, "cpu": "x"}}, p)
    assert "6.5 free cores." in p.read_text() and "too few" not in p.read_text()
