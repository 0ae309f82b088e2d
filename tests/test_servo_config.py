"""ServoConfig validation: every ijc_err_t code is reachable from Python and reported clearly.

For each code: the IjcConfigError carries ``code`` (the C ijc_err_t value),
``field`` (the configuration field at fault) and ``value`` (what was given),
and its message names the field and quotes the value.  Codes the Python
front end pre-empts (unknown enum strings, reported with code 0) are also
driven through the C validator directly with an out-of-range enum written
into the cdata struct, so the C code -> field mapping is checked for them too.
The single blocks' codes are tested with each block (test_pi.py,
test_saturation.py, test_svf.py); ``test_every_code_reached`` counts them all.
"""
from __future__ import annotations

import math

import pytest

import ijc_rt as ij
from ijc_rt import (IjcConfigError, Limit, PI, SVFConfig, Saturation, ServoBank, ServoConfig,
                    StateVariableFilter, backend)
from ijc_rt.core.errors import ERRORS, raise_for_code

from helpers import PRECISIONS, check_error

NAN, INF = math.nan, math.inf


def test_null_pointer_code():
    be = backend()
    code = int(be.lib.ijc_servo_validate(be.ffi.NULL))
    assert code == 1
    with pytest.raises(IjcConfigError) as ei:
        raise_for_code(code, {}, "ServoConfig")
    assert ei.value.code == 1 and ei.value.field == "pointer"
    for fn in ("ijc_sat_validate", "ijc_pi_validate", "ijc_svf_validate"):
        assert int(getattr(be.lib, fn)(be.ffi.NULL)) == 1


def test_valid_defaults_pass():
    for p in PRECISIONS:
        cfg = ServoConfig()
        assert cfg.validate(p) is cfg
        for scheme in ("scheme1", "scheme2", "scheme3", "pi", "pid", "pidd2"):
            ServoConfig(scheme=scheme).validate(p)


SERVO_CASES = [
    # (kwargs, code, field, value)
    (dict(T=-0.01), 2, "T", -0.01),
    (dict(T=0.0), 2, "T", 0.0),
    (dict(T=NAN), 2, "T", NAN),
    (dict(k_tp=0.0), 41, "k_tp", 0.0),
    (dict(k_tv=-1.0), 42, "k_tv", -1.0),
    (dict(scheme="scheme3", k_ta=0.0), 43, "k_ta", 0.0),
    (dict(K_P=0.0), 44, "K_P", 0.0),
    (dict(K_P=NAN), 44, "K_P", NAN),
    (dict(K_P=INF), 44, "K_P", INF),
    (dict(scheme="scheme1", T_P=0.0), 45, "T_P", 0.0),
    (dict(scheme="pi", T_P=-2.0), 45, "T_P", -2.0),
    (dict(K_V=0.0), 46, "K_V", 0.0),
    (dict(scheme="pid", K_V=-3.0), 46, "K_V", -3.0),
    (dict(T_V=-0.1), 47, "T_V", -0.1),
    (dict(scheme="scheme3", K_A=0.0), 48, "K_A", 0.0),
    (dict(scheme="pidd2", T_A=-0.5), 49, "T_A", -0.5),
    (dict(aw="backcalc", Tt=0.005), 24, "Tt", 0.005),
    (dict(aw="backcalc", Tt=NAN), 24, "Tt", NAN),
    (dict(ff_mode="decentralized", ff_k_m=0.0), 51, "ff_k_m", 0.0),
    (dict(scheme="scheme1", ff_mode="decentralized", ff_T_m=-0.1), 52, "ff_T_m", -0.1),
    (dict(safe_mode="value", safe_value=20.0), 61, "safe_value", 20.0),
    (dict(safe_mode="value", safe_value=-20.0), 61, "safe_value", -20.0),     # below sat_u.lo (a mutant survived)
    (dict(safe_mode="value", safe_value=NAN), 61, "safe_value", NAN),
    (dict(input_max=0.0), 54, "input_max", 0.0),
    (dict(input_max=INF), 54, "input_max", INF),
    (dict(scheme="scheme1", sat_v=Limit(-1, 1)), 56, "sat_v", Limit(-1, 1)),
    (dict(scheme="pidd2", sat_v=Limit(-1, 1)), 56, "sat_v", Limit(-1, 1)),
    (dict(scheme="scheme2", sat_a=Limit(-1, 1)), 57, "sat_a", Limit(-1, 1)),
    (dict(sat_v=Limit(1, -1)), 58, "sat_v", Limit(1, -1)),
    (dict(sat_v=Limit(-1, 1, rate=-5)), 58, "sat_v", Limit(-1, 1, rate=-5)),
    (dict(scheme="scheme3", sat_a=Limit(0, 0)), 59, "sat_a", Limit(0, 0)),
    (dict(sat_u=Limit(1, -1)), 60, "sat_u", Limit(1, -1)),
    (dict(sat_u=Limit(-1, INF)), 60, "sat_u", Limit(-1, INF)),
    (dict(sat_u=Limit(-1, 1, rate=NAN)), 60, "sat_u", None),   # NaN != NaN: value checked below
    (dict(svf=SVFConfig(wn=0.0)), 30, "svf.wn", 0.0),
    (dict(svf=SVFConfig(wn=400.0)), 30, "svf.wn", 400.0),          # wn T = 4 >= pi
    (dict(T=0.001, svf=SVFConfig(wn=3200.0)), 30, "svf.wn", 3200.0),
    (dict(svf=SVFConfig(zeta=0.0)), 31, "svf.zeta", 0.0),
    (dict(svf=SVFConfig(zeta=NAN)), 31, "svf.zeta", NAN),
]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("kw,code,field,value", SERVO_CASES,
                         ids=[f"{c[2]}-{c[1]}-{i}" for i, c in enumerate(SERVO_CASES)])
