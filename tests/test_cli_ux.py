"""The user boundary, second pass: progress from the start, ``--plot`` checked up front, PIL
precision, design bandwidth and remedies in both directions, every variant validated, the
defaults' ``omega_n`` table, soft-run JSON keys, and the small things (one-line argparse errors,
``export-c -o -``, the exit table, no duplicate suggestions, titles and units on plots).
In-process through :func:`ijc_rt.cli.main` unless the test needs a subprocess."""
from __future__ import annotations

import gc
import importlib
import io
import json
import math
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import ijc_rt.cli as cli
from ijc_rt import scenario as S
from ijc_rt.scenario import progress as P
from test_cli_boundary import _one_error_line, _run     # the same in-process runner and one-line check

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "firmware_sim" / "scenarios"
B = importlib.import_module("ijc_rt.scenario.build")      # the module (``S.build`` is the function)
runner = importlib.import_module("ijc_rt.scenario.runner")


def _no_run(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(S, "run", lambda *a, **k: pytest.fail("ran although the input is bad"))


# ------------------------------------------------------------------ 1. progress from the start
class Clock:
    """A clock the test advances by hand (no timing in tests)."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_progress_line_phases_fraction_eta_and_close() -> None:
    buf, clk = io.StringIO(), Clock()
    bar = P.RunProgress("demo", stream=buf, min_time=0.5, every=0.1, clock=clk)
    bar.phase("feedforward", 100)
    assert buf.getvalue() == ""                      # nothing before min_time
    clk.t = 1.0
    bar.advance(25)                                  # 25 % after 1 s of the phase: 3 s left
    assert bar.line() == "demo: feedforward [#######                       ]  25.0%  eta 3.0 s"
    assert buf.getvalue().endswith(bar.line().ljust(79))
    clk.t = 1.05
    bar.advance(25)
    assert "50.0%" not in buf.getvalue()             # redrawn at most every 0.1 s
    clk.t = 2.0
    bar.phase("running", 1000)                       # a new phase is drawn at once
    assert buf.getvalue().endswith(f"{'demo: running [' + ' ' * 30 + ']   0.0%  eta ?':<79}")
    for k in (1, 63):
        bar.tick(k)                                  # only every 64th step looks at the clock
    assert bar._done == 0
    clk.t = 3.0
    bar.tick(640)
    assert bar.line().startswith("demo: running [") and "64.0%" in bar.line()
    bar.close()
    assert buf.getvalue().endswith(f"\r{'demo: done in 3.0 s':<79}\n")
    assert bar.phases == ["feedforward", "running"]


def test_progress_is_not_drawn_into_a_pipe_and_a_warning_gets_its_own_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert not P.RunProgress("x").enabled             # stderr is not a terminal here
    buf, clk = io.StringIO(), Clock()
    seen: list[str] = []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda m, *a, **k: seen.append(buf.getvalue())  # type: ignore[assignment]
        with P.RunProgress("x", stream=buf, min_time=0.0, clock=clk) as bar:
            bar.phase("running", 10)
            warnings.warn("joint 3 left its stroke")
    assert seen and seen[0].endswith("\r" + " " * 79 + "\r"), seen   # the line was blanked first


def test_a_run_reports_every_phase_from_the_build_on(monkeypatch: pytest.MonkeyPatch) -> None:
    bars: list[P.RunProgress] = []

    def make(label: str, min_time: float = 0.5) -> P.RunProgress:
        bars.append(P.RunProgress(label, stream=io.StringIO(), min_time=0.0, every=0.0))
        return bars[-1]

    monkeypatch.setattr(runner, "RunProgress", make)
    S.run(S.load(SHIPPED / "default.toml"))
    (bar,) = bars
    assert bar.phases == ["desired path", "inertia along the path", "plant and servos", "feedforward",
                          "allocating", "running", "metrics"]
    text = bar.stream.getvalue()  # type: ignore[attr-defined]
    assert "default: running [" in text and "eta" in text and text.endswith("\n")


def test_a_long_run_draws_its_first_phase_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: dict[str, float] = {}

    class Stop(Exception):
        pass

    def make(label: str, min_time: float = 0.5) -> P.RunProgress:
        seen["min_time"] = min_time
        raise Stop

    monkeypatch.setattr(runner, "RunProgress", make)
    s = S.load(SHIPPED / "default.toml")
    for steps, want in ((runner.LONG_RUN_STEPS - 1, 0.5), (runner.LONG_RUN_STEPS, 0.0)):
        with pytest.raises(Stop):
            S.run(s.replace(duration=steps * s.T), max_memory=float("inf"))
        assert seen["min_time"] == want, steps


def test_the_chunked_build_gives_the_same_bits(monkeypatch: pytest.MonkeyPatch) -> None:
    """Inertia along the path and feedforward, in chunks of 7 samples, equal one whole-path call."""
    from ijc_rt.control.feedforward import computed_torque_voltage
    from ijc_rt.scenario.joint_models import effective_inertia

    s = S.load(SHIPPED / "default.toml")
    whole = S.build(s)
    q = whole.q_d
    b_ref = effective_inertia(s.arm, average="trajectory", q_traj=q) * s.controller.design_inertia_scale
    v_ref = computed_torque_voltage(s.arm, s.drives, b_ref, q, whole.qd_d, whole.qdd_d, s.controller.computed_torque)
    monkeypatch.setattr(B, "CHUNK", 7)
    small = S.build(s)
    assert np.array_equal(small.b_bar, b_ref) and np.array_equal(whole.b_bar, b_ref)
    assert np.array_equal(small.v_ff[:, 0, :], v_ref) and np.array_equal(whole.v_ff[:, 0, :], v_ref)


# ------------------------------------------------------------------ 2. --plot checked before the run
@pytest.mark.parametrize("name,why", [("out.txt", "cannot write '.txt'"), ("", "expected a file name"),
                                      ("  ", "expected a file name"), ("sub/", "is a folder"),
                                      (".", "is a folder")])
def test_bad_plot_names_refused_before_the_run(name: str, why: str, monkeypatch: pytest.MonkeyPatch,
                                               tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    _no_run(monkeypatch)
    for cmd in (["run", "default"], ["demo"]):
        rc, out, err = _run(capsys, *cmd, "--plot", name)
        assert rc == 2 and out == "" and why in _one_error_line(err), (cmd, err)
    assert list(tmp_path.iterdir()) == []


def test_plot_without_extension_names_the_file_it_writes(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    rc, _, err = _run(capsys, "run", "default", "--quiet", "--plot", "outplot")
    assert rc == 0 and "plot written to outplot.png" in err
    assert [p.name for p in tmp_path.iterdir()] == ["outplot.png"]
    assert (tmp_path / "outplot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------------ 3. PIL
def test_pil_double_is_refused_and_pil_runs_report_float(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    _no_run(monkeypatch)
    rc, out, err = _run(capsys, "run", "thesis_5_2", "--target", "pil", "--precision", "double")
    assert rc == 2 and out == "" and "--precision double" in _one_error_line(err)
    text = (SHIPPED / "thesis_5_2.toml").read_text(encoding="utf-8")
    f = tmp_path / "p.toml"
    f.write_text(text.replace("[controller]\n", "[controller]\ntarget = \"pil\"\n", 1), encoding="utf-8")
    assert S.load(f).controller.precision == "float"      # what runs on the Cortex-M4F
    f.write_text(text.replace("[controller]\n", "[controller]\ntarget = \"pil\"\nprecision = \"double\"\n", 1),
                 encoding="utf-8")
    with pytest.raises(S.ScenarioError) as ei:
        S.load(f)
    assert ei.value.key == "controller.precision"


def test_staging_the_installed_firmware_tree_closes_its_files(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The stub Makefile of an installed copy is read on every PIL run: no unclosed-file warning."""
    from ijc_rt.pil import toolchain

    here = tmp_path / "pkg"
    for rel in ("_src/csrc/ijc_rt.h", "_src/mk/cross.mk"):
        (here / rel).parent.mkdir(parents=True, exist_ok=True)
        (here / rel).write_text("x\n")
    monkeypatch.setattr(toolchain, "_HERE", str(here))
    monkeypatch.setattr(toolchain, "ROOT", str(tmp_path / "cache"))
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        toolchain._stage()
        toolchain._stage()                      # the second run reads the Makefile written by the first
        gc.collect()
    assert not [w for w in got if issubclass(w.category, ResourceWarning)], [str(w.message) for w in got]
    assert (tmp_path / "cache" / "Makefile").read_text() == toolchain._STUB_MAKEFILE


# ------------------------------------------------------------------ 4. design: bandwidth and remedies
@pytest.mark.parametrize("wn", [1e-3, 1e-12, 1.0, 5.0])
def test_bandwidth_is_the_minus_3db_point_without_a_floor(wn: float) -> None:
    from ijc_rt.design import Drive, design, predict

    p = predict(design("scheme1", Drive(9.9, 0.1), wn, 0.8))
    num, den = p.ref_to_pos

    def mag(w: float) -> float:
        return abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))
    dc = abs(num[-1] / den[-1])
    # bisection tolerance 1e-9 on log w: |H| at the answer equals dc/sqrt 2 to ~1e-9 relative
    assert mag(p.bandwidth) == pytest.approx(dc / math.sqrt(2), rel=1e-6)
    # the first crossing: |H| is above the level on a fine grid below it
    w = np.logspace(math.log10(p.bandwidth) - 4, math.log10(p.bandwidth * (1 - 1e-6)), 2000)
    assert all(mag(x) >= dc / math.sqrt(2) for x in w)


