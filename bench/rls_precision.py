"""Resets and tracking errors of every thesis run in float and double (the RLS numerics table).

For each experiment of chapter 5 (thesis_5_2, 5_3, 5_4_1, 5_4_2) and each variant, run the
shipped scenario in both host builds of the C core and print, per joint: the covariance
resets/scalings of the run (samples with the IJC_ST_AD_COV status bit) and the largest
joint-side position error [mrad, prismatic joint 3: mm].  ``--json FILE`` writes the table.

``--ensemble M`` adds the loop's own sensitivity (docs/theory.md section 11): the same run
repeated M times in each build with every servo input multiplied by (1 + d), d uniform in
+-2^-24 (half a float ulp, seeded per member), so the double build sees perturbations of the
size the float build's input rounding makes; printed: min, median and max per joint.
``--init-ulp M`` perturbs instead the crude inertia of each joint by one float ulp (M runs).
``--round-inputs`` adds the double build fed the inputs rounded to float (no other float
arithmetic).  ``--events`` prints, per joint, the first sample at which float and double differ in a DAC code,
an encoder count, a tachometer code or the status word.  ``--replay`` runs the estimator alone
(open loop) on the regressors of the double run (thesis sensors) and compares float with double.
``--ideal`` replaces the encoder, tachometer and DAC by ideal ones (tachometer
32 bits: the adaptive loop needs one), which removes every quantiser from the loop.

    .venv/bin/python bench/rls_precision.py [--fact FORM] [--exp 5.2 ...] [--ensemble M] [--init-ulp M]
                                            [--round-inputs] [--events] [--replay] [--ideal] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import sys
import tomllib
import warnings
from typing import Any

import numpy as np

from ijc_rt.core.constants import St
from ijc_rt.core.servo import BUS_POS, BUS_VEL, IN_FIELDS, ServoBank
from ijc_rt.studies import thesis_runs as TR

#: sensors of --ideal: no encoder / DAC quantisation, a 32-bit tachometer
IDEAL_SENSORS = {"encoder_cpr": 0.0, "tach_bits": 32, "dac_bits": 0}
#: relative size of the input perturbation of an ensemble member: half a float ulp
DITHER = 2.0 ** -24


def perturbed_bank(precision: str, seed: int | None) -> Any:
    """A servo factory whose banks perturb every input before the C step: seed None rounds
    the inputs to float (then to the build's real_t), an int multiplies them by (1 + d),
    d uniform in +-DITHER from ``numpy.random.default_rng(seed)`` (reset with the bank).
    It runs on the rig's reference loop (the fused period would bypass ``step``)."""

    class _Perturbed(ServoBank):
        def reset(self, pos0: Any = 0.0) -> None:
            super().reset(pos0)
            self._rng = np.random.default_rng(seed) if seed is not None else None

        def step(self, inputs: Any = None) -> Any:
            if inputs is not None:
                a = np.asarray(inputs)
                if a.shape[-1] == 7:
                    self.inputs[:, :7] = a
                else:
                    self.inputs[...] = a
            if self.bus is not None:       # the bus as ServoBank.step fills it, then perturbed
                x = self.inputs.reshape(-1, self.bus, len(IN_FIELDS))
                x[:, :, BUS_POS:BUS_POS + self.bus] = x[:, np.newaxis, :, 0]
                x[:, :, BUS_VEL:BUS_VEL + self.bus] = x[:, np.newaxis, :, 1]
            x = self.inputs
            if self._rng is None:
                x[...] = x.astype(np.float32)
            else:
                x[...] = x * (1.0 + DITHER * self._rng.uniform(-1.0, 1.0, x.shape))
            return super().step(None)

    return lambda cfgs: _Perturbed(cfgs, precision=precision)


def variants(exp: str) -> list[str]:
    raw = tomllib.loads((TR.S.SCENARIO_DIR / TR.FILES[exp]).read_text(encoding="utf-8"))
    return list(raw.get("variants", {}))


def measure(exp: str, variant: str, precision: str, form: str | None = None, *, ideal: bool = False,
            perturb: str | int | None = None) -> dict[str, list[float]]:
    """Resets and max errors of one run; ``perturb``: None, 'round' or an ensemble seed."""
    over: dict = {"controller": {"precision": precision}}
    if form is not None:
        over["controller"]["adaptive"] = {"fact": form}
    if ideal:
        over["sensors"] = dict(IDEAL_SENSORS)
    with warnings.catch_warnings():
        # the 5.4 runs warn about the stroke (the runner re-enables that warning): not the point here
        warnings.showwarning = lambda *a, **k: None
        s = TR.scenario(exp, variant, over)
        if perturb is None:
            r = TR.S.run(s, progress=False)
        else:
            seed = None if perturb == "round" else int(perturb)
            r = TR.S.run(s, progress=False, servo_factory=perturbed_bank(precision, seed), mode="reference")
    st = np.asarray(r.log.status)[:, 0, :]
    resets = [int(np.count_nonzero(st[:, j] & int(St.AD_COV))) for j in range(st.shape[1])]
    e = TR.errors(r)
    err = [1e3 * e.max(j + 1, 0.0) for j in range(st.shape[1])]
    return {"resets": resets, "err_mrad": err}


def ensemble(exp: str, variant: str, precision: str, m: int, form: str | None = None,
             ideal: bool = False) -> np.ndarray:
    """(m, joints) max errors [mrad / mm] of the members seeded 0..m-1."""
    return np.array([measure(exp, variant, precision, form, ideal=ideal, perturb=k)["err_mrad"]
                     for k in range(m)])


def init_ulp_ensemble(exp: str, variant: str, precision: str, m: int) -> np.ndarray:
    """(m, joints) max errors of runs whose crude inertia per joint is scaled by 1 + k 2^-23,
    k in {-1, 0, 1} drawn from ``numpy.random.default_rng(1)`` (one float ulp at 1)."""
    ks = np.random.default_rng(1).integers(-1, 2, size=(m, 3))
    out = []
    for k in ks:
        over = {"controller": {"precision": precision,
                               "adaptive": {"init_J_scale": (1.0 + 2.0 ** -23 * k).tolist()}}}
        with warnings.catch_warnings():
            warnings.showwarning = lambda *a, **kw: None
            r = TR.S.run(TR.scenario(exp, variant, over), progress=False)
        e = TR.errors(r)
        out.append([1e3 * e.max(j + 1, 0.0) for j in range(3)])
    return np.array(out)


def events(exp: str, variant: str, ideal: bool = False) -> list[dict[str, Any]]:
    """Per joint, the first sample at which the float and double runs differ in each discrete
    signal of the loop: the DAC code (``u_applied``), the encoder count (``pos_meas``), the
    tachometer code (``vel_meas``) and the servo status word; None = never.  Also the relative
    difference of the command before any of them (the seed: rounding only) and the largest."""
    logs = {}
    for p in ("double", "float"):
        over: dict = {"controller": {"precision": p}}
        if ideal:
            over["sensors"] = dict(IDEAL_SENSORS)
        with warnings.catch_warnings():
            warnings.showwarning = lambda *a, **k: None
            logs[p] = TR.S.run(TR.scenario(exp, variant, over), progress=False).log

    def sig(p: str, name: str) -> np.ndarray:
        return np.asarray(getattr(logs[p], name))[:, 0, :]

    def first(mask: np.ndarray) -> int | None:
        k = np.flatnonzero(mask)
        return int(k[0]) if len(k) else None

    out = []
    for j in range(sig("double", "u_cmd").shape[1]):
        row: dict[str, Any] = {"joint": j + 1}
        for name, key in (("u_applied", "dac"), ("pos_meas", "encoder"), ("vel_meas", "tach"), ("status", "status")):
            row[key] = first(sig("double", name)[:, j] != sig("float", name)[:, j])
        ud, uf = sig("double", "u_cmd")[:, j], sig("float", "u_cmd")[:, j]
        du = np.abs(uf - ud)
        k0 = min((k for k in (row["dac"], row["encoder"], row["tach"]) if k is not None), default=len(du))
        row["du_seed_V"] = float(du[:k0].max()) if k0 > 0 else 0.0
        row["du_max_V"] = float(du.max())
        out.append(row)
    return out


def replay(exp: str, variant: str) -> list[dict[str, Any]]:
    """Open loop: the regressors and targets of the double run of an adaptive variant, rebuilt
    from its log (phi(k) = [u(k) - v_ff(k), w(k), model terms], y = w(k+1) + c_R1 w(k)), run
    through the RLS alone.  Per joint, the largest deviation from the logged double estimates
    (relative to each parameter's largest |value|) of: the double full form (0: the rebuild is
    exact), the float U-D form, and the double U-D form fed the data rounded to float (what
    the input rounding alone costs).  No loop, no quantiser: the estimator's own numerics."""
    from ijc_rt.core.rls import RLS, RLSConfig

    s = TR.scenario(exp, variant, {"controller": {"precision": "double"}})
    with warnings.catch_warnings():
        warnings.showwarning = lambda *a, **k: None
        r = TR.S.run(s, progress=False, record_theta=True)
    cfgs = TR.S.build(s, 1).configs
    sig = {k: np.asarray(getattr(r.log, k))[:, 0, :] for k in ("pos_meas", "vel_meas", "u_cmd", "v_ff")}
    pos, vel = sig["pos_meas"], sig["vel_meas"]
    us = sig["u_cmd"] - sig["v_ff"]
    n_s, n_j = pos.shape
    model = int(s.controller.adaptive.model)
    out = []
    for j in range(n_j):
        ad = cfgs[j].adaptive
        th = np.asarray(r.log.extra[f"theta_j{j + 1}"]).reshape(n_s, -1)

        def phi(k: int) -> list[float]:
            p = [us[k, j], vel[k, j]]
            lag = lambda x, i, m: x[max(k - m, 0), i]     # before the first sample: the current value
            if model == 1:
                p += [lag(pos, i, m) for i in range(n_j) for m in (0, 1, 2)]
            elif model == 3:
                p += [lag(vel, i, m) for i in range(n_j) if i != j for m in (0, 1)] + [1.0]
            else:
                p += [1.0]
            return p

        P = np.array([phi(k) for k in range(n_s - 1)])
        Y = vel[1:, j] + ad.c_R1 * vel[:-1, j]
        ref = th[1:]
        scale = np.abs(ref).max(0) + 1e-300

        def dev(prec: str, fact: str, data32: bool = False) -> float:
            cfg = RLSConfig(n=th.shape[1], lam=ad.lam, sigma=ad.sigma, form=ad.form, fact=fact,
                            bound=ad.bound, trace_max=ad.trace_max, reset_sigma=ad.reset_sigma,
                            b0_index=0, b0_min=ad.b0_min, b0_max=ad.b0_max)
            f32 = (lambda x: np.asarray(x, np.float32).astype(float)) if data32 else (lambda x: x)
            h = RLS(cfg, theta0=f32(th[0]), precision=prec).run(f32(P), f32(Y))["theta"]
            return float(np.max(np.abs(h - ref) / scale))

        row = {"joint": j + 1, "double_full": dev("double", "full"), "float_ud": dev("float", "ud"),
               "double_ud_float_data": dev("double", "ud", True)}
        if model == 1:    # command change [V] for one encoder count in the largest position term
            cpr = float(np.broadcast_to(np.asarray(s.sensors.encoder_cpr, float), (n_j,))[j])
            per = np.abs(th[:, 2:]).max(1) * (2 * np.pi / cpr) / th[:, 0]
            row["du_per_count_V"] = float(np.median(per))
        out.append(row)
    return out


def _r(x: Any) -> list[float]:
    return [round(float(v), 3) for v in x]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json")
    ap.add_argument("--fact", default=None)
    ap.add_argument("--exp", nargs="*", default=list(TR.FILES), choices=list(TR.FILES))
    ap.add_argument("--variant", nargs="*", default=None, help="only these variants")
    ap.add_argument("--ensemble", type=int, default=0, metavar="M")
    ap.add_argument("--round-inputs", action="store_true")
    ap.add_argument("--init-ulp", type=int, default=0, metavar="M",
                    help="ensemble of M runs with the crude inertia moved by one float ulp")
    ap.add_argument("--ideal", action="store_true")
    ap.add_argument("--events", action="store_true", help="first sample of each discrete difference")
    ap.add_argument("--replay", action="store_true", help="the RLS alone on the double run's data")
    a = ap.parse_args(argv)
    if a.ensemble < 0 or a.init_ulp < 0:
        ap.error(f"--ensemble / --init-ulp {min(a.ensemble, a.init_ulp)}: a member count >= 0")
    if a.variant is not None:
        known = {v for exp in a.exp for v in variants(exp)}
        bad = [v for v in a.variant if v not in known]
        if bad:
            ap.error(f"--variant {bad[0]}: not a variant of {', '.join(a.exp)} (variants: {', '.join(sorted(known))})")
    rows = []
    for exp in a.exp:
        for v in variants(exp):
            if a.variant is not None and v not in a.variant:
                continue
            form = a.fact if v != "fixed" else None
            d = measure(exp, v, "double", form, ideal=a.ideal)
            f = measure(exp, v, "float", form, ideal=a.ideal)
            row: dict[str, Any] = {"exp": exp, "variant": v, "double": d, "float": f}
            rel = [(x - y) / y for x, y in zip(f["err_mrad"], d["err_mrad"])]
            print(f"{exp:6s} {v:14s} resets d {d['resets']} f {f['resets']}  "
                  f"err d {_r(d['err_mrad'])} f {_r(f['err_mrad'])} (f-d)/d {_r(rel)}", flush=True)
            if a.round_inputs:
                row["double_round_inputs"] = measure(exp, v, "double", form, ideal=a.ideal, perturb="round")
                print(f"{'':21s} double, inputs rounded to float: err {_r(row['double_round_inputs']['err_mrad'])}",
                      flush=True)
            if a.events:
                row["events"] = events(exp, v, a.ideal)
                for ev in row["events"]:
                    print(f"{'':21s} joint {ev['joint']}: first difference at sample: DAC code {ev['dac']}, "
                          f"encoder {ev['encoder']}, tach {ev['tach']}, status {ev['status']}; |du| before "
                          f"those {ev['du_seed_V']:.1e} V, largest {ev['du_max_V']:.2g} V", flush=True)
            if a.replay and v != "fixed":
                row["replay"] = replay(exp, v)
                for rp in row["replay"]:
                    print(f"{'':21s} joint {rp['joint']} open-loop RLS vs logged double theta: rebuild "
                          f"{rp['double_full']:.1e}, float U-D {rp['float_ud']:.1e}, double U-D on "
                          f"float-rounded data {rp['double_ud_float_data']:.1e}"
                          + (f"; one encoder count in a position term moves u by {rp['du_per_count_V']:.3g} V "
                             "(median)" if "du_per_count_V" in rp else ""), flush=True)
            if a.init_ulp and v != "fixed":
                for p in ("double", "float"):
                    E = init_ulp_ensemble(exp, v, p, a.init_ulp)
                    row[f"{p}_init_ulp"] = E.tolist()
                    print(f"{'':21s} {p}, crude inertia x (1 + k 2^-23), {a.init_ulp} runs: min {_r(E.min(0))} "
                          f"max {_r(E.max(0))}", flush=True)
            if a.ensemble:
                for p in ("double", "float"):
                    E = ensemble(exp, v, p, a.ensemble, form, a.ideal)
                    row[f"{p}_ensemble"] = E.tolist()
                    print(f"{'':21s} {p} ensemble of {a.ensemble} (inputs x (1 +- 2^-24)): "
                          f"min {_r(E.min(0))} median {_r(np.median(E, 0))} max {_r(E.max(0))} (max-min)/double "
                          f"{_r((E.max(0) - E.min(0)) / np.asarray(d['err_mrad']))}", flush=True)
            rows.append(row)
    if a.ensemble:       # tests/test_rls_ud.py ENVELOPE: (max - min) / double over members + the run
        env = {}
        for row in rows:
            d = np.asarray(row["double"]["err_mrad"])
            E = np.vstack([np.asarray(row["double_ensemble"]), d])
            w = (E.max(0) - E.min(0)) / d
            if (w > 0.05).any():
                env[(row["exp"], row["variant"])] = tuple(
                    float(np.ceil(x * 100) / 100) if x > 0.05 else 0.0 for x in w)
        print("ENVELOPE =", env)
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
