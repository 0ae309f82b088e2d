"""``ijc-rt export-fmu``: the FMI 2.0 co-simulation FMU of a scenario's servos (docs/fmu.md).

Every comparison with the cffi build is BIT for bit (float64 bit patterns, uint32 status words):
the FMU's binary is compiled from the same sources with the same floating-point flags
(``-O2 -ffp-contract=off -fno-fast-math``), so there is no tolerance to justify.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.model_description import read_build_description
from fmpy.validation import validate_fmu

from firmware_sim.plant import PlantLimitWarning
from ijc_rt import scenario as S
from ijc_rt.core.constants import St
from ijc_rt.core.servo import IN_FIELDS, OUT_FIELDS, ServoBank
from ijc_rt.export.c_header import leaf_fields
from ijc_rt.export.fmu import export_fmu, header_docs, step_count
from ijc_rt.export.fmu_sim import FmuLog, FmuServos, fmu_servo_factory
from ijc_rt import backend
from ijc_rt.scenario.shipped import shipped

#: every shipped scenario variant an FMU is exported from (decentralized servos on the rigid arm);
#: pinned so that a scenario that stops being exportable fails here instead of dropping out
EXPORTABLE = [("default", None)] + [(f"thesis_{n}", v) for n in ("5_2", "5_3", "5_4_1", "5_4_2")
                                    for v in (None, "fixed", "control1", "control2", "control3")] + [
    ("thesis_5_4_1", "control1_runA"), ("thesis_5_4_1", "control1_runB"), ("gain_schedule", "unscheduled")]
PRECISIONS = ("double", "float")
_FMUS: dict[tuple[str, str | None, str], str] = {}
_RUNS: dict[tuple[str, str | None], object] = {}


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fmu")


def fmu(d: Path, name: str, variant: str | None, precision: str) -> str:
    key = (name, variant, precision)
    if key not in _FMUS or not os.path.exists(_FMUS[key]):
        path = str(d / f"{name}_{variant or 'base'}_{precision}.fmu")
        export_fmu(name, path, variant=variant, precision=precision)
        _FMUS[key] = path
    return _FMUS[key]


def recorded(name: str, variant: str | None):
    """The servo inputs of the closed-loop run of the scenario (cffi build, double), (N, J, 19), the
    bus columns filled from the measured positions / velocities as the rig does; and the run."""
    key = (name, variant)
    if key not in _RUNS:
        with warnings.catch_warnings():              # 5.4.2's boom leaves its stroke by µm: not the subject
            warnings.simplefilter("ignore", PlantLimitWarning)
            res = S.run(S.load(S.resolve(name), variant=variant), progress=False)
        lg = res.log
        N, _, J = lg.pos.shape
        x = np.zeros((N, J, len(IN_FIELDS)))
        ref = res.built.ref
        for col, src in (("pos", lg.pos_meas), ("vel", lg.vel_meas), ("pos_d", lg.pos_d), ("vel_d", lg.vel_d),
                         ("acc_d", lg.acc_d), ("jerk_d", ref.jerk), ("v_ff", lg.v_ff)):
            x[:, :, IN_FIELDS.index(col)] = src[:, 0, :]
        b = IN_FIELDS.index("bus_pos0")
        x[:, :, b:b + J] = lg.pos_meas[:, 0, None, :]
        b = IN_FIELDS.index("bus_vel0")
        x[:, :, b:b + J] = lg.vel_meas[:, 0, None, :]
        # then a stress tail, so that the comparison also covers the limiters and the fault latch:
        # the reference jumps by 50 rad (motor side) for 40 periods (voltage and reference
        # saturation, rate limits), and joint 2's acc_d reads NaN once, 10 periods before the end
        tail = np.repeat(x[-1:], 50, axis=0)
        tail[:, :, IN_FIELDS.index("pos_d")] += 50.0
        tail[40, 1, IN_FIELDS.index("acc_d")] = np.nan
        _RUNS[key] = (np.concatenate([x, tail]), res)
    return _RUNS[key]


def bank_run(res, precision: str, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    bank = ServoBank(res.built.configs, precision=precision)
    bank.reset(res.built.ref.pos[0, 0, :])
    outs, sts = [], []
    for k in range(x.shape[0]):
        o, st = bank.step(x[k])
        outs.append(o.astype(np.float64))
        sts.append(st.copy())
    return np.array(outs), np.array(sts)


def fmu_run(servos: FmuServos, pos0, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    servos.reset(pos0)
    outs, sts = [], []
    for k in range(x.shape[0]):
        o, st = servos.step(x[k])
        outs.append(o.copy())
        sts.append(st.copy())
    return np.array(outs), np.array(sts)


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def test_the_pinned_list_is_every_exportable_shipped_variant() -> None:
    found = []
    for name, path in shipped().items():
        s = S.load(path)
        if s.controller.type != "decentralized" or s.plant.type != "rigid":
            continue
        for v in [None, *tomllib.loads(path.read_text()).get("variants", {})]:
            if S.load(path, variant=v).controller.schedule == "none":   # a schedule is not one config
                found.append((name, v))
    assert sorted(found, key=str) == sorted(EXPORTABLE, key=str)


# ---- the standard tools -------------------------------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
def test_fmpy_validates_model_and_build_description(fmu_dir: Path, precision: str) -> None:
    p = fmu(fmu_dir, "thesis_5_2", "control1", precision)
    assert validate_fmu(p) == []
    md = read_model_description(p, validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation is not None and md.modelExchange is None
    assert md.defaultExperiment.stepSize == "0.01"
    # sources/buildDescription.xml: validated against fmpy's FMI 3.0 schema (which FMI 2.0.4 adopts)
    (bc,) = read_build_description(p, validate=True)
    assert bc.modelIdentifier == md.coSimulation.modelIdentifier
    with zipfile.ZipFile(p) as zf:
        names = set(zf.namelist())
    assert f"binaries/linux64/{md.coSimulation.modelIdentifier}.so" in names
    for f in ("sources/ijc_fmu_all.c", "sources/ijc_fmu2.c", "sources/joint_config.h", "sources/ijc_rt.h",
              "sources/ijc_servo.c", "sources/fmi2Functions.h", "sources/buildDescription.xml"):
        assert f in names, f


def test_variables_come_from_the_header_and_the_struct_walk(fmu_dir: Path) -> None:
    p = fmu(fmu_dir, "thesis_5_2", "control1", "double")     # 3 adaptive joints (model 1: bus)
    md = read_model_description(p)
    v = {x.name: x for x in md.modelVariables}
    hd = header_docs()
    # named exact cases
    assert v["joint1.pos"].causality == "input" and v["joint1.pos"].unit == "rad"
    assert v["joint1.pos"].description == hd.members["ijc_servo_in_t"]["pos"] == "measured motor position theta [rad]"
    assert v["joint2.v_ff"].unit == "V" and v["joint3.acc_d"].unit == "rad/s^2"
    assert v["joint1.u"].causality == "output" and v["joint1.u"].unit == "V"
    assert v["joint1.b0_est"].unit == "rad/(s V)"
    assert v["joint1.status_word"].type == "Integer"
    assert v["joint1.cfg.T"].causality == "calculatedParameter" and v["joint1.cfg.T"].start == "0.01"
    assert "design:" in v["joint1.cfg.K_P"].description and "adaptive velocity loop" in v["joint1.cfg.K_P"].description
    assert v["joint1.cfg.scheme"].type == "Enumeration"
    # a unit is the member's own: K_P's depends on the scheme ("units above"), k_tp is [-], T_P is [s]
    assert v["joint1.cfg.K_P"].unit is None and v["joint1.cfg.k_tp"].unit is None
    assert v["joint1.cfg.adaptive.J"].unit == "kg m^2" and v["joint1.cfg.adaptive.R_m"].unit == "Ohm"
    assert v["joint1.cfg.adaptive.b0_min"].unit is None          # "[coordinate unit/(s V)]": no SI unit
    fixed = {x.name: x for x in read_model_description(fmu(fmu_dir, "thesis_5_2", "fixed", "double")).modelVariables}
    assert fixed["joint1.cfg.T_P"].unit == "s" and fixed["joint1.cfg.K_A"].unit == "V s/rad"
    assert fixed["joint1.cfg.K_V"].unit is None and "omega_n" in fixed["joint1.cfg.K_V"].description
    # every output member and status bit of the header, for every joint
    bits_c = {n.name.lower() for n in St if n.value and not n.value & (n.value - 1)}
    for j in (1, 2, 3):
        assert {f"joint{j}.{f}" for f in OUT_FIELDS} <= set(v)
        assert {n[len(f"joint{j}.status."):] for n in v if n.startswith(f"joint{j}.status.")} == \
            bits_c
        # every leaf of ijc_servo_cfg_t is a read-only parameter (1-based array names)
        leaves = {re.sub(r"\[(\d+)\]", lambda m: f"[{int(m.group(1)) + 1}]", pth)
                  for pth, _ in leaf_fields(backend("double").ffi)}
        assert {n[len(f"joint{j}.cfg."):] for n in v if n.startswith(f"joint{j}.cfg.")} == leaves
        # the model-1 bus: the positions and velocities of the 3 joints
        assert {f"joint{j}.bus_pos[{i}]" for i in (1, 2, 3)} <= set(v)
    for x in md.modelVariables:
        if x.causality in ("input", "output") and x.type == "Real":
            assert x.unit is not None or "trace" in x.name, x.name


def test_fixed_gain_fmu_has_no_bus_and_no_adaptive_config(fmu_dir: Path) -> None:
    md = read_model_description(fmu(fmu_dir, "thesis_5_2", "fixed", "double"))
    names = [x.name for x in md.modelVariables]
    assert [n for n in names if n.startswith("joint1.") and ".bus_" in n] == []
    assert [n for n in names if ".cfg.adaptive." in n] == []
    assert sum(x.causality == "input" for x in md.modelVariables) == 3 * 7


# ---- bit identity with ServoBank ------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("name,variant", EXPORTABLE, ids=[f"{n}-{v or 'base'}" for n, v in EXPORTABLE])
def test_bit_identical_to_servobank(fmu_dir: Path, name: str, variant: str | None, precision: str) -> None:
    x, res = recorded(name, variant)
    o_ref, st_ref = bank_run(res, precision, x)
    servos = FmuServos(fmu(fmu_dir, name, variant, precision))
    try:
        o, st = fmu_run(servos, res.built.ref.pos[0, 0, :], x)
    finally:
        servos.close()
    assert np.array_equal(bits(o), bits(o_ref))
    assert np.array_equal(st, st_ref)
    assert np.any(o_ref[:, :, OUT_FIELDS.index("u")] != 0.0)      # the servos acted
    seen = int(np.bitwise_or.reduce(st_ref.ravel()))               # ... saturated and latched a fault
    assert seen & St.SAT_U_HI and st_ref[-1, 1] & St.FAULT_INPUT and not st_ref[-11, 1] & St.FAULT


# ---- instances ----------------------------------------------------------------------------------
def test_reset_and_reinstantiation_reproduce_the_run(fmu_dir: Path) -> None:
    x, res = recorded("thesis_5_3", "control3")
    p = fmu(fmu_dir, "thesis_5_3", "control3", "float")
    pos0 = res.built.ref.pos[0, 0, :]
    a = FmuServos(p)
    try:
        first = fmu_run(a, pos0, x)
        again = fmu_run(a, pos0, x)                        # fmi2Reset, then the same run
    finally:
        a.close()
    b = FmuServos(p)
    try:
        fresh = fmu_run(b, pos0, x)
    finally:
        b.close()
    for r in (again, fresh):
        assert np.array_equal(bits(r[0]), bits(first[0])) and np.array_equal(r[1], first[1])


def test_two_instances_stepped_alternately_equal_two_separate_runs(fmu_dir: Path) -> None:
    x, res = recorded("thesis_5_2", "control1")
    x2 = x.copy()
    x2[:, :, IN_FIELDS.index("pos_d")] += 0.05                 # the second instance tracks another path
    d = extract(fmu(fmu_dir, "thesis_5_2", "control1", "double"))  # one binary, loaded once
    pos0 = res.built.ref.pos[0, 0, :]
    try:
        sep = []
        for xx in (x, x2):
            s = FmuServos(d)
            sep.append(fmu_run(s, pos0, xx))
            s.close()
        a, b = FmuServos(d, "a"), FmuServos(d, "b")
        a.reset(pos0)
        b.reset(pos0)
        oa, ob = [], []
        for k in range(x.shape[0]):
            oa.append(a.step(x[k])[0].copy())
            ob.append(b.step(x2[k])[0].copy())
        a.close()
        b.close()
    finally:
        shutil.rmtree(d, ignore_errors=True)
    assert np.array_equal(bits(np.array(oa)), bits(sep[0][0]))
    assert np.array_equal(bits(np.array(ob)), bits(sep[1][0]))
    assert not np.array_equal(sep[0][0], sep[1][0])


def test_one_allocation_per_instance_and_no_other_heap(fmu_dir: Path) -> None:
    p = fmu(fmu_dir, "thesis_5_2", "control1", "double")
    x, res = recorded("thesis_5_2", "control1")
    log = FmuLog()
    s = FmuServos(p, callbacks=log.callbacks)
    fmu_run(s, res.built.ref.pos[0, 0, :], x[:20])
    fmu_run(s, res.built.ref.pos[0, 0, :], x[:20])            # fmi2Reset allocates nothing
    assert len(log.allocs) == 1 and log.allocs[0] > 0 and log.frees == 0
    s.close()
    assert log.frees == 1
    # the binary imports no allocator (the core and the wrapper use the environment's callbacks only)
    d = extract(p)
    try:
        so = next(Path(d, "binaries", "linux64").glob("*.so"))
        und = subprocess.run(["nm", "-D", "--undefined-only", str(so)], capture_output=True, text=True,
                             check=True).stdout
        exported = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True,
                                  check=True).stdout
    finally:
        shutil.rmtree(d, ignore_errors=True)
    imported = {ln.split()[-1].split("@")[0] for ln in und.splitlines() if ln.strip()}
    assert not imported & {"malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign"}
    # only the fmi2* entry points are visible: two FMUs (or the cffi core) in one process cannot
    # interpose each other's ijc_* functions
    names = {ln.split()[-1] for ln in exported.splitlines() if " T " in ln}
    assert names and all(n.startswith("fmi2") for n in names), sorted(names)


# ---- the communication step -----------------------------------------------------------------------
def test_step_that_is_not_a_multiple_of_T_is_refused_and_changes_nothing(fmu_dir: Path) -> None:
    p = fmu(fmu_dir, "thesis_5_2", "fixed", "double")
    x, res = recorded("thesis_5_2", "fixed")
    pos0 = res.built.ref.pos[0, 0, :]
    log = FmuLog()
    s = FmuServos(p, callbacks=log.callbacks)
    try:
        s.reset(pos0)
        s.inputs[...] = x[0]
        for h in (0.015, 0.005, 0.0, -0.01, float("nan"), 0.01 * (1 + 1e-6)):
            with pytest.raises(FMICallException, match="status 3"):
                s.fmu.doStep(0.0, h)
        assert "is not a whole multiple of the control period T = 0.01" in log.text()
        assert log.messages[-1][0] == 3 and log.messages[-1][1] == "logStatusError"
        got = [s.step(x[k])[0].copy() for k in range(5)]       # the refused calls did nothing
    finally:
        s.close()
    ref, _ = bank_run(res, "double", x[:5])
    assert np.array_equal(bits(np.array(got)), bits(ref))


def test_step_of_n_periods_holds_the_inputs(fmu_dir: Path) -> None:
    p = fmu(fmu_dir, "thesis_5_4_1", "fixed", "float")
    x, res = recorded("thesis_5_4_1", "fixed")
    pos0 = res.built.ref.pos[0, 0, :]
    held = np.repeat(x[30:31], 3, axis=0)                   # one sample held for 3 periods
    seq = np.concatenate([x[:30], held])
    ref_o, ref_st = bank_run(res, "float", seq)
    s = FmuServos(p)
    try:
        s.reset(pos0)
        for k in range(30):
            s.step(x[k])
        o, st = s.step(x[30], periods=3)                     # h = 0.03 s = 3 T
    finally:
        s.close()
    assert step_count(0.03, 0.01) == 3 and step_count(0.015, 0.01) is None
    assert np.array_equal(bits(o), bits(ref_o[-1]))
    assert np.array_equal(st, np.bitwise_or.reduce(ref_st[-3:], axis=0))


def test_nan_input_latches_the_core_fault_reported_in_status_and_log(fmu_dir: Path) -> None:
    p = fmu(fmu_dir, "thesis_5_2", "control2", "double")
    x, res = recorded("thesis_5_2", "control2")
    x = x[:40].copy()
    x[25, 1, IN_FIELDS.index("pos")] = np.nan                 # joint 2's encoder reads NaN once
    ref_o, ref_st = bank_run(res, "double", x)
    log = FmuLog()
    s = FmuServos(p, callbacks=log.callbacks)
    try:
        o, st = fmu_run(s, res.built.ref.pos[0, 0, :], x)
        after = s.step(np.full_like(s.inputs, 1e308))[0].copy()   # every joint faults: still no NaN out
    finally:
        s.close()
    assert np.array_equal(bits(o), bits(ref_o)) and np.array_equal(st, ref_st)
    assert st[25, 1] & St.FAULT_INPUT and st[25, 1] & St.FAULT and not st[24, 1] & St.FAULT
    assert st[39, 1] & St.FAULT and not st[39, 0] & St.FAULT   # latched; the other joints go on
    assert np.all(np.isfinite(o)) and np.all(np.isfinite(after))
    warn = [m for lvl, cat, m in log.messages if lvl == 1 and cat == "logFault"]
    assert warn[0].startswith("joint 2: fault latched in the communication step from t = 0.25 s")
    assert warn[1] == "joint 2: input pos = nan is not finite (input_max = 1e+07)"
    assert any(m.startswith("joint 1: input pos = 1e+308 is beyond input_max") for m in warn)


# ---- co-simulation against the project's plant ----------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name,variant,precision", [("thesis_5_3", "control1", "double"),
                                                    ("default", None, "float"),
                                                    ("thesis_5_4_2", "fixed", "float")])
def test_cosimulation_reproduces_ijc_rt_run(fmu_dir: Path, name: str, variant: str | None,
                                            precision: str) -> None:
    p = fmu(fmu_dir, name, variant, precision)

    def load():
        s = S.load(S.resolve(name), variant=variant)
        s.controller.precision = precision                   # what `ijc-rt run --precision` sets
        return s

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlantLimitWarning)
        a = S.run(load(), progress=False)
        b = S.run(load(), progress=False, servo_factory=fmu_servo_factory(p))
    for f in ("pos", "vel", "pos_meas", "u_cmd", "u_unsat", "u_applied", "pos_est", "vel_est", "ref_v", "ref_a"):
        assert np.array_equal(bits(getattr(b.log, f)), bits(getattr(a.log, f))), f
    assert np.array_equal(b.log.status, a.log.status)
    assert a.metrics == b.metrics


# ---- sources: strict C, and a rebuild by a user -----------------------------------------------------
def test_sources_compile_strictly_in_both_precisions(fmu_dir: Path, tmp_path: Path) -> None:
    for prec in PRECISIONS:
        d = tmp_path / prec
        with zipfile.ZipFile(fmu(fmu_dir, "thesis_5_2", "control1", prec)) as zf:
            zf.extractall(d)
        r = subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow",
                            "-ffp-contract=off", "-c", "-I", str(d / "sources"),
                            str(d / "sources" / "ijc_fmu_all.c"), "-o", str(d / "x.o")],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr


def test_rebuilt_from_sources_as_the_docs_say_gives_the_same_results(fmu_dir: Path, tmp_path: Path) -> None:
    p = fmu(fmu_dir, "thesis_5_4_2", "control3", "float")
    d = tmp_path / "unz"
    with zipfile.ZipFile(p) as zf:
        zf.extractall(d)
    md = read_model_description(p)
    so = d / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    so.unlink()
    text = (Path(__file__).parents[1] / "docs" / "fmu.md").read_text()
    m = re.search(r"^(cc [^\n]*ijc_fmu_all\.c[^\n]*)$", text, flags=re.M)
    assert m, "docs/fmu.md shows the rebuild command"
    cmd = m.group(1).replace("$ID", md.coSimulation.modelIdentifier)
    subprocess.run(cmd, shell=True, cwd=d, check=True)
    x, res = recorded("thesis_5_4_2", "control3")
    s = FmuServos(str(d))
    try:
        o, st = fmu_run(s, res.built.ref.pos[0, 0, :], x)
    finally:
        s.close()
    ref_o, ref_st = bank_run(res, "float", x)
    assert np.array_equal(bits(o), bits(ref_o)) and np.array_equal(st, ref_st)


# ---- the command line -------------------------------------------------------------------------------
def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ijc_rt", *args], capture_output=True, text=True)


def test_cli_exports_a_valid_fmu_and_refuses_bad_input(tmp_path: Path) -> None:
    out = tmp_path / "new" / "dir" / "servo.fmu"               # missing folders are created
    r = _cli("export-fmu", "thesis_5_4_1", "--variant", "control2", "--precision", "float", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "fmpy validation passed" in r.stderr and validate_fmu(str(out)) == []
    for args, code, msg in [(("thesis_5_9", "-o", str(tmp_path / "a.fmu")), 2, "did you mean"),
                            (("centralized_pd_gravity", "-o", str(tmp_path / "a.fmu")), 2, "centralized"),
                            (("vsa_step", "-o", str(tmp_path / "a.fmu")), 2, "rigid-arm"),
                            (("default", "-o", str(tmp_path / "a.zip")), 2, "ends in .fmu"),
                            (("default", "--variant", "nope", "-o", str(tmp_path / "a.fmu")), 2, "nope")]:
        r = _cli("export-fmu", *args)
        assert r.returncode == code, (args, r.stderr)
        assert msg in r.stderr and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "a.fmu").exists()
    assert "docs/fmu.md" in _cli("export-fmu", "--help").stdout


DRIVER = r"""
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
static int n_alloc, n_free, n_err;
static void *alloc(size_t n, size_t s) { ++n_alloc; return calloc(n, s); }
static void release(void *p) { if (p) ++n_free; free(p); }
static void logger(fmi2ComponentEnvironment e, fmi2String name, fmi2Status st, fmi2String cat, fmi2String msg, ...)
{
    va_list ap; (void)e; (void)cat;
    if (st == fmi2Error) ++n_err;
    va_start(ap, msg); printf("[%s %d] ", name, (int)st); vprintf(msg, ap); printf("\n"); va_end(ap);
}
int main(int argc, char **argv)
{
    fmi2CallbackFunctions cb = { logger, alloc, release, NULL, NULL };
    fmi2Component a, b;
    fmi2ValueReference vr_pos = 0, vr_u = 7 + NBUS_VALUE;   /* joint 1: pos, then u after its inputs */
    fmi2Real x, u = 0.0;
    int k, bad = 0;
    (void)argc;
    a = fmi2Instantiate("a", fmi2CoSimulation, argv[1], "", &cb, fmi2False, fmi2False);
    b = fmi2Instantiate("b", fmi2CoSimulation, argv[1], "", &cb, fmi2False, fmi2False);
    if (!a || !b || fmi2Instantiate("c", fmi2CoSimulation, "{wrong}", "", &cb, 0, 0) != NULL) return 2;
    fmi2SetupExperiment(a, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(a); fmi2ExitInitializationMode(a);
    fmi2EnterInitializationMode(b); fmi2ExitInitializationMode(b);
    for (k = 0; k < 200; ++k) {
        x = (k == 150) ? NAN : (k == 160 ? 1e308 : 0.001 * k);
        fmi2SetReal(a, &vr_pos, 1, &x);
        fmi2SetReal(b, &vr_pos, 1, &x);
        if (fmi2DoStep(a, 0.01 * k, 0.01, fmi2True) > fmi2Warning) return 3;
        if (fmi2DoStep(b, 0.01 * k, 0.02, fmi2True) > fmi2Warning) return 4;
        if (fmi2DoStep(a, 0.01 * k, 0.013, fmi2True) != fmi2Error) return 5;
        fmi2GetReal(a, &vr_u, 1, &u);
        if (!isfinite(u)) bad = 1;
    }
    if (fmi2Reset(a) != fmi2OK || fmi2GetReal(a, &vr_u, 1, &u) != fmi2OK || u != 0.0) return 6;
    if (fmi2SetReal(a, &vr_u, 1, &u) != fmi2Error) return 7;          /* outputs are read-only */
    x = 1.0;
    { fmi2ValueReference big = 100000u; if (fmi2GetReal(a, &big, 1, &x) != fmi2Error) return 8; }
    fmi2FreeInstance(a); fmi2FreeInstance(b);
    printf("allocs %d frees %d errors %d bad %d\n", n_alloc, n_free, n_err, bad);
    return (n_alloc == 2 && n_free == 2 && !bad) ? 0 : 9;
}
"""


@pytest.mark.parametrize("precision", PRECISIONS)
def test_wrapper_under_address_and_undefined_behaviour_sanitizers(fmu_dir: Path, tmp_path: Path,
                                                                  precision: str) -> None:
    p = fmu(fmu_dir, "thesis_5_2", "control1", precision)        # adaptive, model 1: 6 bus inputs per joint
    md = read_model_description(p)
    names = [v.name for v in md.modelVariables]
    nbus = sum(n.startswith("joint1.bus_") for n in names)
    assert names[0] == "joint1.pos" and names[7 + nbus] == "joint1.u"
    with zipfile.ZipFile(p) as zf:
        zf.extractall(tmp_path)
    src = tmp_path / "sources"
    (tmp_path / "driver.c").write_text(DRIVER.replace("NBUS_VALUE", str(nbus)))
    exe = tmp_path / "driver"
    subprocess.run(["cc", "-std=c99", "-g", "-O1", "-ffp-contract=off", "-fsanitize=address,undefined",
                    "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-I", str(src),
                    str(src / "ijc_fmu_all.c"), str(tmp_path / "driver.c"), "-o", str(exe), "-lm"], check=True)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    r = subprocess.run([str(exe), md.guid], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "allocs 2 frees 2 errors" in r.stdout
    assert "GUID {wrong} does not match" in r.stdout
    assert "[a 1] joint 1: input pos = nan is not finite" in r.stdout


def test_the_variables_docs_fmu_md_names_exist(fmu_dir: Path) -> None:
    names = {v.name for v in read_model_description(fmu(fmu_dir, "thesis_5_2", "control1", "double")).modelVariables}
    text = (Path(__file__).parents[1] / "docs" / "fmu.md").read_text()
    shown = set(re.findall(r"`(joint[N1]\.[A-Za-z0-9_.\[\]]+)`", text))
    assert len(shown) > 20
    for n in shown:
        n1 = n.replace("jointN.", "joint1.")
        if n1.endswith("[i]"):
            n1 = n1[:-3] + "[1]"
        assert n1 in names, n


def test_cli_without_the_extra_or_a_compiler_says_what_is_missing(tmp_path: Path) -> None:
    out = str(tmp_path / "a.fmu")
    r = subprocess.run([sys.executable, "-c", "import sys; sys.modules['fmpy'] = None\n"
                        "from ijc_rt.cli import main; sys.exit(main(['export-fmu', 'default', '-o', sys.argv[1]]))",
                        out], capture_output=True, text=True)
    assert r.returncode == 2 and "needs fmpy, which is not installed: pip install 'ijc_rt[fmu]'" in r.stderr
    r = subprocess.run([sys.executable, "-m", "ijc_rt", "export-fmu", "default", "-o", out], capture_output=True,
                       text=True, env=dict(os.environ, CC="/nonexistent/cc"))
    assert r.returncode == 2 and "no C compiler '/nonexistent/cc'" in r.stderr and "Traceback" not in r.stderr
    assert not os.path.exists(out) and os.listdir(tmp_path) == []     # no partial file left


def test_export_is_reproducible(tmp_path: Path) -> None:
    a, b = tmp_path / "a.fmu", tmp_path / "b.fmu"
    ra = export_fmu("thesis_5_4_2", str(a), variant="control2", precision="float")
    rb = export_fmu("thesis_5_4_2", str(b), variant="control2", precision="float")
    assert ra.guid == rb.guid and a.read_bytes() == b.read_bytes()
    rd = export_fmu("thesis_5_4_2", str(tmp_path / "d.fmu"), variant="control2", precision="double")
    assert rd.guid != ra.guid and rd.model_identifier == "ijc_thesis_5_4_2_control2_double"