@pytest.mark.parametrize("args,want", [
    (["--omega-n", "20", "--zeta", "0.1"], r"raise --zeta to ([\d.e+-]+) and lower --omega-n to ([\d.e+-]+)"),
    (["--omega-n", "1e-12"], r"raise --omega-n to ([\d.e+-]+)$"),
    (["--omega-n", "5", "--zeta", "0.1"], r"raise --zeta to ([\d.e+-]+)$"),
])
def test_design_remedy_names_the_setting_that_passes(args: list[str], want: str,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    base = ["design", "scheme1", "--k-m", "9.9", "--T-m", "0.1"]
    assert cli.main(base + args) == 1
    out = capsys.readouterr().out
    m = re.search(want, next(ln for ln in out.splitlines() if "to pass:" in ln).strip())
    assert m, out
    fixed = list(args)
    opts = re.findall(r"(--[\w-]+) to ([\d.e+-]+)", m.group(0))
    for opt, val in opts:
        if opt in fixed:
            fixed[fixed.index(opt) + 1] = val
        else:
            fixed += [opt, val]
    assert cli.main(base + fixed) == 0, fixed              # the named values pass
    capsys.readouterr()


def test_scenario_remedy_searches_zeta_too(tmp_path: Path) -> None:
    """scheme 3 with a tachometer at omega_n = 20 (the docs' table: 18.5 passes): every suggestion passes."""
    text = ("[scenario]\nduration = 1.0\n[controller]\nomega_n = 20.0\nvel_source = \"tach\"\n[sensors]\n"
            "tach_bits = 14\n[trajectory]\nstart = [0.0, 0.5, 0.5]\n[[trajectory.segment]]\n"
            "kind = \"joint_quintic\"\nto = [0.3, 0.7, 0.7]\nt0 = 0.0\nt1 = 0.8\n")
    f = tmp_path / "s.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(S.ScenarioError) as ei:
        S.build(S.load(f))
    msg = str(ei.value)
    found = re.findall(r"(raise|lower) controller\.(\w+)(?: \(joint 1\))? to (?:<= )?([\d.]+)", msg)
    assert {k for _, k, _ in found} >= {"svf_zeta", "omega_n", "zeta"}, msg
    for _, key, val in found:
        line = f"{key} = {val}"
        t2 = text.replace("[controller]\n", f"[controller]\n{line}\n") if key != "omega_n" else \
            text.replace("omega_n = 20.0", line)
        f.write_text(t2, encoding="utf-8")
        S.build(S.load(f))                                 # passes: no error


# ------------------------------------------------------------------ 5. every variant validated on load
def test_a_bad_value_in_an_unselected_variant_is_refused_on_load(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    text = (SHIPPED / "thesis_5_2.toml").read_text(encoding="utf-8")
    i = text.index("[variants.control1.controller.adaptive]")
    j = text.index("sigma", i)
    k = text.index("\n", j)
    f = tmp_path / "v.toml"
    f.write_text(text[:j] + "sigma = nan" + text[k:], encoding="utf-8")
    for variant in (None, "fixed", "control2"):
        with pytest.raises(S.ScenarioError) as ei:
            S.load(f, variant=variant)
        assert ei.value.key == "variants.control1.controller.adaptive.sigma", str(ei.value)
    _no_run(monkeypatch)
    rc, out, err = _run(capsys, "run", str(f))
    assert rc == 2 and "variants.control1.controller.adaptive.sigma" in _one_error_line(err)


def test_a_variant_that_breaks_a_base_key_names_the_variant(tmp_path: Path) -> None:
    """The variant sets a value that makes the file's own trajectory end after the run."""
    text = (SHIPPED / "default.toml").read_text(encoding="utf-8") + "\n[variants.short.scenario]\nduration = 1.0\n"
    f = tmp_path / "d.toml"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(S.ScenarioError) as ei:
        S.load(f)
    assert "[variants.short] merged" in str(ei.value) and ei.value.key.startswith("trajectory.segment")


def test_every_shipped_file_loads_with_every_variant() -> None:
    for p in SHIPPED.glob("*.toml"):
        S.load(p)
        for v in S.variant_names(p):
            assert S.load(p, variant=v).variant == v


# ------------------------------------------------------------------ 6. docs and defaults, soft JSON
def _gen() -> Any:
    spec = importlib.util.spec_from_file_location("gen_scenarios_md", ROOT / "docs" / "gen_scenarios_md.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_docs_table_of_the_largest_omega_n_is_what_the_check_gives() -> None:
    """The T = 0.01 s rows (the default period) recomputed; the generator writes the others."""
    gen = _gen()
    doc = (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8")
    for v in gen.VEL_SOURCES:
        assert gen.omega_row(0.01, v) in doc.splitlines(), v
    assert len([ln for ln in doc.splitlines() if re.match(r"\| 0\.0\d+ \| (svf|tach) \|", ln)]) == \
        len(gen.PERIODS) * len(gen.VEL_SOURCES)


def test_the_docs_omega_n_table_decides_refusal(tmp_path: Path) -> None:
    """Scheme 3, tachometer, T = 0.01 s: the docs' value passes, 20 rad/s is refused."""
    gen = _gen()
    row = gen.omega_row(0.01, "tach").split("|")
    w3 = float(row[-2])
    s = gen.defaults_scenario(0.01, "tach", "scheme3")
    c_ok = s.controller.replace(omega_n=np.full(3, w3), sampled_check="error")
    S.build(s.replace(controller=c_ok))
    c_bad = s.controller.replace(omega_n=np.full(3, 20.0), sampled_check="error")
    with pytest.raises(S.ScenarioError, match="sampled-data check failed"):
        S.build(s.replace(controller=c_bad))


@pytest.mark.parametrize("name", ["vsa_static", "vsa_step"])
def test_soft_runs_json_have_the_keys_every_run_has(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = _run(capsys, "run", name, "--json")
    doc = json.loads(out)
    assert rc == 0 and doc["faults"] == [] and doc["warnings"] == [] and doc["target"] == "host"
    assert doc["ran_on"].startswith("host")
    rc, out, _ = _run(capsys, "run", "default", "--json")
    assert {"faults", "warnings", "target", "ran_on", "scenario", "source"} <= set(json.loads(out))


def test_soft_fault_lines() -> None:
    from ijc_rt.scenario.report import format_faults

    assert format_faults([{"run": "elastic, ref=link", "joint": 2, "samples": 7}]) == \
        "run elastic, ref=link: joint 2 latched a fault (7 faulted samples)"
    assert format_faults([{"copy": 1, "joint": 1, "t": 0.5, "bits": ["fault_input"]}]) == \
        "copy 1: joint 1 latched a fault at t = 0.5 s: fault_input"


# ------------------------------------------------------------------ 7. small things
def test_suggestions_name_each_candidate_once(capsys: pytest.CaptureFixture[str]) -> None:
    for typo, want in (("defualt", "default"), ("vsa_stp", "vsa_step")):
        rc, _, err = _run(capsys, "run", typo)
        line = _one_error_line(err)
        hint = re.search(r"did you mean (.*)\?", line)
        assert rc == 2 and hint, line
        names = hint.group(1).split(", ")
        assert want in names and len(names) == len(set(names)), names


def test_export_c_dash_writes_standard_output(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run(capsys, "export-c", "thesis_5_2", "-o", "-")
    assert rc == 0 and out.startswith("/*") and "ijc_servo_cfg_t" in out
    assert "wrote standard output" in err and list(tmp_path.iterdir()) == []
    rc, _, _ = _run(capsys, "export-c", "thesis_5_2", "-o", "j.h", "--quiet")
    assert rc == 0 and (tmp_path / "j.h").read_text(encoding="ascii") == out


@pytest.mark.parametrize("argv,names", [
    (["run", "default", "--bogus", "x"], ("unrecognized arguments: --bogus x", "ijc-rt run --help")),
    (["run"], ("required: scenario", "ijc-rt run --help")),
    (["rn"], ("invalid choice: 'rn'", "ijc-rt --help")),
    (["design", "scheme1", "--k-m", "nan", "--T-m", "1", "--omega-n", "1"], ("--k-m", "ijc-rt design --help")),
    ([], ("required: COMMAND", "ijc-rt --help")),
])
def test_argparse_errors_are_one_line(argv: list[str], names: tuple[str, str],
                                      capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    err = capsys.readouterr().err
    line = _one_error_line(err)
    assert e.value.code == 2 and all(n in line for n in names) and "usage:" not in err, err


def test_exit_table_in_help_and_readme_lists_every_code(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    out = capsys.readouterr().out
    for code in cli.EXIT_CODES:
        assert re.search(rf"^\s+{code}\s+\S", out, re.M), code
    assert "memory limit" in cli.EXIT_CODES[2] and cli.EXIT_CODES[130].startswith("interrupted")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    table = re.findall(r"^\| (\d+) \| ", readme.split("Exit status", 1)[1].split("\n\n", 2)[1], re.M)
    assert [int(c) for c in table] == sorted(cli.EXIT_CODES)


def _saved_figure(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    import matplotlib.figure

    figs: list[Any] = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, *a, **k: figs.append(self))
    return figs


def test_long_titles_are_wrapped_not_cut(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    desc = "a description " * 20
    text = (SHIPPED / "default.toml").read_text(encoding="utf-8")
    text = re.sub(r'^description = .*$', f'description = "{desc}"', text, count=1, flags=re.M)
    text = text.replace("duration = 2.0", "duration = 1.6")
    f = tmp_path / "d.toml"
    f.write_text(text, encoding="utf-8")
    figs = _saved_figure(monkeypatch)
    S.plot(S.run(S.load(f), progress=False), str(tmp_path / "x.png"))
    title = figs[0]._suptitle.get_text()
    assert " ".join(title.split()) == f"default: {desc}".strip() and "\n" in title


def test_saturation_plot_labels_carry_units(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from ijc_rt.studies.compare_saturation import LIMIT_UNIT, plot_saturation

    t = np.linspace(0, 1, 11)
    rows = [{"scheme": 1, "limit": "sat_u", "value": 0.289}, {"scheme": 2, "limit": "sat_V", "value": 3.0}]
    sat = {"rows": rows, "t": t, "err": np.zeros((11, 2)), "err0": np.zeros((11, 3)),
           "sat_on": [np.zeros(11, bool), np.zeros(11, bool)]}
    figs = _saved_figure(monkeypatch)
    plot_saturation(sat, str(tmp_path / "s.png"))
    labels = [ln.get_label() for a in figs[0].axes for ln in a.get_lines()]
    assert "scheme 1, sat_u ±0.289 V" in labels and "scheme 2, sat_V ±3 rad/s" in labels
    assert LIMIT_UNIT == {"sat_V": "rad/s", "sat_A": "rad/s²", "sat_u": "V"}


# ------------------------------------------------------------------ 12. the house: docs that list files
def test_tests_readme_lists_every_test_file() -> None:
    readme = (ROOT / "tests" / "README.md").read_text(encoding="utf-8")
    files = [p.relative_to(ROOT / "tests").as_posix() for p in sorted((ROOT / "tests").glob("test_*.py"))]
    files += [p.relative_to(ROOT / "tests").as_posix() for d in ("c", "fuzz")
              for p in sorted((ROOT / "tests" / d).glob("*.c"))]
    assert [f for f in files if f"`{f}`" not in readme] == []


def test_scenario_package_docstring_names_every_module() -> None:
    doc = S.__doc__ or ""
    mods = sorted(p.stem for p in (ROOT / "ijc_rt" / "scenario").glob("*.py") if p.stem != "__init__")
    assert [m for m in mods if f":mod:`.{m}`" not in doc] == []


def test_sweep_report_says_why_a_metric_is_nan() -> None:
    from ijc_rt.sweep.report import nan_notes

    rows = [{"status": "ok", "cart_max_err": math.nan, "max_err_j1": 0.1, "x_r_meas_j2": math.nan},
            {"status": "error", "cart_max_err": 1.0, "max_err_j1": math.nan, "x_r_meas_j2": 3.0}]
    notes = nan_notes(["cart_max_err", "max_err_j1", "x_r_meas_j2"], rows)
    assert len(notes) == 2 and notes[0].startswith("- `cart_max_err` is nan: the base scenario's path is in joint")
    assert notes[1].startswith("- `x_r_meas_j2` is nan: a joint without a [[disturbance]]")
    assert nan_notes(["cart_max_err"], [{"status": "ok", "cart_max_err": 0.002}]) == []


def test_an_interrupted_run_does_not_say_done() -> None:
    buf, clk = io.StringIO(), Clock()
    with pytest.raises(KeyboardInterrupt):
        with P.RunProgress("x", stream=buf, min_time=0.0, clock=clk) as bar:
            bar.phase("running", 10)
            raise KeyboardInterrupt
    assert "done" not in buf.getvalue() and buf.getvalue().endswith("\n")
