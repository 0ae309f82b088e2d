"""Sweep results that are never wrong without a sign: checksummed chunks verified on read
(altered and garbled files recomputed, named), one plan per output directory (the lock),
soft-joint bases refused up front, error rows naming the exception and where, exit
statuses, option domains, another --chunk on rerun, progress lines only on a terminal."""
from __future__ import annotations

import io
import json
import os
import struct
import subprocess
import sys
import tomllib
from collections import Counter
from pathlib import Path

import pytest

pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")

import pyarrow.parquet as pq  # noqa: E402

from ijc_rt.cli import main  # noqa: E402
from ijc_rt.cli.sweep import status_exit  # noqa: E402
from ijc_rt.sweep import load_results, parse, run_sweep  # noqa: E402
from ijc_rt.sweep import batch as B  # noqa: E402
from ijc_rt.sweep.execute import Progress  # noqa: E402
from ijc_rt.sweep.store import LOCK, Damaged  # noqa: E402

DOC = """
[sweep]
name = "NAME"
base = "thesis_5_4_1"
chunk = 2
metrics = ["max_err"]
[set]
"controller.sampled_check" = "warn"
[axes]
"controller.zeta" = [0.7, 0.8, 0.9, 1.0]
"""


def spec(name: str = "trust", zetas: str = "") -> object:
    doc = DOC.replace("NAME", name)
    if zetas:
        doc = doc.replace("[0.7, 0.8, 0.9, 1.0]", zetas)
    return parse(tomllib.loads(doc), source=f"{name}.toml")


def write_file(tmp: Path, name: str = "trust", zetas: str = "") -> Path:
    f = tmp / f"{name}.toml"
    doc = DOC.replace("NAME", name)
    f.write_text(doc.replace("[0.7, 0.8, 0.9, 1.0]", zetas) if zetas else doc)
    return f


def rows_of(out: Path) -> list[dict]:
    """The rows without the chunk column, NaN as the text "nan" (so that equal rows compare equal)."""
    return [{k: ("nan" if isinstance(v, float) and v != v else v) for k, v in r.items() if k != "chunk"}
            for r in load_results(out).to_pylist()]


@pytest.fixture(scope="module")
def done(tmp_path_factory) -> tuple[Path, list[dict]]:
    out = tmp_path_factory.mktemp("done")
    run_sweep(spec(), out, workers=1, progress=False)
    return out, rows_of(out)


def copy_of(done: tuple[Path, list[dict]], tmp: Path) -> Path:
    import shutil
    shutil.copytree(done[0], tmp / "out")
    return tmp / "out"