def test_servo_config_codes(kw, code, field, value, precision):
    cfg = ServoConfig(**kw)
    with pytest.raises(IjcConfigError) as ei:
        cfg.validate(precision)
    check_error(ei.value, code, field, value, check_value=value is not None)
    # the same error from the batch servo constructor
    with pytest.raises(IjcConfigError) as ei2:
        ServoBank(cfg, n=2, precision=precision)
    assert ei2.value.code == code and ei2.value.field == field
    assert str(ei2.value).startswith("servo 0:")


def test_unused_fields_are_not_validated():
    # fields a scheme does not use are ignored
    ServoConfig(scheme="scheme1", k_tv=0.0, K_V=0.0, T_V=-1.0, k_ta=0.0, K_A=0.0).validate()
    ServoConfig(scheme="scheme2", T_P=0.0, K_A=0.0, T_A=-1.0).validate()
    ServoConfig(ff_mode="none", ff_k_m=0.0, ff_T_m=-1.0).validate()
    ServoConfig(scheme="scheme2", ff_mode="decentralized", ff_T_m=-1.0).validate()
    ServoConfig(aw="clamp", Tt=0.0).validate()
    ServoConfig(safe_mode="zero", safe_value=NAN).validate()
    ServoConfig(sat_u=None, safe_mode="value", safe_value=1e3).validate()


def test_boundary_values_accepted():
    ServoConfig(aw="backcalc", Tt=0.01, T=0.01).validate()      # Tt == T
    ServoConfig(safe_mode="value", safe_value=10.0).validate()        # == sat_u.hi
    ServoConfig(T_V=0.0).validate()                              # P velocity loop
    ServoConfig(svf=SVFConfig(wn=314.0)).validate()              # wn T = 3.14 < pi


PY_CASES = [
    (dict(scheme="scheme4"), "scheme", "scheme4"),
    (dict(scheme=4), "scheme", 4),
    (dict(disc="forward_euler"), "disc", "forward_euler"),
    (dict(aw="magic"), "aw", "magic"),
    (dict(ff_mode="full"), "ff_mode", "full"),
    (dict(safe_mode="explode"), "safe_mode", "explode"),
    (dict(vel_source="encoder"), "vel_source", "encoder"),
    (dict(svf=SVFConfig(disc="euler")), "svf.disc", "euler"),
    (dict(svf=SVFConfig(input="torque")), "svf.input", "torque"),
    (dict(K_P="fast"), "K_P", "fast"),
]


@pytest.mark.parametrize("kw,field,value", PY_CASES, ids=[c[1] for c in PY_CASES])
def test_python_side_errors(kw, field, value):
    with pytest.raises(IjcConfigError) as ei:
        ServoConfig(**kw).validate()
    check_error(ei.value, 0, field, value)


