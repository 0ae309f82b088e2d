"""``ijc-rt design``: gains for a drive and the discrete-time check.

Defaults are the scenario files' (:mod:`ijc_rt.design.defaults`): zeta, the SVF damping and
natural frequency ``min(10 omega_n, 0.8 pi / T)``, scheme 3's X_R from ``--accel-gain``, the
least damping.  Every number is checked by argparse against its domain (exit 2 naming the option).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Callable

import numpy as np

from ..design import defaults as D


def number(lo: float | None, hi: float | None, lo_open: bool = True, hi_open: bool = False) -> Callable[[str], float]:
    """An argparse ``type``: a finite float in the interval (argparse names the option on failure)."""
    iv = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"

    def conv(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{text!r} must be finite, in {iv}")
        if (lo is not None and (x <= lo if lo_open else x < lo)) or \
                (hi is not None and (x >= hi if hi_open else x > hi)):
            raise argparse.ArgumentTypeError(f"{text!r} must be in {iv}")
        return x
    conv.__name__ = "number"
    return conv


def _maker(a: argparse.Namespace, drv: object, x_r_ratio: float | None) -> Callable[[float, float], object]:
    """``(omega_n, svf_zeta) -> ServoConfig`` of this design with the two changed (X_R / omega_n^2 kept)."""
    from ..core.config import SVFConfig
    from ..design.gains import design

    def make(w: float, z: float) -> object:
        xr = w * w * x_r_ratio if x_r_ratio is not None else None
        wf = a.svf_wn if a.svf_wn is not None else D.svf_wn(w, a.T)
        return design(a.scheme, drv, w, a.zeta, X_R=xr, cancel=a.cancel).servo_config(  # type: ignore[arg-type]
            T=a.T, sat_u=None, svf=SVFConfig(wn=wf, zeta=z), vel_source="tach" if a.tach else "svf")
    return make


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt design`` with the parsed arguments ``a``; return the exit status."""
    from ..core.config import SVFConfig
    from ..design.gains import Drive, design, predict
    from ..design.remedy import suggest
    from ..design.sampled import check, max_omega_n

    err = _scheme_option_error(a)
    if err:
        print(f"ijc-rt design: error: {err}", file=sys.stderr)
        return 2
    drv = Drive(a.k_m, a.T_m)
    X_R = None
    if a.scheme == "scheme3":
        X_R = a.X_R if a.X_R is not None else D.x_r(a.omega_n, drv.k_m, a.accel_gain)
    g = design(a.scheme, drv, a.omega_n, a.zeta, X_R=X_R, cancel=a.cancel)
    p = predict(g)
    svf_wn = a.svf_wn if a.svf_wn is not None else D.svf_wn(a.omega_n, a.T)
    cfg = g.servo_config(T=a.T, sat_u=None, svf=SVFConfig(wn=svf_wn, zeta=a.svf_zeta),
                         vel_source="tach" if a.tach else "svf")
    v = check(cfg, drv.k_m, drv.T_m, delay=a.delay, min_damping=a.min_damping, on_fail="ignore")
    make = _maker(a, drv, g.X_R / a.omega_n ** 2 if g.scheme == "scheme3" else None)

    def mk(w: float) -> object:
        return make(w, a.svf_zeta)

    fix = "" if v.ok else suggest(make, a.omega_n, a.svf_zeta, drv.k_m, drv.T_m, a.delay, a.min_damping,
                                  "--svf-zeta", "--omega-n")
    out = {"gains": g.as_dict(), "equivalent": g.equivalent_coefficients(), "poles": [[z.real, z.imag] for z in p.poles], "bandwidth": p.bandwidth,
           "ref_to_pos": [p.ref_to_pos[0].tolist(), p.ref_to_pos[1].tolist()],
           "dist_to_pos": [p.dist_to_pos[0].tolist(), p.dist_to_pos[1].tolist()],
           "svf": {"wn": svf_wn, "zeta": a.svf_zeta},
           "sampled": {"T": a.T, "ok": v.ok, "stable": v.stable, "spectral_radius": v.spectral_radius,
                       "least_damping": v.min_damping, "message": v.message, "to_pass": fix},
           "max_omega_n_stable": max_omega_n(mk, drv.k_m, drv.T_m, a.delay),
           "max_omega_n_damped": max_omega_n(mk, drv.k_m, drv.T_m, a.delay, min_damping=a.min_damping)}
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        for k, val in g.as_dict().items():
            if val:
                print(f"{k:>10} = {val}")
        print(f"{'poles':>10} = {np.round(p.poles, 4).tolist()}")
        eq = g.equivalent_coefficients()
        print(f"{'equivalent':>10} = Ki/s + Kp + Kd s + Kdd s^2 with "
              + ", ".join(f"{k} = {v:.6g}" for k, v in eq.items()))
        print(f"{'bandwidth':>10} = {p.bandwidth:.4g} rad/s")
        print(f"{'svf':>10} = wn {svf_wn:.4g} rad/s, zeta {a.svf_zeta:g}")
        print(f"   sampled: {v.message}")
        if not v.ok:
            print(f"   to pass: {fix or 'neither a larger --svf-zeta nor a lower --omega-n passes'}")
        print(f"   largest omega_n at T = {a.T} s: {out['max_omega_n_stable']:.4g} rad/s stable, "
              f"{out['max_omega_n_damped']:.4g} rad/s with damping >= {a.min_damping} "
              f"(SVF damping {a.svf_zeta:g})")
    return 0 if v.ok else 1


