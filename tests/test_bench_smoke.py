"""The benchmark suite runs at tiny sizes and writes valid JSON (timings are not checked)."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_bench_smoke_runs_and_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    p = subprocess.run([sys.executable, str(ROOT / "bench" / "run.py"), "--smoke", "--out", str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    res = json.loads(out.read_text())
    assert res["mode"] == "smoke"
    assert {"cpu", "python", "numpy"} <= set(res["machine"])
    for key in ("servo", "linear_joint", "stanford", "growth", "targets"):
        assert key in res
    rows = [r for r in res["servo"]["rows"] if "ns_per_joint_step" in r]
    assert {r["servo"] for r in rows} >= {"pi", "scheme3_svf_ff"}
    assert all(r["ns_per_joint_step"] > 0 for r in rows)
    for peer in (res["servo"]["simple_pid"], res["linear_joint"]["python_control"], res["stanford"]["rtb"]):
        assert "available" in peer and (peer["available"] or peer["reason"])
    assert len([t for t in res["targets"] if not t.get("informational")]) == 5 and all({"target", "measured", "goal", "met"} <= set(t) for t in res["targets"])
    assert "targets" in p.stdout       # the table is printed