def test_a_chunk_with_8_bytes_of_a_metric_overwritten_is_recomputed_and_named(done, tmp_path, capsys):
    out = copy_of(done, tmp_path)
    f = out / "chunks" / "chunk-00001.parquet"
    v = pq.read_table(f).column("max_err_j1")[0].as_py()
    data = f.read_bytes()
    at = data.index(struct.pack("<d", v))            # the metric's 8 bytes in the data page
    f.write_bytes(data[:at] + struct.pack("<d", 1.2345) + data[at + 8:])
    with pytest.raises(Damaged, match="chunk-00001.parquet: its rows do not match their checksum"):
        load_results(f)
    (out / "results.parquet").unlink()
    with pytest.raises(Damaged, match="chunk-00001.parquet"):
        load_results(out)
    rc = main(["sweep", str(write_file(tmp_path)), "--out", str(out), "--workers", "1", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 0
    assert "chunk-00001.parquet" in err and "recomputed" in err
    assert rows_of(out) == done[1]


def test_a_garbled_data_page_is_recomputed_naming_the_file(done, tmp_path, capsys):
    out = copy_of(done, tmp_path)
    f = out / "chunks" / "chunk-00000.parquet"
    data = bytearray(f.read_bytes())
    data[8:200] = b"\xff" * 192                        # past the magic: the first data pages
    f.write_bytes(bytes(data))
    rc = main(["sweep", str(write_file(tmp_path)), "--out", str(out), "--workers", "1", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 0 and "chunk-00000.parquet" in err and "recomputed" in err
    assert rows_of(out) == done[1]


def test_results_file_altered_after_the_run_is_refused_by_report_only(done, tmp_path, capsys):
    out = copy_of(done, tmp_path)
    tab = pq.read_table(out / "results.parquet")
    meta = tab.schema.metadata
    col = tab.column_names.index("max_err_j1")
    import pyarrow as pa
    changed = tab.set_column(col, "max_err_j1", pa.array([0.5] * tab.num_rows))
    pq.write_table(changed.replace_schema_metadata(meta), out / "results.parquet")
    rc = main(["sweep", str(write_file(tmp_path)), "--out", str(out), "--report-only", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "results.parquet" in err and "checksum" in err and len(err.strip().splitlines()) == 1


def _lock(out: Path, pid: int, plan: str, name: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    stat = Path(f"/proc/{pid}/stat")
    start = stat.read_text().rsplit(")", 1)[1].split()[19] if stat.exists() else ""
    (out / LOCK).write_text(json.dumps({"pid": pid, "host": os.uname().nodename, "plan": plan, "name": name,
                                        "start": start, "since": "earlier"}))


def test_a_directory_being_written_by_another_plan_is_refused_naming_it(tmp_path, capsys):
    import socket
    assert socket.gethostname() == os.uname().nodename
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        _lock(tmp_path / "out", other.pid, "f" * 64, "someone_else")
        rc = main(["sweep", str(write_file(tmp_path)), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2 and str(tmp_path / "out") in err and "someone_else" in err and "ffffffffffff" in err
        assert f"pid {other.pid}" in err and not (tmp_path / "out" / "chunks").exists()
        # the same plan held by a live run: refused too, saying so
        from ijc_rt.sweep import prepare
        plan, _ = prepare(spec())
        _lock(tmp_path / "out", other.pid, plan, "trust")
        rc = main(["sweep", str(write_file(tmp_path)), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2 and "same plan" in err
    finally:
        other.kill()
        other.wait()


def test_a_stale_lock_of_a_dead_process_is_recognised_and_taken_over(done, tmp_path, capsys):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    _lock(tmp_path / "out", dead.pid, "0" * 64, "crashed")
    rc = main(["sweep", str(write_file(tmp_path)), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 0 and "stale lock" in err and f"pid {dead.pid}" in err
    assert not (tmp_path / "out" / LOCK).exists() and rows_of(tmp_path / "out") == done[1]


def test_finished_results_of_another_plan_are_refused_unless_replaced(done, tmp_path, capsys):
    out = copy_of(done, tmp_path)
    other = write_file(tmp_path, "other", "[0.75, 0.85]")
    assert main(["sweep", str(other), "--out", str(out), "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "another plan" in err and "'trust'" in err and "--replace" in err
    assert rows_of(out) == done[1]                              # untouched
    assert main(["sweep", str(other), "--out", str(out), "--workers", "1", "--quiet", "--replace"]) == 0
    assert [r["controller.zeta"] for r in rows_of(out)] == [0.75, 0.85]


def test_two_different_sweeps_started_into_one_directory_one_is_refused(tmp_path):
    """The issue's race: two CLI runs of different plans into one --out, started together."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    cmd = [sys.executable, "-m", "ijc_rt", "sweep", "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]
    a = subprocess.Popen(cmd + [str(write_file(tmp_path, "a"))], stderr=subprocess.PIPE, text=True, env=env)
    b = subprocess.Popen(cmd + [str(write_file(tmp_path, "b", "[0.75, 0.85]"))], stderr=subprocess.PIPE,
                         text=True, env=env)
    ra, ea = a.wait(), a.stderr.read()
    rb, eb = b.wait(), b.stderr.read()
    assert sorted([ra, rb]) == [0, 2], (ea, eb)
    refused = ea if ra == 2 else eb
    assert str(tmp_path / "out") in refused and ("'a'" in refused or "'b'" in refused)
    names = {r["controller.zeta"] for r in rows_of(tmp_path / "out")}
    assert names in ({0.7, 0.8, 0.9, 1.0}, {0.75, 0.85})           # one plan's rows, never a mix


@pytest.mark.parametrize("base", ["vsa_step", "sea_stanford"])
def test_a_soft_joint_base_is_refused_before_anything_runs(tmp_path, capsys, base):
    f = tmp_path / "soft.toml"
    axis = '"vsa.step" = [0.1, 0.2]' if base == "vsa_step" else '"controller.zeta" = [0.8, 0.9]'
    f.write_text(f'[sweep]\nbase = "{base}"\n[axes]\n{axis}\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "plant.type" in err and "rigid-arm scenarios only" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_an_error_row_names_the_exception_its_message_and_where(tmp_path, monkeypatch):
    def broken(task, pts, bkeys=None):
        raise AssertionError()
    monkeypatch.setattr(B, "run_group", broken)
    run_sweep(spec(), tmp_path, workers=1, progress=False)
    r = load_results(tmp_path).to_pylist()[0]
    assert r["status"] == "error"
    assert r["reason"].startswith("AssertionError: (no message) (at tests/test_sweep_trust.py:")
    assert "in broken)" in r["reason"]


def test_error_rows_exit_1_and_the_throughput_counts_computed_rows_only(tmp_path, capsys):
    f = tmp_path / "combo.toml"         # each value valid alone; T = 5 ms with a 2 ms RK4 step is not
    f.write_text('[sweep]\nbase = "thesis_5_4_1"\nchunk = 2\n[axes]\n"scenario.T" = [0.01, 0.005]\n'
                 '"scenario.substep" = [0.0025, 0.002]\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--workers", "1"]) == 1
    cap = capsys.readouterr()
    assert "1 error and 0 faulted rows of 4 (exit 1" in cap.err
    assert "of which 3 simulated" in cap.out


@pytest.mark.parametrize("statuses, rc", [
    ({"ok": 5}, 0), ({"ok": 3, "refused": 2}, 0), ({"refused": 4}, 0), ({"ok": 3, "faulted": 1}, 3),
    ({"ok": 1, "error": 1}, 1), ({"faulted": 2, "error": 1}, 1)])
def test_exit_status_of_the_row_statuses(statuses, rc):
    assert status_exit(Counter(statuses)) == rc


@pytest.mark.parametrize("opt, val, why", [
    ("--workers", "-3", "must be an integer in 1..1024"), ("--workers", "0", "must be an integer in 1..1024"),
    ("--chunk", "0", "must be an integer in 1..100000"), ("--chunk", "-5", "must be an integer in 1..100000"),
    ("--chunk", "1000000000", "must be an integer in 1..100000"),
    ("--out", "/proc/x", "cannot write in the folder /proc"), ("--out", "", "an output folder name is required"),
    ("--scheduler", "localhost", "not a scheduler address")])
def test_every_option_is_checked_before_anything_starts(tmp_path, capsys, opt, val, why):
    argv = ["sweep", str(write_file(tmp_path)), "--workers", "1", "--out", str(tmp_path / "out")]
    argv = [a for i, a in enumerate(argv) if not (a == opt or (i and argv[i - 1] == opt))] + [opt, val]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert why in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_out_that_is_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    assert main(["sweep", str(write_file(tmp_path)), "--workers", "1", "--out", str(tmp_path / "f")]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err


def test_another_chunk_size_on_rerun_says_so_and_gives_the_same_rows(done, tmp_path, capsys):
    out = copy_of(done, tmp_path)
    (out / "results.parquet").unlink()
    rc = main(["sweep", str(write_file(tmp_path)), "--out", str(out), "--workers", "1", "--quiet", "--chunk", "3"])
    err = capsys.readouterr().err
    assert rc == 0
    assert "2 finished chunks of this plan were cut with chunk = 2, not 3" in err and "--chunk 2" in err
    assert rows_of(out) == done[1]


def test_progress_lines_only_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    pipe, tty = io.StringIO(), Tty()
    for stream in (pipe, tty):
        p = Progress(2, 4, True, stream)
        p.update(2)
        p.close()
    assert pipe.getvalue() == "" and tty.getvalue().startswith("\rsweep: chunks 1/2")


def test_memos_hold_designs_across_chunks(tmp_path):
    """Chunk 0 and chunk 1 need the same two designs (payload mass does not enter the design):
    each is made once, the second chunk takes both from the cache; rows equal a cold run's."""
    doc = {"sweep": {"name": "memo", "base": "thesis_5_3", "chunk": 2, "metrics": ["max_err"]},
           "axes": {"payload.mass": [1.0, 2.0], "controller.zeta": [0.75, 0.85]}}
    B.clear_caches()
    run_sweep(parse(doc, source="memo.toml"), tmp_path / "a", workers=1, progress=False)
    d = B.MEMOS["design"]
    assert (d.misses, d.hits) == (2, 2)
    g = B.MEMOS["group"]
    assert g.misses == 1 and g.hits >= 2          # parsed once (the up-front check), reused by both chunks
    warm = rows_of(tmp_path / "a")
    run_sweep(parse(doc, source="memo.toml"), tmp_path / "b", workers=1, progress=False)   # all from cache
    assert rows_of(tmp_path / "b") == warm
