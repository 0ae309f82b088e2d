"""cffi API-mode (out-of-line) builders for the C core.

Two extension modules are built from the same ``csrc/`` sources:

* ``ijc_rt.core._core_d`` -- ``real_t = double`` (default),
* ``ijc_rt.core._core_f`` -- ``real_t = float`` (``-DIJC_REAL_FLOAT``, what a Cortex-M4F runs).

Each is a single translation unit that ``#include``\\ s the ``.c`` files, so the two
precisions never share object files.  The cdef is derived from the public
header ``csrc/ijc_rt.h`` (comments and preprocessor lines stripped, ``#define``
integer constants resolved by the compiler), so the header stays the single
source of truth.  Used by ``setup.py`` (``cffi_modules``); also runnable
directly (``python ijc_rt/core/_build.py``) for an in-place build.
"""
from __future__ import annotations

import os
import re

from cffi import FFI

HERE = os.path.dirname(os.path.abspath(__file__))
CSRC = os.path.normpath(os.path.join(HERE, os.pardir, os.pardir, "csrc"))
SOURCES = ("ijc_math.c", "ijc_sat.c", "ijc_pi.c", "ijc_svf.c", "ijc_rls.c", "ijc_adaptive.c", "ijc_servo.c", "ijc_vsa.c",
           "ijc_relay.c", "ijc_host.c")
# No fused multiply-add: the host float build must compute what the MCU computes.
# compile-time sizes used as array dimensions in the public structs
ARRAY_DIMS = ("IJC_RLS_MAX", "IJC_MAX_JOINTS")
CFLAGS = ["-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math"]


def header_cdef(real: str) -> str:
    """Turn csrc/ijc_rt.h into a cdef string for ``real_t = real``."""
    with open(os.path.join(CSRC, "ijc_rt.h"), encoding="utf-8") as fh:
        text = fh.read()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    out: list[str] = [f"typedef {real} real_t;"]
    depth_skip = 0
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("#"):
            m = re.match(r"#define\s+(IJC_[A-Z0-9_]+)\s+(0x[0-9A-Fa-f]+u?|\d+u?)\s*$", line)
            if m and m.group(1) in ARRAY_DIMS:
                # array dimensions must be literal in the cdef; the API-mode
                # build checks the struct layout, so a -D override that differs
                # fails loudly instead of corrupting memory
                out.append(f"#define {m.group(1)} {m.group(2)}")
            elif m and m.group(1) not in ("IJC_REAL_IS_FLOAT",):
                out.append(f"#define {m.group(1)} ...")
            if line.startswith("#ifdef IJC_REAL_FLOAT") or line.startswith("#ifdef __cplusplus"):
                depth_skip += 1
            elif line.startswith("#endif") and depth_skip:
                depth_skip -= 1
            continue
        if depth_skip or not line:
            continue
        if line in ("}", 'extern "C" {') or line.startswith("typedef char"):
            # the closing brace of extern "C" is skipped by the #ifdef logic
            if line == "}":
                out.append(line)
            continue
        out.append(raw)
    return "\n".join(out)


def make_ffi(module: str, real: str, defines: str) -> FFI:
    ffi = FFI()
    ffi.cdef(header_cdef(real))
    unity = defines + '#include "ijc_rt.h"\n' + "".join(f'#include "{s}"\n' for s in SOURCES)
    ffi.set_source(
        module,
        unity,
        include_dirs=[CSRC],
        extra_compile_args=CFLAGS,
        depends=[os.path.join(CSRC, f) for f in os.listdir(CSRC) if f.endswith((".c", ".h"))],
        libraries=["m"],
    )
    return ffi


ffi_double = make_ffi("ijc_rt.core._core_d", "double", "")
ffi_float = make_ffi("ijc_rt.core._core_f", "float", "#define IJC_REAL_FLOAT 1\n")

if __name__ == "__main__":  # in-place build for development
    for f in (ffi_double, ffi_float):
        f.compile(tmpdir=os.path.join(HERE, os.pardir, os.pardir), verbose=True)
