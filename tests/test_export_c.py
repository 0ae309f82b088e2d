"""``ijc-rt export-c``: the generated joint_config.h (docs/porting.md §8, "Generated joint configuration").

* every leaf of the cffi ``ijc_servo_cfg_t`` appears in each joint's initializer;
* the header compiles with the strict flags and a host C program including it validates each
  config (float and double builds) and prints it back equal, field by field, to the Python
  ServoConfig converted by the float build;
* PIL: the reference firmware built with the header (no CONFIG frame) gives commands and status
  bit-identical to the host float run of the same scenario, and a perturbed header does not;
* careless input: exit codes 1 / 2 and their messages.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ijc_rt.core.constants import RlsFact
from ijc_rt.export import c_header as E
from ijc_rt.core._lib import backend
from ijc_rt.cli import main

ROOT = Path(__file__).resolve().parents[1]
CC = shutil.which("cc") or shutil.which("gcc")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
#: header name -> (shipped scenario, variant): fixed-gain scheme 3, adaptive model 2
CASES = {"fixed": ("thesis_5_2", None), "control2": ("thesis_5_4_1", "control2")}


@pytest.fixture(scope="module")
def headers(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("export")
    out = {}
    for key, (name, v) in CASES.items():
        p = d / key / "joint_config.h"
        p.parent.mkdir()
        args = ["export-c", name, "-o", str(p), "--quiet"] + (["--variant", v] if v else [])
        assert main(args) == 0
        out[key] = p
    return out


def _initializer_paths(text: str) -> list[set[str]]:
    """Dotted member paths set in each ``[j] = { ... }`` initializer of the header."""
    body = text[text.index(f"{E.ARRAY}[IJC_JOINT_CONFIG_N] = {{"):]
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    joints: list[set[str]] = []
    stack: list[str] = []
    for line in body.splitlines():
        s = line.strip()
        if re.match(r"\[\d+\] = \{", s):
            joints.append(set())
            stack = []
            continue
        m = re.match(r"\.(\w+) = (\{)?", s)
        if m:
            if m.group(2):
                stack.append(m.group(1))
            else:
                joints[-1].add(".".join(stack + [m.group(1)]))
        elif s.startswith("}") and stack:
            stack.pop()
    return joints


@pytest.mark.parametrize("which", ["fixed", "control2"])
def test_every_cffi_field_appears(headers, which):
    leaves = {p for p, _ in E.leaf_fields(backend("float").ffi)}
    assert "adaptive.rls.lambda" in leaves and "sat_u.hi" in leaves   # the walk recurses
    joints = _initializer_paths(headers[which].read_text())
    assert len(joints) == 3
    for paths in joints:
        assert paths == leaves


def test_header_records_design_hash_and_version(headers):
    import hashlib

    from ijc_rt import __version__
    from ijc_rt.scenario import resolve

    t = headers["fixed"].read_text()
    assert hashlib.sha256(resolve("thesis_5_2").read_bytes()).hexdigest() in t
    assert f"ijc-rt {__version__}" in t and "thesis_5_2.toml" in t
    assert t.count("discrete check: PASS") == 3 and t.count("omega_n = 20 rad/s") == 3
    assert "predicted poles" in t
    ta = headers["control2"].read_text()
    assert ta.count("= IJC_SCHEME_ADAPTIVE") == 3 and "ADAPTIVE_MASK 0x7u" in ta


def test_float_literals_round_trip():
    for v in (0.01, 1.0, 10.0, 1e7, -150.0, 2.0**-140, 3.4e38, 0.1, 1 / 3):
        f = float(np.float32(v))
        s = E.c_float(f)
        assert s.endswith("f") and float(np.float32(s[:-1])) == f
        assert re.fullmatch(r"-?[0-9.]+(e[-+][0-9]+)?f", s) and ("." in s or "e" in s)
    with pytest.raises(E.NotExportable, match="K_P"):
        E.c_float(float("inf"), "K_P")


def _printer(header: Path) -> str:
    lines = [f'#include "{header.name}"', "#include <stdio.h>", "int main(void)", "{", "    unsigned j;",
             "    for (j = 0; j < IJC_JOINT_CONFIG_N; ++j) {",
             f"        const ijc_servo_cfg_t *c = &{E.ARRAY}[j];",
             '        printf("validate %u %d\\n", j, (int)ijc_servo_validate(c));']
    for path, t in E.leaf_fields(backend("float").ffi):
        if t.kind == "primitive" and t.cname in ("float", "double"):
            lines.append(f'        printf("%u {path} %a\\n", j, (double)c->{path});')
        else:
            lines.append(f'        printf("%u {path} %ld\\n", j, (long)c->{path});')
    lines += ["    }", "    return 0;", "}", ""]
    return "\n".join(lines)


@pytest.mark.skipif(CC is None, reason="no host C compiler")
@pytest.mark.parametrize("which", ["fixed", "control2"])
@pytest.mark.parametrize("precision", ["float", "double"])
def test_header_compiles_strict_and_prints_back(headers, which, precision, tmp_path):
    h = headers[which]
    src = tmp_path / "print_cfg.c"
    src.write_text(_printer(h))
    exe = tmp_path / "print_cfg"
    flags = STRICT + (["-DIJC_REAL_FLOAT"] if precision == "float" else [])
    cmd = [CC, *flags, "-I", str(h.parent), "-I", str(ROOT / "csrc"), str(src),
           *map(str, sorted((ROOT / "csrc").glob("*.c"))), "-lm", "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    from ijc_rt import scenario as S

    sc = S.load(S.resolve(CASES[which][0]), variant=CASES[which][1])
    joints = E.joints_of(sc)
    fb, db = backend("float"), backend("double")
    want = [E.cfg_values(fb, je.config.to_c(fb)[0]) for je in joints]
    wantd = [E.cfg_values(db, je.config.to_c(db)[0]) for je in joints]
    got: list[dict[str, float]] = [{} for _ in joints]
    for ln in out:
        a, b, c = ln.split(" ")
        if a == "validate":
            assert c == "0", f"joint {b}: ijc_servo_validate -> {c} in the {precision} build"
            continue
        got[int(a)][b] = float.fromhex(c) if "0x" in c else float(int(c))
    for j in range(len(joints)):
        assert set(got[j]) == set(want[j])
        for k, v in want[j].items():
            assert got[j][k] == float(v), (j, k, got[j][k], v)
            if k == "adaptive.rls.fact":
                # 'auto' is each build's own default; the header is the float build's config: U-D
                assert got[j][k] == float(int(RlsFact.ud)) != float(wantd[j][k])
            elif joints[j].config.scheme == "adaptive" or not k.startswith("adaptive."):
                # = the double config rounded to float (the unused adaptive block of a fixed-gain
                # servo holds the C defaults, computed in each build's own precision)
                assert got[j][k] == float(np.float32(wantd[j][k])), (j, k)


# ---- careless input --------------------------------------------------------------------------------
def test_unknown_scenario_and_bad_output(tmp_path, capsys):
    assert main(["export-c", "no_such_scenario", "-o", str(tmp_path / "a.h")]) == 2
    assert "no such file and no shipped scenario" in capsys.readouterr().err
    assert main(["export-c", "thesis_5_2", "-o", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    (tmp_path / "file").write_text("x")
    assert main(["export-c", "thesis_5_2", "-o", str(tmp_path / "file" / "a.h")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert not (tmp_path / "a.h").exists()


@pytest.mark.parametrize("name, why", [("centralized_pd_gravity", "centralized"),
                                       ("centralized_op_space_pd", "centralized"),
                                       ("sea_stanford", "soft-joint"),
                                       ("gain_schedule", "the gains change at run time")])
def test_not_exportable(name, why, tmp_path, capsys):
    assert main(["export-c", name, "-o", str(tmp_path / "a.h")]) == 2
    assert why in capsys.readouterr().err
    assert not (tmp_path / "a.h").exists()


def test_failed_check_refused_unless_forced(tmp_path, capsys):
    src = (ROOT / "firmware_sim" / "scenarios" / "thesis_5_2.toml").read_text()
    fast = re.sub(r"(?m)^omega_n = 20\.0.*$", "omega_n = 120.0", src)
    assert fast != src
    f = tmp_path / "fast.toml"
    f.write_text(fast)
    h = tmp_path / "a.h"
    assert main(["export-c", str(f), "-o", str(h)]) == 1
    err = capsys.readouterr().err
    assert "UNSTABLE" in err and "joint 1" in err and "--force" in err
    assert not h.exists()
    assert main(["export-c", str(f), "-o", str(h), "--force", "--quiet"]) == 0
    t = h.read_text()
    assert "exported with --force" in t and "discrete check: FAIL" in t


def test_config_the_core_rejects_names_joint_and_field(monkeypatch):
    from ijc_rt import scenario as S
    from ijc_rt.core.errors import IjcConfigError

    je = E.joints_of(S.load(S.resolve("thesis_5_2")))[1]
    je.config = je.config.replace(safe_mode="value", safe_value=1e3)     # outside sat_u (+-150 V)
    with pytest.raises(IjcConfigError, match="joint 2.*safe_value"):
        E.validated_float_cfg(je)


# ---- PIL: the header is what runs --------------------------------------------------------------------
def _pil_or_skip():
    from ijc_rt import pil

    if not pil.toolchain_available():
        subprocess.run(["make", "-C", str(ROOT), "-s", "cross-toolchain"], capture_output=True)
    if not pil.toolchain_available():
        pytest.skip("arm-none-eabi-gcc / qemu-system-arm not installable here")
    pil.ensure_built()
    return pil


def _firmware(header: Path, tmp: Path) -> Path:
    r = subprocess.run(["make", "-C", str(ROOT), "-s", "cross-export-fw", f"XEXPORT={tmp}",
                        f"EXPORT_H={header}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "warning" not in (r.stdout + r.stderr).lower()
    return tmp / "fw_semihost.elf"


def _run(which, factory=None):
    from ijc_rt import scenario as S

    sc = S.load(S.resolve(CASES[which][0]), variant=CASES[which][1])
    sc.controller.precision = "float"
    return S.run(sc, progress=False, servo_factory=factory).log


@pytest.mark.parametrize("which", ["fixed", "control2"])
def test_pil_exported_header_bit_identical_to_host_float(headers, which, tmp_path):
    pil = _pil_or_skip()
    elf = _firmware(headers[which], tmp_path)
    host = _run(which)

    def factory(cfgs):
        return pil.PilServoBank(cfgs, elf=str(elf), preconfigured=True)

    tgt = _run(which, factory)
    assert host.u_cmd.shape[0] >= 60
    np.testing.assert_array_equal(tgt.u_cmd.astype(np.float32).view(np.uint32),
                                  host.u_cmd.astype(np.float32).view(np.uint32))
    np.testing.assert_array_equal(tgt.status, host.status)
    np.testing.assert_array_equal(tgt.pos, host.pos)          # hence the same inputs at every step
    assert np.any(host.u_cmd != 0)
    assert pil.live_emulators() == []


def test_pil_perturbed_header_differs(headers, tmp_path):
    """The control: a header whose joint-1 K_A is one ulp off gives other commands (so the
    identity above is the header's doing, not a CONFIG sent by the host)."""
    pil = _pil_or_skip()
    t = headers["fixed"].read_text()
    m = re.search(r"\.K_A = ([0-9.e+-]+)f", t)
    assert m
    bumped = float(np.nextafter(np.float32(m.group(1)), np.float32(1)))
    h = tmp_path / "joint_config.h"
    h.write_text(t[:m.start(1)] + E.c_float(bumped)[:-1] + t[m.end(1):])
    elf = _firmware(h, tmp_path)
    host = _run("fixed")
    tgt = _run("fixed", lambda cfgs: pil.PilServoBank(cfgs, elf=str(elf), preconfigured=True))
    assert not np.array_equal(tgt.u_cmd[:, 0, 0], host.u_cmd[:, 0, 0])
    np.testing.assert_array_equal(tgt.u_cmd[:, 0, 1:], host.u_cmd[:, 0, 1:])   # joints 2, 3 untouched


def test_pil_preconfigured_refuses_plain_firmware():
    pil = _pil_or_skip()
    from ijc_rt.core.config import ServoConfig

    with pytest.raises(pil.PilError, match="configured joints 0x0 at boot"):
        pil.PilServoBank([ServoConfig()], preconfigured=True)
    assert pil.live_emulators() == []
