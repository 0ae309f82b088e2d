"""Linear sampled-data prediction of a built scenario (via :mod:`ijc_rt.design.sampled`)."""
from __future__ import annotations

import math

import numpy as np

from firmware_sim.plant import motor_side_disturbance
from firmware_sim.stanford import stanford_cube_payload
from firmware_sim.timing import sample_index

from ..design.sampled import sampled_loop
from .build import Built, drive_model
from .schema import N_JOINTS


def linear_prediction(b: Built) -> np.ndarray:
    """Tracking error (steps, joints), joint side, predicted by the exact sampled-data
    LINEAR model of each joint.

    The model (:func:`ijc_rt.design.sampled.sampled_loop`: ZOH drive k_m/(s(1+sT_m)), the
    servo's discretization, SVF, feedforward, delay) is driven by the desired
    trajectory, the computed-torque voltage and the disturbance voltage (R_a/k_t) d of
    docs/theory.md §1 evaluated along the desired path (payload included once grasped).
    What the plant adds on top is the nonlinearity the decentralized model leaves out
    (d evaluated on the actual path, configuration-dependent inertia) and quantisation.
    """
    s = b.scenario
    d = s.drives
    assert d is not None and s.sensors is not None
    gear = np.asarray(d.gear, float)
    dist = motor_side_disturbance(s.arm, gear, b.q_d, b.qd_d, b.qdd_d, b.b_bar)
    if s.payload is not None:
        k = sample_index(s.payload.time, s.T)
        loaded = stanford_cube_payload(s.arm, s.payload.mass, s.payload.side)
        dist[k:] = motor_side_disturbance(loaded, gear, b.q_d[k:], b.qd_d[k:], b.qdd_d[k:], b.b_bar)
    v_dist = np.asarray(d.R_a, float) / np.asarray(d.K_t, float) * dist / np.asarray(d.G_v, float)
    k_m, T_m = drive_model(d, b.b_bar)
    out = np.full(b.q_d.shape, np.nan)
    for j, cfg in enumerate(b.configs):
        loop = sampled_loop(cfg, float(k_m[j]), float(T_m[j]), delay=s.sensors.delay)
        th_d = (b.q_d[:, j] - b.q_d[0, j]) * gear[j]
        w = np.c_[th_d, v_dist[:, j], b.qd_d[:, j] * gear[j], b.qdd_d[:, j] * gear[j], b.v_ff[:, 0, j]]
        th, _ = loop.simulate(w)
        out[:, j] = (th_d - th) / gear[j]
    return out


def error_bound(b: Built, slack: float = 1.5) -> np.ndarray:
    """Upper estimate of the max tracking error per joint (joint side: rad, rad, m).

    ``slack`` x the max of :func:`linear_prediction`, plus two encoder counts and one
    tachometer LSB through the velocity gain.
    """
    s = b.scenario
    assert s.drives is not None and s.sensors is not None
    gear = np.asarray(s.drives.gear, float)
    pred = np.max(np.abs(linear_prediction(b)), axis=0)
    cpr = s.sensors.encoder_cpr if isinstance(s.sensors.encoder_cpr, list) else [s.sensors.encoder_cpr] * N_JOINTS
    tach = s.sensors.tach if isinstance(s.sensors.tach, list) else [s.sensors.tach] * N_JOINTS
    out = slack * pred
    for j, cfg in enumerate(b.configs):
        q = 0.0
        if cpr[j]:
            q += 4 * math.pi / cpr[j]
        if tach[j] is not None and cfg.vel_source == "tach":
            q += cfg.k_tv * tach[j].lsb / (cfg.K_P * cfg.k_tp)
        out[j] += q / gear[j]
    return out
