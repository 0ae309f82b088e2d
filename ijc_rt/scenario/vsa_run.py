"""VSA bench scenarios (``plant.type = "vsa"``, issue 14): static characteristics, a
position step and an external torque pulse, one batch of scenarios per study.

The VSA joint is two joint servos (scheme 2 on the motor positions,
:func:`ijc_rt.scenario.vsa_bench.motor_servo_config`) plus the command block ``ijc_vsa_*``
(:class:`ijc_rt.core.vsa.VsaCommand`), which turns the equilibrium q̄ and the preset p into the
two motor references for every sample of every scenario in one C call.  The plant is
:class:`firmware_sim.vsa.VsaJointPlant` with the bench motor units of docs/decisions.md.

* ``static``: for each preset, constant external loads τ = A(p) sinh(a x) + m g l sin x
  (the closed form for a link deflection x in [−x_span, x_span]) are applied and the
  settled link position is measured; the stiffness at equilibrium is the slope between
  the loads of ±x_probe, beside the closed form σ(p) + m g l (``rel_err``; the secant of
  the closed form over ±x_probe differs from it by (a x_probe)²/6, ``secant_rel_err`` is
  measured against that secant).  The loads ramp in over the first third of the run.
* ``step``: q̄ steps from 0 to ``step`` at ``time``: overshoot, settling, peak spring torque.
* ``impact``: an external torque pulse ``torque`` on [time, time + width): peak link
  deflection, peak spring torques (each spring and their sum, the torque passed to the
  motors) and settling back into ``band`` · peak.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from firmware_sim.rig import Reference, RunLog, run_loop
from firmware_sim.vsa import ExpSpring, SinhSpring, VsaJointPlant, vsa_bench_drives

from ..core.servo import ServoBank
from ..core.vsa import VsaCommand, VsaConfig
from .vsa_bench import motor_servo_config
from .model import Scenario, VsaSpec
from .reader import ScenarioError

__all__ = ["VsaResult", "run_vsa", "spring_of"]


def spring_of(v: VsaSpec) -> SinhSpring:
    """The plant's spring law of a ``[vsa]`` table."""
    if v.law == "exp":
        return ExpSpring(k=v.k, a=v.a, defl_max=v.defl_max, eta=v.eta)
    return SinhSpring(k=v.k, a=v.a, defl_max=v.defl_max)


@dataclass
class VsaResult:
    """A VSA bench run: ``rows`` one dict per preset (the study's table / JSON), ``log`` the
    rig log (motor side), ``signals`` link q, θ (B, 2), spring torques, stiffness (steps, B, ...)."""

    scenario: Scenario
    presets: np.ndarray
    rows: list[dict[str, Any]]
    log: RunLog
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    curves: dict[str, np.ndarray] = field(default_factory=dict)
    metrics: list[dict[str, Any]] = field(default_factory=list)
    cartesian_max_err: float | None = None

    def format(self) -> str:
        """The result as a text table (used by :func:`ijc_rt.scenario.format_metrics`)."""
        s, v = self.scenario, self.scenario.vsa
        assert v is not None
        head = (f"scenario {s.name!r}: VSA bench, {v.law} law, study {v.study}, {len(self.presets)} presets "
                f"on [0, {v.preset_max}] rad, T = {s.T} s")
        cols = [c for c in self.rows[0] if c != "preset_rad"]
        lines = [head, f"{'preset[rad]':>11} " + " ".join(f"{c:>15}" for c in cols)]
        for r in self.rows:
            lines.append(f"{r['preset_rad']:>11.3f} " + " ".join(
                f"{r[c]:>15.4g}" if isinstance(r[c], float) else f"{str(r[c]):>15}" for c in cols))
        return "\n".join(lines)

    def as_json(self) -> dict[str, Any]:
        """The result as a JSON-able dict (``ijc-rt run --json``)."""
        s, v = self.scenario, self.scenario.vsa
        assert v is not None
        return {"scenario": s.name, "source": s.source, "plant": "vsa", "study": v.study, "law": v.law,
                "T_s": s.T, "duration_s": s.duration, "presets": self.rows}

    def plot(self, path: str) -> None:
        """Write the study's PNG to ``path`` (:mod:`ijc_rt.scenario.soft_plots`)."""
        from .soft_plots import plot_vsa
        plot_vsa(self, path)


def _motor_bank(s: Scenario, B: int, factory: Callable[..., Any] | None) -> Any:
    """The 2 B motor servos (scheme 2 on the motor positions): host ServoBank or ``factory``'s."""
    v = s.vsa
    assert v is not None
    cfg = motor_servo_config(vsa_bench_drives(), s.T, v.omega_n, v.zeta)
    return factory([cfg] * (2 * B)) if factory is not None else ServoBank(cfg, n=2 * B,
                                                                          precision=s.controller.precision)


