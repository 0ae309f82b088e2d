"""The user boundary of ``ijc-rt`` (issue 12 part A): names, exit codes, one-line errors,
warnings, memory refusal, output checks.  In-process through :func:`ijc_rt.cli.main`."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import ijc_rt.cli as cli
from firmware_sim.plant import PlantLimitWarning
from firmware_sim.rig import RECORDED_SIGNALS
from ijc_rt import scenario as S
from ijc_rt.cli import _user
from ijc_rt.scenario import resources
from ijc_rt.core.servo import ServoBank

SHIPPED = Path(__file__).resolve().parents[1] / "firmware_sim" / "scenarios"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("ijc-rt: error: "), err
    assert "Traceback" not in err
    return lines[0]


def test_help_lists_exit_codes_and_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for code in (0, 1, 2, 3, 4):
        assert re.search(rf"^\s+{code}\s+\S", out, re.M), out
    assert "IJC_RT_DEBUG=1" in out and "scenarios" in out
    with pytest.raises(SystemExit):
        cli.main(["--version"])
    from ijc_rt import __version__
    assert capsys.readouterr().out.strip() == f"ijc-rt {__version__}"


def test_scenarios_lists_every_shipped_file_with_its_description(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = _run(capsys, "scenarios", "--json")
    assert rc == 0
    rows = json.loads(out)
    assert sorted(r["id"] for r in rows) == sorted(p.stem for p in SHIPPED.glob("*.toml"))
    import tomllib
    for r in rows:
        top = tomllib.loads(Path(r["path"]).read_text())["scenario"]
        assert r["description"] == top.get("description") and r["description"]
    rc, out, _ = _run(capsys, "scenarios")
    assert rc == 0 and all(ln.split()[0] in {r["id"] for r in rows} for ln in out.splitlines()[:len(rows)])


def test_describe_falls_back_to_the_first_comment(tmp_path: Path) -> None:
    f = tmp_path / "x.toml"
    f.write_text("# A first comment line\n[scenario]\nduration = 1.0\n")
    assert S.describe(f) == ("x", "A first comment line")


@pytest.mark.parametrize("arg", ["thesis_5_2", "thesis_5_2.toml", "thesis-5.2"])
def test_shipped_names_resolve_from_anywhere(arg: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert S.resolve(arg) == SHIPPED / "thesis_5_2.toml"
    own = tmp_path / "thesis_5_2.toml"     # a file in the working folder wins over the shipped one
    own.write_text("")
    assert S.resolve("thesis_5_2.toml") == Path("thesis_5_2.toml")


def test_unknown_name_exit_2_with_close_matches(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = _run(capsys, "run", "thesis5_2")
    assert rc == 2 and out == ""
    line = _one_error_line(err)
    assert "thesis_5_2" in line and "ijc-rt scenarios" in line


def test_bad_files_one_line_naming_the_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    binary = tmp_path / "bin.toml"
    binary.write_bytes(bytes(range(256)))
    nul = tmp_path / "nul.toml"
    nul.write_bytes(b"\x00\x01[scenario]\n")
    for f, why in ((binary, "not a text"), (tmp_path, "is a folder"), (nul, "not valid TOML"),
                   (tmp_path / "missing" / "x.toml", "no such file")):
        rc, _, err = _run(capsys, "run", str(f))
        line = _one_error_line(err)
        assert rc == 2 and str(f) in line and why in line, line


@pytest.mark.parametrize("duration", ["1e6", "1e12", "1e300", "1e308"])
def test_huge_durations_refused_before_allocation(duration: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    text = (SHIPPED / "default.toml").read_text()
    f = tmp_path / "long.toml"
    f.write_text(re.sub(r"^duration = .*$", f"duration = {duration}", text, count=1, flags=re.M))
    rc, out, err = _run(capsys, "run", str(f), "--quiet")
    line = _one_error_line(err)
    assert rc == 2 and out == ""
    # beyond the key's domain (at most a day): refused by the schema, naming the key
    assert "[scenario.duration]" in line and "86400" in line


def test_long_run_refused_by_the_memory_estimate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Inside the domain but too large to record: the estimate refuses it before allocating."""
    text = (SHIPPED / "default.toml").read_text()
    f = tmp_path / "day.toml"
    f.write_text(re.sub(r"^duration = .*$", "duration = 80000", text, count=1, flags=re.M))
    rc, out, err = _run(capsys, "run", str(f), "--quiet", "--max-memory", "1G")
    line = _one_error_line(err)
    assert rc == 2 and out == ""
    assert "[duration]" in line and "batch" in line and "--max-memory" in line


