"""Python plant models for the ijc_rt runtime: serial-arm rigid-body dynamics
(:mod:`firmware_sim.arm`), the Stanford arm (:mod:`firmware_sim.stanford`), DC drives
(:mod:`firmware_sim.drives`) and the complete manipulator plant (:mod:`firmware_sim.plant`; its
numpy closed-form integrators :mod:`firmware_sim.closed_rk4`, the compiled kernel
:mod:`firmware_sim.ckernel`), sensors (:mod:`firmware_sim.sensors`) and the fixed-rate rig
(:mod:`firmware_sim.rig`, whose fused C control period is :mod:`firmware_sim.fused`).

Modelling choices are recorded in ``docs/decisions.md``.
"""