def _simulate(s: Scenario, bank: Any, ref: np.ndarray, theta0: np.ndarray, ext: Callable[[int], np.ndarray] | None,
              progress: bool) -> tuple[VsaJointPlant, RunLog, dict[str, np.ndarray]]:
    """Run the bench with the motor servos ``bank``: ``ref`` (steps, B, 2) motor-shaft references
    [rad], ``theta0`` (B, 2) gearbox-output start, ``ext(k)`` the link's external torque (B,)."""
    v = s.vsa
    assert v is not None
    sp = spring_of(v)
    drives = vsa_bench_drives()
    B = ref.shape[1]
    try:
        plant = VsaJointPlant(sp, drives, link_inertia=v.link_inertia, link_viscous=v.link_viscous,
                              gravity_torque=v.gravity_torque, batch=B, dt_control=s.T, substep=s.substep,
                              theta0=theta0)
    except ValueError as exc:
        raise ScenarioError("scenario.substep", s.substep, str(exc), s.source) from None
    bank.reset(plant.motor_state()[0].ravel())

    def tick(k: int) -> None:
        if ext is not None:
            plant.external_torque = ext(k)

    def rec(k: int) -> dict[str, np.ndarray]:
        th = plant.theta
        return {"q": plant.q.copy(), "theta": th.copy(), "tau_s": plant.spring_torques(),
                "sigma": sp.local_stiffness(plant.q, plant.qd, th[:, 0], th[:, 1])}

    z = np.zeros_like(ref)
    with warnings.catch_warnings():
        warnings.simplefilter("once")
        log = run_loop(bank, plant, Reference(ref, z, z), s.T, on_tick=tick, record_extra=rec,
                       progress=s.name if progress else False)
    return plant, log, dict(log.extra)


def _command(v: VsaSpec, qbar: np.ndarray, p: np.ndarray, precision: str,
             bank: Any = None) -> tuple[Any, np.ndarray]:
    """Motor-shaft references (…, 2) of the command block for equilibria ``qbar``, presets ``p``.

    On the host: one block per (sample, scenario), one C call.  When the motor servos'
    ``bank`` offers ``vsa_command`` (a PIL bank): one block per scenario (last axis) on
    that target, stepped once per sample (one VSA_STEP frame each); the outputs are the
    same bits as the host float build's (each depends only on its own inputs)."""
    gear = float(vsa_bench_drives().gear[0])
    shape = np.broadcast_shapes(qbar.shape, p.shape)
    cfg = VsaConfig(law=v.law, k=v.k, a=v.a, defl_max=v.defl_max, preset_max=v.preset_max,  # type: ignore[arg-type]
                    gear=gear)
    qb, pp = np.broadcast_to(qbar, shape), np.broadcast_to(p, shape)
    on_target = getattr(bank, "vsa_command", None)
    if on_target is None:
        cmd: Any = VsaCommand(cfg, n=int(np.prod(shape)), precision=precision)
        out, flags = cmd.step(qb.ravel(), pp.ravel())
        m1, m2 = out["motor1"], out["motor2"]
    else:
        cols = shape[-1] if shape else 1
        cmd = on_target(cfg, cols)
        steps = [cmd.step(q, c) for q, c in zip(qb.reshape(-1, cols), pp.reshape(-1, cols))]
        flags = np.concatenate([f for _, f in steps])
        m1, m2 = (np.concatenate([o[k] for o, _ in steps]) for k in ("motor1", "motor2"))
    if np.any(flags):
        raise ValueError(f"command block flags {int(np.bitwise_or.reduce(flags)):#x} for presets {p!r}")
    return cmd, np.stack((m1, m2), axis=-1).reshape(shape + (2,))


def _settling(t: np.ndarray, dev: np.ndarray, tol: np.ndarray, t0: float) -> np.ndarray:
    """Time after t0 from which |dev| (steps, B) stays within tol (B,) [s] (nan: never)."""
    out = np.full(dev.shape[1], np.nan)
    for b in range(dev.shape[1]):
        bad = np.flatnonzero(np.abs(dev[:, b]) > tol[b])
        if bad.size == 0:
            out[b] = 0.0
        elif bad[-1] < dev.shape[0] - 1:
            out[b] = max(t[bad[-1] + 1] - t0, 0.0)
    return out


def run_vsa(s: Scenario, batch: int = 1, progress: bool = True,
            servo_factory: Callable[..., Any] | None = None) -> VsaResult:
    """Run the ``[vsa]`` study of ``s`` (module docstring); one batch of scenarios."""
    v = s.vsa
    assert v is not None
    if batch != 1:
        raise ValueError(f"a VSA study is already one batch over its presets (batch = 1), got {batch}")
    p = np.linspace(0.0, v.preset_max, v.presets)
    N = s.steps
    t = np.arange(N) * s.T
    gear = float(vsa_bench_drives().gear[0])
    prec = s.controller.precision
    B = p.size * (v.points + 2) if v.study == "static" else p.size
    bank = _motor_bank(s, B, servo_factory)
    try:
        if v.study == "static":
            return _static(s, v, p, N, gear, prec, progress, bank)
        return _dynamic(s, v, p, N, t, gear, prec, progress, bank)
    finally:
        close = getattr(bank, "close", None)
        if close is not None:
            close()