def test_max_memory_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # default: 2 s at 10 ms = 200 steps x 3 joints x 40 x 8 B = 192000 B
    est = resources.estimate_bytes(2.0, 0.01)
    assert est == pytest.approx(200 * 3 * RECORDED_SIGNALS * 8)
    rc, _, err = _run(capsys, "run", "default", "--quiet", "--max-memory", "100K")
    assert rc == 2 and "188 KiB" in _one_error_line(err)
    assert resources.parse_size("4G") == 4 * 2 ** 30 and resources.parse_size("1.5MiB") == 1.5 * 2 ** 20
    for bad in ("4X", "-1G", "0", "nan", ""):
        with pytest.raises(ValueError, match="--max-memory"):
            resources.parse_size(bad)
    rc, _, err = _run(capsys, "run", "default", "--max-memory", "lots")
    assert rc == 2 and "--max-memory" in _one_error_line(err)


def test_estimate_covers_what_the_run_allocates() -> None:
    """The estimate is an upper bound of the recorded arrays, and not a loose one."""
    r = S.run(S.load(SHIPPED / "thesis_5_3.toml"), progress=False)
    log = r.log
    arrays = [v for v in vars(log).values() if isinstance(v, np.ndarray)] + list(log.extra.values())
    recorded = sum(a.nbytes for a in arrays) + r.built.ref.pos.nbytes * 4
    est = resources.estimate_bytes(r.scenario.duration, r.scenario.T)
    assert recorded <= est <= 3 * recorded


def test_default_limit_is_half_of_memavailable() -> None:
    avail = resources.available_memory()
    assert avail is not None and avail > 0
    assert resources.default_limit() == pytest.approx(0.5 * avail, rel=0.2)


