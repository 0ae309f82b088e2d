"""Closed-loop VSA bench: two joint servos hold the motors, a static load bends the springs.

:func:`static_stiffness` is the measurement behind the later ``vsa_static`` scenario: for
each preset the command block gives the two motor references (q̄ = 0), a scheme-2 servo
per motor unit holds them on the motor position, a constant external torque ±τ loads the
link, and after settling the slope of external torque against link position is the
measured stiffness, beside the closed form of the block.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from firmware_sim.rig import Reference, run_loop
from firmware_sim.vsa import SinhSpring, VsaJointPlant, vsa_bench_drives
from firmware_sim.drives import DriveParams
from ..core.config import Limit, ServoConfig
from ..design.gains import Drive, design
from ..core.servo import ServoBank
from ..core.vsa import VsaCommand, VsaConfig

__all__ = ["static_stiffness", "motor_servo_config"]


def motor_servo_config(drives: DriveParams, T: float, omega_n: float, zeta: float) -> ServoConfig:
    """Scheme-2 servo of one bench motor unit on its motor position (tach velocity).

    The motor is loaded by the springs, not by the link inertia: the design model is the
    bare rotor, ``k_m = 1/K_B`` [rad/(V s)], ``T_m = R_a J_m/(K_B K_t)`` [s]; omega_n
    [rad/s], zeta the design; T [s]; the command limited to the supply [V]."""
    inertia = float(drives.J_m[0])
    k_m = 1.0 / float(drives.K_B[0])
    T_m = float(drives.R_a[0]) * inertia / (float(drives.K_B[0]) * float(drives.K_t[0]))
    gains = design("scheme2", Drive(k_m, T_m), omega_n, zeta)
    return gains.servo_config(T=T, vel_source="tach", sat_u=Limit.symmetric(float(drives.v_supply[0])))


def static_stiffness(presets: Any, spring: SinhSpring | None = None, x_probe: float = 0.005,
                     T: float = 1e-3, settle: float = 1.5, omega_n: float = 40.0, zeta: float = 0.8,
                     link_viscous: float = 0.05, precision: str = "double") -> dict[str, np.ndarray]:
    """Measured vs closed-form stiffness at equilibrium per preset [N·m/rad].

    presets [rad]; spring: the bench law (default qbmove sinh); the loads are the static
    torques for a deflection ±x_probe [rad]; T [s] control period; settle [s] run time;
    omega_n [rad/s], zeta: scheme-2 design of each motor servo; link_viscous [N·m·s/rad]
    speeds up settling (no effect on the statics).  One batch of 2·len(presets) scenarios.
    Returns presets, sigma_closed_form, sigma_measured, q_plus/q_minus [rad], tau [N·m],
    motor_error (largest |reference − motor position| at the end, motor rad)."""
    sp = spring or SinhSpring()
    p = np.asarray(presets, float).ravel()
    drives = vsa_bench_drives()
    law = "exp" if sp.law == "exp" else "sinh"
    gear = float(drives.gear[0])
    cmd = VsaCommand(VsaConfig(law=law, k=sp.k, a=sp.a, defl_max=sp.defl_max, preset_max=sp.defl_max, gear=gear),
                     n=2 * p.size, precision=precision)
    pp = np.repeat(p, 2)
    sign = np.tile([1.0, -1.0], p.size)
    out, flags = cmd.step(np.zeros(pp.size), pp)
    if np.any(flags):
        raise ValueError(f"presets {presets!r} outside [0, {sp.defl_max}] rad")
    tau = sign * cmd.load_torque(x_probe, pp)
    ref = np.stack((out["motor1"], out["motor2"]), axis=-1)            # (B, 2) motor rad
    B = pp.size
    plant = VsaJointPlant(sp, drives, link_viscous=link_viscous, batch=B, dt_control=T, substep=T / 4,
                          theta0=ref / gear)
    plant.external_torque = tau
    bank = ServoBank(motor_servo_config(drives, T, omega_n, zeta), n=2 * B, precision=precision)
    bank.reset(plant.motor_state()[0].ravel())
    N = int(round(settle / T))
    pos = np.broadcast_to(ref, (N, B, 2)).copy()
    z = np.zeros_like(pos)
    log = run_loop(bank, plant, Reference(pos, z, z), T)
    q = plant.q.reshape(p.size, 2)
    t = tau.reshape(p.size, 2)
    return {
        "presets": p,
        "sigma_closed_form": cmd.stiffness(p),
        "sigma_measured": (t[:, 0] - t[:, 1]) / (q[:, 0] - q[:, 1]),
        "q_plus": q[:, 0], "q_minus": q[:, 1], "tau": t[:, 0],
        "motor_error": np.abs(log.pos[-1] - ref).max(axis=-1).reshape(p.size, 2).max(axis=-1),
    }