def _dynamic(s: Scenario, v: VsaSpec, p: np.ndarray, N: int, t: np.ndarray, gear: float, prec: str,
             progress: bool, bank: Any) -> VsaResult:
    """The step and impact studies."""
    t_on = t >= v.time
    qbar = np.where(t_on, v.step, 0.0)[:, None] if v.study == "step" else np.zeros((N, 1))
    cmd, ref = _command(v, qbar, p[None, :], prec, bank)
    ext = None
    if v.study == "impact":
        pulse = (t >= v.time) & (t < v.time + v.width)

        def ext(k: int) -> np.ndarray:
            return np.full(p.size, v.torque if pulse[k] else 0.0)

    plant, log, sig = _simulate(s, bank, ref, ref[0] / gear, ext, progress)
    q = np.vstack((np.zeros((1, p.size)), sig["q"][:-1]))          # link at t_k
    tau = sig["tau_s"]
    defl = np.abs(q[:, :, None] - np.vstack((ref[:1] / gear, sig["theta"][:-1])))
    sigma_cmd = cmd.stiffness(p)
    rows: list[dict[str, Any]] = []
    if v.study == "step":
        dev = q - v.step
        settle = _settling(t, np.where(t_on[:, None], dev, 0.0), np.full(p.size, v.band * v.step), v.time)
        for i in range(p.size):
            rows.append({"preset_rad": float(p[i]), "sigma_Nm_rad": float(sigma_cmd[i]),
                         "overshoot_pct": float(100 * max(q[:, i].max() - v.step, 0.0) / v.step),
                         "settling_s": float(settle[i]), "final_err_rad": float(dev[-1, i]),
                         "peak_spring_Nm": float(np.abs(tau[:, i]).max()),
                         "peak_defl_rad": float(defl[:, i].max())})
    else:
        peak = np.abs(q).max(axis=0)
        settle = _settling(t, np.where(t[:, None] >= v.time, q, 0.0), v.band * peak, v.time)
        for i in range(p.size):
            rows.append({"preset_rad": float(p[i]), "sigma_Nm_rad": float(sigma_cmd[i]),
                         "peak_link_defl_rad": float(peak[i]),
                         "peak_spring_Nm": float(np.abs(tau[:, i]).max()),
                         "peak_net_spring_Nm": float(np.abs(tau[:, i].sum(axis=-1)).max()),
                         "settling_s": float(settle[i])})
    sig.update(q_t=q, sigma_cmd=np.broadcast_to(sigma_cmd, q.shape).copy(), ref=ref / gear)
    return VsaResult(s, p, rows, log, sig)


def _static(s: Scenario, v: VsaSpec, p: np.ndarray, N: int, gear: float, prec: str, progress: bool,
            bank: Any) -> VsaResult:
    x = np.concatenate((np.linspace(-v.x_span, v.x_span, v.points), [v.x_probe, -v.x_probe]))
    P, X = p.size, x.size
    cmd, ref1 = _command(v, np.zeros(1), p, prec, bank)               # (P, 2)
    tau = cmd.load_torque(x[None, :], p[:, None]) + v.gravity_torque * np.sin(x)[None, :]   # (P, X)
    ref = np.broadcast_to(np.repeat(ref1, X, axis=0), (N, P * X, 2)).copy()
    flat = tau.ravel()
    ramp = max(int(N // 3), 1)          # loads ramped in over the first third: quasi-static

    def ext(k: int) -> np.ndarray:
        return flat * min(1.0, (k + 1) / ramp)

    plant, log, sig = _simulate(s, bank, ref, ref[0] / gear, ext, progress)
    q = plant.q.reshape(P, X)
    resid_v = np.abs(plant.qd).reshape(P, X).max(axis=1)
    sig_closed = cmd.stiffness(p) + v.gravity_torque
    sig_meas = (tau[:, -2] - tau[:, -1]) / (q[:, -2] - q[:, -1])
    sig_secant = (tau[:, -2] - tau[:, -1]) / (2.0 * v.x_probe)   # closed form over the same ±x_probe
    motor_err = np.abs(log.pos[-1] - ref[-1]).max(axis=-1).reshape(P, X).max(axis=1)
    rows = [{"preset_rad": float(p[i]), "sigma_closed_form_Nm_rad": float(sig_closed[i]),
             "sigma_measured_Nm_rad": float(sig_meas[i]),
             "rel_err": float(sig_meas[i] / sig_closed[i] - 1.0),
             "secant_rel_err": float(sig_meas[i] / sig_secant[i] - 1.0),
             "curve_max_dev_rad": float(np.abs(q[i, :v.points] - x[:v.points]).max()),
             "motor_err_rad": float(motor_err[i]), "residual_qd_rad_s": float(resid_v[i])}
            for i in range(P)]
    curves = {"x": x[:v.points], "tau": tau[:, :v.points], "q": q[:, :v.points]}
    return VsaResult(s, p, rows, log, sig, curves)
