"""Plots of the soft-joint scenarios: elastic arm and VSA bench studies."""
from __future__ import annotations

import textwrap
from typing import Any

import numpy as np

__all__ = ["plot_elastic", "plot_vsa"]


def _plt() -> Any:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_elastic(r: Any, path: str) -> None:
    """Link-side error per joint of every run, link vs motor position and spring torques of
    the file's reference mode."""
    plt = _plt()
    s = r.scenario
    fig, ax = plt.subplots(4, 1, figsize=(10, 12), sharex=True)
    main = f"elastic, ref={s.plant.motor_reference}"
    for label, (t, q_d, q, th, spring) in r.logs.items():
        ls = "--" if label == "rigid arm" else "-"
        for j, a in enumerate(ax[:2]):
            a.plot(t, q_d[:, j] - q[:, j], ls=ls, label=label)
    t, q_d, q, th, spring = r.logs[main]
    ax[0].set_ylabel("link error joint 1 [rad]")
    ax[1].set_ylabel("link error joint 2 [rad]")
    e = np.flatnonzero(np.isfinite(np.where(np.asarray(s.plant.stiffness if s.plant.stiffness is not None
                                                       else [1, 1, 0]) > 0, 1.0, np.inf)))
    for j in e:
        ax[2].plot(t, 1e3 * (th[:, j] - q[:, j]), label=f"joint {j + 1}: θ − q")
        ax[2].plot(t, 1e3 * (th[:, j] - q_d[:, j]), ls=":", label=f"joint {j + 1}: θ − q_d")
    ax[2].set_ylabel(f"motor − link [mrad] ({main})")
    for i, j in enumerate(e):
        if i < spring.shape[1]:
            ax[3].plot(t, spring[:, i], label=f"joint {j + 1}")
    ax[3].set_ylabel("spring torque K(θ−q)+D(θ̇−q̇) [N m]")
    ax[3].set_xlabel("time [s]")
    ax[0].set_title(textwrap.fill(f"{s.name}: {s.description}", 110), fontsize=9)   # wrapped, not cut
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_vsa(r: Any, path: str) -> None:
    """static: the load-position curves per preset (closed form lines, measured markers) and
    measured vs closed-form stiffness; step/impact: link and motor positions, commanded vs
    actual stiffness, spring torques per preset."""
    plt = _plt()
    s, v = r.scenario, r.scenario.vsa
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    if v.study == "static":
        fig, ax = plt.subplots(1, 2, figsize=(12, 5))
        xs = np.linspace(-v.x_span, v.x_span, 200)
        from .vsa_run import spring_of
        sp = spring_of(v)
        for i, p in enumerate(r.presets):
            c = colors[i % len(colors)]
            ax[0].plot(xs, sp.load_torque(xs, p) + v.gravity_torque * np.sin(xs), color=c,
                       label=f"p = {p:.2f} rad, closed form")
            ax[0].plot(r.curves["q"][i], r.curves["tau"][i], "o", color=c, mfc="none",
                       label=f"p = {p:.2f} rad, measured")
        ax[0].set_xlabel("link position q [rad]")
        ax[0].set_ylabel("static external torque [N m]")
        ax[0].set_title("load - link position characteristics", fontsize=10)
        cf = [row["sigma_closed_form_Nm_rad"] for row in r.rows]
        me = [row["sigma_measured_Nm_rad"] for row in r.rows]
        pp = np.linspace(0, v.preset_max, 100)
        ax[1].semilogy(pp, sp.stiffness(pp) + v.gravity_torque, label="closed form σ(p)")
        ax[1].semilogy(r.presets, me, "o", mfc="none", label="measured (slope at q̄)")
        ax[1].semilogy(r.presets, cf, "+", color="k")
        ax[1].set_xlabel("preset p [rad]")
        ax[1].set_ylabel("stiffness at equilibrium [N m/rad]")
        for a in ax:
            a.grid(True, alpha=0.3)
            a.legend(fontsize=7)
        fig.suptitle(f"{s.name} ({v.law} law)", fontsize=10)
    else:
        sig = r.signals
        t = r.log.t
        fig, ax = plt.subplots(4, 1, figsize=(10, 12), sharex=True)
        for i, p in enumerate(r.presets):
            c = colors[i % len(colors)]
            lab = f"p = {p:.2f} rad"
            ax[0].plot(t, sig["q_t"][:, i], color=c, label=f"{lab}: link q")
            ax[0].plot(t, sig["ref"][:, i, 0], color=c, ls=":", lw=0.8)
            ax[0].plot(t, sig["theta"][:, i, 0], color=c, ls="--", lw=0.8, label=f"{lab}: motors θ1, θ2")
            ax[0].plot(t, sig["theta"][:, i, 1], color=c, ls="--", lw=0.8)
            ax[1].plot(t, sig["sigma"][:, i], color=c, label=f"{lab}: actual")
            ax[1].plot(t, sig["sigma_cmd"][:, i], color=c, ls=":", label=f"{lab}: commanded")
            ax[2].plot(t, sig["tau_s"][:, i, 0], color=c, label=f"{lab}: τ_s1")
            ax[2].plot(t, sig["tau_s"][:, i, 1], color=c, ls="--", label=f"{lab}: τ_s2")
            ax[3].plot(t, sig["tau_s"][:, i].sum(axis=-1), color=c, label=lab)
        ax[0].set_ylabel("position [rad] (dotted: θ refs)")
        ax[1].set_ylabel("stiffness [N m/rad]")
        ax[1].set_yscale("log")
        ax[2].set_ylabel("spring torques [N m]")
        ax[3].set_ylabel("net spring torque on link [N m]")
        ax[3].set_xlabel("time [s]")
        ax[0].set_title(textwrap.fill(f"{s.name}: {s.description}", 110), fontsize=9)   # wrapped, not cut
        for a in ax:
            a.grid(True, alpha=0.3)
            a.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