def _scheme_option_error(a: argparse.Namespace) -> str | None:
    """Why the scheme-3 options do not fit (None when they do); fills their defaults."""
    if a.scheme != "scheme3":
        for opt, val in (("--X-R", a.X_R), ("--accel-gain", a.accel_gain), ("--cancel", a.cancel)):
            if val is not None:
                return f"argument {opt}: applies to scheme3 only (got {a.scheme})"
    if a.X_R is not None and a.accel_gain is not None:
        return "argument --X-R: not allowed with --accel-gain (X_R = (1 + accel_gain) omega_n^2 / k_m)"
    a.accel_gain = D.ACCEL_GAIN if a.accel_gain is None else a.accel_gain
    a.cancel = "pole" if a.cancel is None else a.cancel
    return None


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt design``."""
    g = sub.add_parser("design", help="design a scheme for a drive and check it in discrete time",
                       description="Defaults are those of scenario files (docs/scenarios.md).")
    g.add_argument("scheme", choices=("scheme1", "scheme2", "scheme3"))
    g.add_argument("--k-m", type=number(0, 1e9), required=True, help="drive gain k_m [rad/(V s)], (0, 1e9]")
    g.add_argument("--T-m", type=number(0, 1e4), required=True, help="drive time constant T_m [s], (0, 1e4]")
    g.add_argument("--omega-n", type=number(0, 1e4), required=True, help="natural frequency [rad/s], (0, 1e4]")
    g.add_argument("--zeta", type=number(0, 100), default=D.ZETA, help=f"damping [-], (0, 100] (default {D.ZETA})")
    g.add_argument("--X-R", type=number(0, 1e12),
                   help="scheme 3: disturbance rejection factor, (0, 1e12] (default (1 + accel_gain) omega_n^2/k_m)")
    g.add_argument("--accel-gain", type=number(0, 1e6),
                   help=f"scheme 3: k_m K_A k_TA [-], (0, 1e6] (default {D.ACCEL_GAIN})")
    g.add_argument("--T", type=number(0, 1), default=D.T, help=f"sample period [s], (0, 1] (default {D.T})")
    g.add_argument("--svf-wn", type=number(0, 1e6),
                   help="SVF natural frequency [rad/s], (0, 1e6] (default min(10 omega_n, 0.8 pi/T))")
    g.add_argument("--svf-zeta", type=number(0, 100), default=D.SVF_ZETA,
                   help=f"SVF damping [-], (0, 100] (default {D.SVF_ZETA})")
    g.add_argument("--tach", action="store_true", help="velocity from a tachometer")
    g.add_argument("--delay", action="store_true", help="one-sample computation delay")
    g.add_argument("--min-damping", type=number(0, 1, lo_open=False, hi_open=True), default=D.MIN_DAMPING,
                   help=f"least discrete damping the check accepts [-], [0, 1) (default {D.MIN_DAMPING})")
    g.add_argument("--cancel", choices=("pole", "high_gain"),
                   help="scheme 3: T_A = T_m (pole, default) or the high-gain alternative")
    g.add_argument("--json", action="store_true")
    g.set_defaults(func=cmd)