def test_plant_limit_warning_one_clean_line_once_and_in_json(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = _run(capsys, "run", "centralized_op_space_pd", "--json")
    assert rc == 0
    doc = json.loads(out)
    w = doc["warnings"]
    assert len(w) == len({x["kind"] for x in w}) >= 1
    j3 = next(x for x in w if x["joint"] == 3)
    assert j3["unit"] == "m" and (j3["lo"], j3["hi"]) == pytest.approx((0.1, 1.27))
    assert j3["excess"] > 0 and 0 < j3["t"] <= doc["duration_s"]
    assert re.fullmatch(r"joint 3 left its stroke \[0\.10, 1\.27\] m by [0-9.]+ [µm]?m at t = [0-9.]+ s"
                        r" \(not clipped\)", j3["message"]), j3["message"]
    rc, _, err = _run(capsys, "run", "centralized_op_space_pd")
    lines = [ln for ln in err.splitlines() if ln.startswith("warning:")]
    assert lines == [f"warning: {x['message']}" for x in w] and "plant.py" not in err
    rc, _, err = _run(capsys, "run", "centralized_op_space_pd", "--quiet")
    assert rc == 0 and err == ""


def test_warning_log_dedups_by_kind() -> None:
    log = _user.WarningLog(quiet=True)
    for t in (0.1, 0.2):
        log.add(PlantLimitWarning(f"joint 3 out at {t}", kind="joint 3 limit", joint=3), PlantLimitWarning)
    log.add("other thing", RuntimeWarning)
    log.add("other thing", RuntimeWarning)
    assert [e["kind"] for e in log.entries] == ["joint 3 limit", "RuntimeWarning:other thing"]
    assert log.entries[0]["joint"] == 3 and log.entries[0]["message"] == "joint 3 out at 0.1"


def test_fault_latched_exit_3_names_joint_time_bits(monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """input_max = 1 rad (motor side): joint 1's measured position passes it and the C core
    latches fault_input; the run completes, exit 3, the summary says where and when."""
    from ijc_rt.scenario import runner

    real_build = runner.build

    def tight(s, batch, factory):  # type: ignore[no-untyped-def]
        return real_build(s, batch, lambda cfgs: ServoBank([c.replace(input_max=1.0) for c in cfgs]))

    monkeypatch.setattr(runner, "build", tight)
    rc, out, _ = _run(capsys, "run", "thesis_5_2", "--json")
    assert rc == 3
    doc = json.loads(out)
    assert doc["faults"], doc["faults"]
    res = S.run(S.load(SHIPPED / "thesis_5_2.toml"), progress=False)
    pos_meas = res.log.pos_meas[:, 0, :]     # the run as built by the monkeypatched runner
    for f in doc["faults"]:
        j = f["joint"] - 1
        k = int(np.argmax(np.abs(pos_meas[:, j]) > 1.0))
        assert f["t"] == pytest.approx(res.log.t[k]) and "fault_input" in f["bits"]
    rc, out, _ = _run(capsys, "run", "thesis_5_2", "--quiet")
    assert rc == 3 and re.search(r"joint \d latched a fault at t = [0-9.]+ s: .*fault_input", out)


def test_internal_error_one_line_exit_4_and_debug_traceback(monkeypatch: pytest.MonkeyPatch,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    def boom(*a, **k):  # type: ignore[no-untyped-def]
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(S, "run", boom)
    rc, _, err = _run(capsys, "run", "default")
    line = _one_error_line(err)
    assert rc == 4 and "ZeroDivisionError" in line and "IJC_RT_DEBUG=1" in line
    monkeypatch.setenv("IJC_RT_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        cli.main(["run", "default"])


def test_missing_extra_one_line_before_the_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == "matplotlib" else real(n, *a))
    monkeypatch.setattr(S, "run", lambda *a, **k: pytest.fail("ran although the plot cannot be written"))
    for argv in (["run", "default", "--plot", str(tmp_path / "a.png")], ["demo", "--plot", str(tmp_path / "d.png")],
                 ["compare", "--out", str(tmp_path / "c")], ["adaptive-report", "--out", str(tmp_path / "a")]):
        rc, out, err = _run(capsys, *argv)
        assert rc == 2 and "pip install 'ijc_rt[plot]'" in _one_error_line(err), argv
    assert list(tmp_path.iterdir()) == []


def test_outputs_checked_before_the_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(S, "run", lambda *a, **k: pytest.fail("ran although the output is bad"))
    afile = tmp_path / "file"
    afile.write_text("x")
    for argv in (["run", "default", "--plot", str(afile / "x.png")], ["run", "default", "--plot", str(tmp_path)],
                 ["compare", "--out", str(afile)], ["demo", "--plot", str(afile / "sub" / "d.png")]):
        rc, _, err = _run(capsys, *argv)
        assert rc == 2 and "--" in _one_error_line(err), argv
    assert _user.output_file(str(tmp_path / "a" / "b" / "p.png"), "--plot")
    assert (tmp_path / "a" / "b").is_dir() and not (tmp_path / "a" / "b" / "p.png").exists()


def test_reports_link_only_written_images(tmp_path: Path) -> None:
    from ijc_rt.studies import compare

    text = compare.run_compare(str(tmp_path), plots=False, arm=False)
    assert "](" not in text and not list(tmp_path.glob("*.png"))


def test_json_target_consistent(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = _run(capsys, "run", "thesis_5_4_1", "--json", "--target", "host")
    doc = json.loads(out)
    assert rc == 0 and doc["target"] == doc["controller"]["target"] == "host"
    assert doc["ran_on"].startswith("host")


def test_plot_into_an_unwritable_folder_is_refused_before_the_run(capsys: pytest.CaptureFixture[str]) -> None:
    """/proc accepts os.access(W_OK) for root but no new file: refused up front, nothing run."""
    rc, out, err = _run(capsys, "run", "default", "--quiet", "--plot", "/proc/ijc_rt_plot.png")
    assert rc == 2 and out == "" and "--plot /proc/ijc_rt_plot.png" in _one_error_line(err)


def test_sweep_without_its_extra_is_one_line_naming_it(monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """An installed copy without ijc_rt[sweep]: exit 2 and the extra to install, no internal error."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pyarrow" else real(name, *a))
    rc, out, err = _run(capsys, "sweep", "payload_robustness", "--workers", "1", "--quiet")
    assert rc == 2 and "pip install 'ijc_rt[sweep]'" in _one_error_line(err)