# the enum codes the Python front end pre-empts, straight from the C validator
C_ENUM_CASES = [
    ("scheme", 99, 40, "scheme"),
    ("disc", 7, 22, "disc"),
    ("aw", 7, 23, "aw"),
    ("ff_mode", 7, 50, "ff_mode"),
    ("safe_mode", 7, 53, "safe_mode"),
    ("vel_source", 7, 55, "vel_source"),
    ("svf.disc", 7, 32, "svf.disc"),
    ("svf.input", 7, 33, "svf.input"),
]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("member,bad,code,field", C_ENUM_CASES, ids=[c[0] for c in C_ENUM_CASES])
def test_c_enum_codes(member, bad, code, field, precision):
    be = backend(precision)
    cfg = ServoConfig()
    c = cfg.to_c(be)
    assert int(be.lib.ijc_servo_validate(c)) == 0
    if "." in member:
        setattr(c.svf, member.split(".")[1], bad)
    else:
        setattr(c, member, bad)
    got = int(be.lib.ijc_servo_validate(c))
    assert got == code
    with pytest.raises(IjcConfigError) as ei:
        raise_for_code(got, cfg.values(), "ServoConfig")
    # value quoted is the configured (Python) value of that field
    check_error(ei.value, code, field, check_value=False)
    s = be.ffi.new("ijc_servo_t *")
    assert int(be.lib.ijc_servo_init(s, c)) == code
    assert not s.ok


def test_every_code_reached():
    """Meta-check: the cases above (plus NULL) cover every ijc_err_t code of the
    blocks and of the joint servo (codes < 70; 70-99 belong to the RLS / adaptive
    loop, tested with those modules)."""
    reached = {1}
    reached |= {c[1] for c in SERVO_CASES}
    reached |= {c[2] for c in C_ENUM_CASES}
    reached |= {20, 21, 2, 24, 25}           # test_pi_codes
    reached |= {10, 11}                       # test_saturation_codes
    reached |= {30, 31}                       # test_svf_codes
    reached |= {62}                           # IJC_E_GAINS: tests/test_gain_schedule.py
    missing = {c for c in ERRORS if c < 70} - reached
    assert not missing, f"ijc_err_t codes never exercised: {sorted(missing)}"


@pytest.mark.parametrize("kw, field", [
    (dict(K_P=10**400), "K_P"), (dict(T="abc"), "T"), (dict(T=None), "T"), (dict(K_P=True), "K_P"),
    (dict(sat_u=5.0), "sat_u"), (dict(sat_u=Limit("a", 1)), "sat_u.lo"), (dict(sat_v=(1, 2)), "sat_v"),
    (dict(sat_u=Limit(-1, 10**400)), "sat_u.hi"), (dict(svf=3), "svf"), (dict(svf=SVFConfig(wn="x")), "svf.wn"),
    (dict(adaptive=1.0, scheme="adaptive"), "adaptive"), (dict(disc="tustn"), "disc"),
])
def test_careless_values_name_the_field(kw, field):
    with pytest.raises(IjcConfigError) as ei:
        ServoConfig(**kw).validate()
    assert ei.value.field == field
    assert len(str(ei.value)) < 200          # a 400-digit integer is not echoed back


@pytest.mark.parametrize("make, field", [
    (lambda: PI(10**400), "K"), (lambda: PI(1.0, limits=5), "limits"), (lambda: PI(1.0, T=None), "T"),
    (lambda: Saturation(0, "1"), "hi"), (lambda: StateVariableFilter(None), "svf.wn"),
])
def test_block_constructors_name_the_field(make, field):
    with pytest.raises(IjcConfigError) as ei:
        make()
    assert ei.value.field == field


# --------------------------------------------------------------------------
# regressions found by an independent review (each failed before its fix)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision,cfg", [
    ("double", dict(scheme="scheme2", K_V=1e300, T_V=1e10)),
    ("double", dict(scheme="scheme2", ff_mode="decentralized", ff_k_m=1e-300, K_V=1e-10)),
    ("float", dict(scheme="scheme2", K_V=1e20, T_V=1e20)),
    ("float", dict(scheme="pidd2", K_V=1e20, K_P=1e20)),
])
def test_gain_products_that_overflow_are_rejected_not_faulting_every_step(precision, cfg):
    with pytest.raises(ij.IjcConfigError) as ei:
        ij.ServoConfig(**cfg).validate(precision)
    assert ei.value.code == 97
    with pytest.raises(ij.IjcConfigError):
        ij.ServoBank(ij.ServoConfig(**cfg), precision=precision)
