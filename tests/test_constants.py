"""The C header is the one source of truth for every constant Python uses.

Independent of the cffi module: the header text itself is parsed here, so a constant that the
binding maps wrongly, or one that the header adds and Python forgets, fails.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from ijc_rt import IjcConfigError, backend
from ijc_rt.core import constants as K
from ijc_rt.core._lib import backend
from ijc_rt.core.errors import ERRORS, IjcConfigError, REQUIREMENTS
from ijc_rt.core.servo import IN, IN_FIELDS, OUT, OUT_FIELDS

HEADER = Path(__file__).resolve().parents[1] / "csrc" / "ijc_rt.h"


def header_constants() -> dict[str, int]:
    """Every IJC_* integer constant of the header: #defines and enumerators, by regex."""
    text = re.sub(r"/\*.*?\*/", "", HEADER.read_text(), flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    out: dict[str, int] = {}
    for name, val in re.findall(r"#define\s+(IJC_[A-Z0-9_]+)\s+(0x[0-9A-Fa-f]+|\d+)u?\s*$", text, flags=re.M):
        out[name] = int(val, 0)
    for body in re.findall(r"typedef\s+enum\s*\{(.*?)\}", text, flags=re.S):
        for name, val in re.findall(r"(IJC_[A-Z0-9_]+)\s*=\s*(0x[0-9A-Fa-f]+|\d+)", body):
            out[name] = int(val, 0)
    return out


def test_every_header_constant_is_compiled_with_its_header_value():
    hdr = header_constants()
    lib = backend("double").lib
    # IJC_REAL_IS_FLOAT is the precision switch, not an API constant (the cdef leaves it out)
    hdr.pop("IJC_REAL_IS_FLOAT", None)
    missing = [n for n in hdr if not hasattr(lib, n)]
    assert not missing, f"header constants absent from the cffi module: {missing}"
    wrong = {n: (v, int(getattr(lib, n))) for n, v in hdr.items() if int(getattr(lib, n)) != v}
    assert not wrong, wrong


def test_every_header_constant_is_mapped_to_a_python_name():
    hdr = header_constants()
    covered: set[str] = set(K.SIZES) | {"IJC_REAL_IS_FLOAT"}
    lib = backend("double").lib
    families = {
        K.Scheme: ("IJC_SCHEME_", "IJC_REG_"), K.Disc: ("IJC_DISC_",), K.AntiWindup: ("IJC_AW_",),
        K.SvfDisc: ("IJC_SVF_TUSTIN", "IJC_SVF_ZOH"), K.SvfInput: ("IJC_SVF_POSITION", "IJC_SVF_VELOCITY"),
        K.VelSource: ("IJC_VEL_",), K.FFMode: ("IJC_FF_",), K.SafeMode: ("IJC_SAFE_",),
        K.RlsForm: ("IJC_RLS_APRIORI", "IJC_RLS_EXACT"), K.RlsBound: ("IJC_RLS_BOUND_",),
        K.AdModel: ("IJC_AD_MODEL",), K.AdInit: ("IJC_AD_INIT_",), K.St: ("IJC_ST_",),
        K.SatFlag: ("IJC_SAT_HI", "IJC_SAT_LO", "IJC_SAT_RATE", "IJC_SAT_FAULT"),
        K.RlsFlag: ("IJC_RLS_UPDATED", "IJC_RLS_DEADZONE", "IJC_RLS_REJECTED", "IJC_RLS_PROJECTED",
                    "IJC_RLS_COV_RESET", "IJC_RLS_NOT_PD"),
        K.AdFlag: ("IJC_AD_LEARNING", "IJC_AD_OPEN"), K.Err: ("IJC_OK", "IJC_E_"),
        K.VsaLaw: ("IJC_VSA_LAW_",), K.VsaCmd: ("IJC_VSA_CMD_",), K.RelayFlag: ("IJC_RELAY_",),
        K.VsaFlag: ("IJC_VSA_LO", "IJC_VSA_HI", "IJC_VSA_FAULT"),
    }
    for cls, prefixes in families.items():
        values = {int(m) for m in cls.__members__.values()}
        for n in hdr:
            if n.startswith(prefixes):
                assert int(getattr(lib, n)) in values, f"{n} not in {cls.__name__}"
                covered.add(n)
    unmapped = sorted(set(hdr) - covered)
    assert not unmapped, f"header constants with no Python name: {unmapped}"


def test_float_and_double_builds_agree_on_every_constant():
    d, f = backend("double").lib, backend("float").lib
    names = [n for n in dir(d) if n.startswith("IJC_")]
    assert names == [n for n in dir(f) if n.startswith("IJC_")]
    assert all(int(getattr(d, n)) == int(getattr(f, n)) for n in names)


def test_error_table_names_every_ijc_err_code_and_nothing_else():
    hdr = {n[len("IJC_E_"):]: v for n, v in header_constants().items() if n.startswith("IJC_E_")}
    assert set(REQUIREMENTS) == set(hdr)
    assert set(ERRORS) == set(hdr.values())
    assert {int(K.Err[name]) for name in hdr} == set(hdr.values())


def test_status_masks_cover_their_bits():
    sat = K.St.SAT_V_HI | K.St.SAT_V_LO | K.St.SAT_A_HI | K.St.SAT_A_LO | K.St.SAT_U_HI | K.St.SAT_U_LO | K.St.RATE
    assert int(K.St.SAT_ANY) == int(sat)
    ad = K.St.AD_LEARN | K.St.AD_PROJ | K.St.AD_COV | K.St.AD_DEADZONE | K.St.AD_REJECT
    assert int(K.St.AD_ANY) == int(ad)
    assert int(K.St.FAULT_ANY) == int(K.St.FAULT_INPUT | K.St.FAULT_NUMERIC | K.St.FAULT_CONFIG | K.St.FAULT)


def test_column_tables_match_the_compiled_structs():
    ffi = backend("double").ffi
    assert ffi.sizeof("ijc_servo_in_t") == len(IN_FIELDS) * ffi.sizeof("real_t")
    assert ffi.sizeof("ijc_servo_out_t") == len(OUT_FIELDS) * ffi.sizeof("real_t")
    assert IN.pos == 0 and OUT.u == 0 and IN.bus_vel0 == 7 + K.MAX_JOINTS


@pytest.mark.parametrize("value, expected", [("tustin", 0), ("TUSTIN", 0), (" backward-euler", 1),
                                             (1, 1), (K.Disc.backward_euler, 1)])
def test_enum_value_accepts_names_numbers_and_members(value, expected):
    assert K.enum_value(K.Disc, value, "disc") == expected == int(K.Disc(expected))


@pytest.mark.parametrize("value", ["tustn", 7, True, None, 1.0, K.SvfDisc.zoh])
def test_enum_value_refuses_and_names_the_field(value):
    with pytest.raises(IjcConfigError, match=r"invalid disc = .*must be one of \['backward_euler', 'tustin'\]"):
        K.enum_value(K.Disc, value, "disc")


def test_rig_servo_interface_matches_the_c_columns():
    """The rig (simulated world) names the servo columns it drives; they equal the binding's."""
    from firmware_sim.rig import RIG_IN, RIG_OUT

    assert RIG_IN == IN_FIELDS[:len(RIG_IN)] and IN_FIELDS[len(RIG_IN)] == "bus_pos0"
    assert RIG_OUT == OUT_FIELDS[:len(RIG_OUT)]


# --------------------------------------------------------------------------
# the error-code table equals the header's ijc_err_t enum (parsed here)
# --------------------------------------------------------------------------
def header_codes() -> dict[str, int]:
    with open(HEADER, encoding="utf-8") as fh:
        text = fh.read()
    body = text[text.index("typedef enum {\n    IJC_OK"):]
    body = body[: body.index("} ijc_err_t;")]
    codes = {m.group(1): int(m.group(2)) for m in re.finditer(r"(IJC_[A-Z0-9_]+)\s*=\s*(\d+)", body)}
    # block-local codes outside the enum (the VSA block: #define IJC_E_VSA_* 2xx)
    codes.update({m.group(1): int(m.group(2))
                  for m in re.finditer(r"#define\s+(IJC_E_[A-Z0-9_]+)\s+(\d+)", text)})
    return codes


def test_error_table_mirrors_header():
    codes = header_codes()
    assert codes["IJC_OK"] == 0
    c_codes = {v for k, v in codes.items() if k != "IJC_OK"}
    assert c_codes == set(ERRORS), (sorted(c_codes ^ set(ERRORS)))
    assert len(codes) == len(set(codes.values())), "duplicate ijc_err_t values"
