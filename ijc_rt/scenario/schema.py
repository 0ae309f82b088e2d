"""The scenario file schema: every TOML key, its unit, default and domain, in ONE table.

:data:`KEYS` is the single source of truth.  The parser (:mod:`ijc_rt.scenario.parse`)
validates each key against its domain, the dataclasses (:mod:`ijc_rt.scenario.model`) take
their defaults and units from it, and ``docs/scenarios.md`` lists the same keys, units and
defaults (``tests/test_scenarios.py`` walks the three together).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from firmware_sim.stanford import CUBE_SIDE, D2_THESIS, STROKE_DEFAULT

from ..design import defaults as D
from ..control.feedforward import MODES as CT_MODES

N_JOINTS = 3


class _Required:
    """Marker default of a key the file must give."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
SCHEMES = ("scheme1", "scheme2", "scheme3", "pi", "pid", "pidd2", "adaptive")


@dataclass(frozen=True)
class Key:
    """One scenario key.

    Parameters
    ----------
    table : str
        Dotted TOML table (``"controller.adaptive"``; ``""`` for the top level).
    name : str
        The key as written in the file.
    kind : str
        ``num`` (finite float), ``int``, ``str``, ``bool``, ``joint`` (a number or a list of
        one per joint), ``vec`` (a list of ``size`` numbers), ``schemes`` (a scheme name or
        one per joint), ``table`` or ``list`` (read by the parser itself).
    unit : str
        Physical unit (``-`` for dimensionless numbers, names and flags).
    default : Any
        Value when the key is absent; :data:`REQUIRED` when the file must give it; ``None``
        when absent means "derived" or "off" (``default_doc`` then says which).
    doc : str
        One-line meaning.
    lo, hi : float or None
        Bounds of numbers (``lo_open``: ``> lo`` instead of ``>= lo``; ``hi_open``: ``< hi``);
        of every entry of a ``joint`` or ``vec`` key.
    choices : tuple of str
        Allowed strings.
    size : int
        Length of a ``vec``.
    integer : bool
        A number that must be integer-valued (``encoder_cpr``); ``zero_ok``: 0 is allowed too
        (meaning "ideal") although below ``lo``.
    default_doc : str
        How a ``None`` or ``REQUIRED`` default is explained in the docs.
    """

    table: str
    name: str
    kind: str
    unit: str
    default: Any
    doc: str
    lo: float | None = None
    lo_open: bool = False
    hi: float | None = None
    choices: tuple[str, ...] = ()
    size: int = 0
    default_doc: str = ""
    hi_open: bool = False
    integer: bool = False
    zero_ok: bool = False

    @property
    def path(self) -> str:
        """Dotted key (``controller.omega_n``)."""
        return f"{self.table}.{self.name}" if self.table else self.name


def _k(table: str, name: str, kind: str, unit: str, default: Any, doc: str, **kw: Any) -> Key:
    return Key(table, name, kind, unit, default, doc, **kw)


DAY = 86400.0                        # s: the longest run (and any time in it) a file may ask for
POS = dict(lo=0.0, lo_open=True)     # > 0
NONNEG = dict(lo=0.0)                # >= 0
KEYS: tuple[Key, ...] = (
    # [scenario]
    _k("scenario", "name", "str", "-", None, "shown in tables and plots", default_doc="file stem"),
    _k("scenario", "description", "str", "-", "", "shown in plots"),
    _k("scenario", "duration", "num", "s", REQUIRED, "run length, at least 2 control periods", **POS,
       hi=DAY),
    _k("scenario", "T", "num", "s", 0.01, "control period", lo=1e-4, hi=1.0),
    _k("scenario", "substep", "num", "s", 0.0025, "RK4 step; T must be an integer multiple of it", lo=1e-5,
       hi=1.0),
    _k("scenario", "variant", "str", "-", None, "the `[variants.NAME]` table merged over the file "
       "(`ijc-rt run FILE --variant NAME` overrides it)", default_doc="none (the file as written)"),
    # [plant]
    _k("plant", "arm", "str", "-", "stanford", "only the Stanford arm has a file form (other serial arms: "
       "`firmware_sim.arm.SerialArm` from Python)", choices=("stanford",)),
    _k("plant", "d2", "num", "m", D2_THESIS, "shoulder offset", **NONNEG, hi=10.0),
    _k("plant", "inertia_ref", "str", "-", "origin", "Appendix-B inertias about the link-frame origin, "
       "or `com`", choices=("origin", "com")),
    _k("plant", "stroke", "vec", "m", list(STROKE_DEFAULT), "prismatic limits [low, high]; a path leaving them is refused (the run "
       "warns, never clips)", size=2, lo=0.0, hi=10.0),
    _k("plant", "gravity", "bool", "-", True, "gravity on (-9.81 m/s² along z0)"),
    _k("plant", "tool_offset", "num", "m", 0.0, "gripper point beyond the boom tip", lo=-10.0, hi=10.0),
    # [plant] soft joints: plant type and spring parameters; [vsa]: the VSA bench studies
    _k("plant", "type", "str", "-", "rigid", "`rigid` arm, `elastic` (series-elastic joints, Spong's model) "
       "or `vsa` (single antagonistic variable-stiffness joint bench, table `[vsa]`)",
       choices=("rigid", "elastic", "vsa")),
    _k("plant", "stiffness", "joint", "N m/rad (N/m)", None, "elastic: joint spring stiffness K (0 = rigid "
       "joint)", default_doc="1e4, 1e4, 0 (docs/decisions.md)", **NONNEG, hi=1e9),
    _k("plant", "spring_damping", "joint", "N m s/rad (N s/m)", 0.0, "elastic: spring damping D (0 on rigid "
       "joints)", **NONNEG, hi=1e6),
    _k("plant", "motor_reference", "str", "-", "full", "elastic: motor references `link` (θ_d = q_d), "
       "`static` (+ K⁻¹ g(q_d)) or `full` (+ K⁻¹ (B q̈_d + C q̇_d + F_v q̇_d + g))",
       choices=("link", "static", "full")),
    _k("plant", "baseline", "bool", "-", True, "elastic: also run the rigid arm and the other motor "
       "references and report them beside"),
    _k("vsa", "study", "str", "-", REQUIRED, "`static` (load-position characteristics), `step` (position "
       "step) or `impact` (external torque pulse)", choices=("static", "step", "impact")),
    _k("vsa", "law", "str", "-", "sinh", "spring law: `sinh` (qbmove Advanced) or `exp` (the seed's)",
       choices=("sinh", "exp")),
    _k("vsa", "k", "num", "N m", 0.0222, "spring torque scale (exp law: α)", **POS, hi=1e3),
    _k("vsa", "a", "num", "1/rad", 6.7328, "spring shape constant (exp law: β)", **POS, hi=1e3),
    _k("vsa", "defl_max", "num", "rad", 0.8, "spring travel (warned, never clipped)", **POS, hi=10.0),
    _k("vsa", "eta", "num", "s", 0.01, "exp law: damping term η q̇ in the exponent", **NONNEG, hi=10.0),
    _k("vsa", "presets", "int", "-", 3, "number of presets, evenly spaced on [0, preset_max]", lo=1, hi=50),
    _k("vsa", "preset_max", "num", "rad", 0.6, "largest preset (<= defl_max; static: leaves x_span of travel)",
       **NONNEG, hi=10.0),
    _k("vsa", "link_inertia", "num", "kg m²", 3.75e-3, "bench link inertia (docs/decisions.md)", **POS, hi=1e3),
    _k("vsa", "link_viscous", "num", "N m s/rad", 0.0, "link viscous friction", **NONNEG, hi=1e3),
    _k("vsa", "gravity_torque", "num", "N m", 0.0, "m g l of the link (0 = horizontal bench)", **NONNEG, hi=1e3),
    _k("vsa", "omega_n", "num", "rad/s", 40.0, "scheme-2 design of each motor servo", **POS, hi=1e4),
    _k("vsa", "zeta", "num", "-", 0.8, "scheme-2 design damping", **POS, hi=100.0),
    _k("vsa", "x_span", "num", "rad", 0.2, "static: largest link deflection of the load sweep", **POS, hi=10.0),
    _k("vsa", "points", "int", "-", 9, "static: loads per preset (odd: one at zero)", lo=3, hi=101),
    _k("vsa", "x_probe", "num", "rad", 0.005, "static: deflection ± of the stiffness measurement", **POS, hi=1.0),
    _k("vsa", "step", "num", "rad", 0.5, "step: equilibrium step size", **POS, hi=10.0),
    _k("vsa", "time", "num", "s", 0.1, "step / impact: instant of the step or pulse", **NONNEG, hi=DAY),
    _k("vsa", "torque", "num", "N m", 0.2, "impact: external torque pulse on the link", lo=-1e3, hi=1e3),
    _k("vsa", "width", "num", "s", 0.02, "impact: pulse length", **POS, hi=DAY),
    _k("vsa", "band", "num", "-", 0.02, "step / impact: settling band (fraction of the step, or of the peak "
       "deflection)", **POS, hi=1.0),
    # [drives]  (motor constants J_m, B_v, n, K_t, K_B are Appendix B's)
    _k("drives", "R_a", "joint", "Ω", 1.0, "armature resistance", **POS, hi=1e3),
    _k("drives", "v_supply", "joint", "V", 150.0, "supply voltage (the amplifier limit)", **POS, hi=1e4),
    _k("drives", "G_v", "joint", "-", 1.0, "voltage amplifier gain", **POS, hi=1e3),
    _k("drives", "L_a", "joint", "H", 0.0, "armature inductance (> 0 adds the current as a state)", **NONNEG,
       hi=10.0),
    _k("drives", "coulomb", "joint", "N m", 0.0, "Coulomb friction, motor side", **NONNEG, hi=1e3),
    _k("drives", "control", "str", "-", "voltage", "amplifier: `voltage` or `current`",
       choices=("voltage", "current")),
    _k("drives", "G_i", "joint", "A/V", 1.0, "current amplifier gain", **POS, hi=1e3),
    _k("drives", "i_max", "joint", "A", math.inf, "current limit", **POS, hi=1e6),
    # [sensors]
    _k("sensors", "encoder_cpr", "joint", "counts/rev", 0.0, "encoder counts per motor revolution (0 = "
       "ideal); rounding to the nearest count", lo=2.0, hi=1e9, integer=True, zero_ok=True),
    _k("sensors", "tach_bits", "int", "-", 0, "tachometer ADC bits (0 = ideal)", lo=0, hi=32),
    _k("sensors", "tach_range", "joint", "rad/s", 1000.0, "tachometer ADC range ± (motor side)", **POS, hi=1e6),
    _k("sensors", "dac_bits", "int", "-", 0, "command DAC bits (0 = ideal)", lo=0, hi=32),
    _k("sensors", "dac_range", "joint", "V", 150.0, "command DAC range ±", **POS, hi=1e4),
    _k("sensors", "pos_noise", "num", "rad", 0.0, "Gaussian position noise (std, motor side)", **NONNEG,
       hi=10.0),
    _k("sensors", "vel_noise", "num", "rad/s", 0.0, "Gaussian velocity noise (std, motor side)", **NONNEG,
       hi=1e4),
    _k("sensors", "seed", "int", "-", 0, "noise seed", lo=0, hi=2**63 - 1),
    _k("sensors", "delay", "bool", "-", False, "one-sample computation delay"),
    # [controller]
    _k("controller", "type", "str", "-", "decentralized", "or the centralized references `pd_gravity`, "
       "`op_space_pd` (docs/theory.md §6; keys `Kp`, `Kd`, `sat_u`)",
       choices=("decentralized", "pd_gravity", "op_space_pd")),
    _k("controller", "scheme", "schemes", "-", "scheme3", "per joint: `scheme1/2/3`, `pi/pid/pidd2`, "
       "`adaptive`", choices=SCHEMES),
    _k("controller", "ff", "str", "-", "decentralized", "feedforward: or `none` (docs/theory.md §4)",
       choices=("none", "decentralized")),
    _k("controller", "computed_torque", "str", "-", "none", "`gravity`, `gravity_inertia`, `full` "
       "(docs/theory.md §6)", choices=CT_MODES),
    _k("controller", "inertia_average", "str", "-", "workspace", "b̄_ii for the design: `workspace`, "
       "`trajectory`, `start`", choices=("workspace", "trajectory", "start")),
    _k("controller", "omega_n", "joint", "rad/s", REQUIRED, "design natural frequency per joint",
       default_doc="required (10 with `[controller.gains]`)", **POS, hi=1e4),
    _k("controller", "zeta", "joint", "-", D.ZETA, "design damping per joint", **POS, hi=100.0),
    _k("controller", "X_R", "joint", "-", None, "scheme 3: disturbance rejection factor",
       default_doc="(1 + accel_gain) ω_n²/k_m", **POS, hi=1e12),
    _k("controller", "accel_gain", "joint", "-", D.ACCEL_GAIN, "scheme 3: k_m K_A k_TA (X_R = (1+g) ω_n²/k_m)",
       **POS, hi=1e6),
    _k("controller", "k_tp", "joint", "-", 1.0, "position transducer constant", **POS, hi=1e6),
    _k("controller", "k_tv", "joint", "-", 1.0, "velocity transducer constant", **POS, hi=1e6),
    _k("controller", "k_ta", "joint", "-", 1.0, "acceleration transducer constant", **POS, hi=1e6),
    _k("controller", "svf_wn", "joint", "rad/s", None, "state variable filter natural frequency",
       default_doc="min(10 ω_n, 0.8π/T)", **POS, hi=1e6),
    _k("controller", "svf_zeta", "num", "-", D.SVF_ZETA, "state variable filter damping", **POS,
       hi=100.0),
    _k("controller", "svf_disc", "str", "-", "tustin", "state variable filter discretization: or `zoh`",
       choices=("tustin", "zoh")),
    _k("controller", "vel_source", "str", "-", "svf", "velocity feedback: or `tach`", choices=("svf", "tach")),
    _k("controller", "aw", "str", "-", "clamp", "integrator anti-windup: `clamp`, `backcalc`, `none`",
       choices=("clamp", "backcalc", "none")),
    _k("controller", "disc", "str", "-", "tustin", "integrator discretization: or `backward_euler`",
       choices=("tustin", "backward_euler")),
    _k("controller", "Tt", "num", "s", 0.1, "back-calculation tracking time (at least T)", **POS,
       hi=1e4),
    _k("controller", "sampled_check", "str", "-", "error", "refuse (`error`), `warn` or skip (`off`) "
       "designs unstable or badly damped in discrete time", choices=("error", "warn", "off")),
    _k("controller", "min_damping", "num", "-", D.MIN_DAMPING, "least discrete damping the check accepts", lo=0.0,
       hi=1.0, hi_open=True),
    _k("controller", "sat_u", "joint", "V", None, "voltage limit per joint",
       default_doc="the supply (centralized: 150)", **POS, hi=1e4),
    _k("controller", "sat_v", "joint", "rad/s (m/s)", None, "joint-side velocity reference limit (schemes "
       "2, 3, adaptive)", default_doc="off", **POS, hi=1e6),
    _k("controller", "sat_a", "joint", "rad/s² (m/s²)", None, "joint-side acceleration reference limit "
       "(scheme 3)", default_doc="off", **POS, hi=1e8),
    _k("controller", "precision", "str", "-", "double", "host build of the C core: or `float`",
       choices=("double", "float")),
    _k("controller", "target", "str", "-", "host", "where the servo runs: or `pil` (emulated Cortex-M4F)",
       choices=("host", "pil")),
    _k("controller", "Kp", "joint", "N m/rad (N/m)", REQUIRED, "centralized: proportional gain",
       default_doc="required (centralized)", **POS, hi=1e9),
    _k("controller", "Kd", "joint", "N m s/rad (N s/m)", REQUIRED, "centralized: derivative gain",
       default_doc="required (centralized)", **NONNEG, hi=1e9),
    _k("controller", "gains", "table", "-", None, "explicit gains instead of the design",
       default_doc="the design"),
    _k("controller", "adaptive", "table", "-", None, "the adaptive velocity loop (docs/theory.md §7)",
       default_doc="the defaults below"),
    # [controller] model error of the design (the inertia-error sweeps vary it)
    _k("controller", "design_inertia_scale", "joint", "-", 1.0, "the design uses b̄_ii times this (1 = "
       "the true average; model-error studies)", **POS, hi=100.0),
    # [controller] gain schedule: ijc_servo_set_gains on the running servos (issue 21)
    _k("controller", "schedule", "str", "-", "none", "gain schedule: switch to the gains designed with "
       "`schedule_omega_n` (and, at a `payload` grasp, the loaded arm's inertia) at the grasp or at "
       "`schedule_time`", choices=("none", "payload", "time")),
    _k("controller", "schedule_time", "num", "s", 0.0, "switch instant of `schedule = \"time\"` "
       "(rounded to a control period)", **NONNEG, hi=DAY),
    _k("controller", "schedule_omega_n", "joint", "rad/s", None, "closed-loop ω_n of the gains after the "
       "switch", default_doc="omega_n", **POS, hi=1e4),
    _k("controller", "schedule_transfer", "str", "-", "bumpless", "how the gains change: `bumpless` "
       "(integrator re-scaled, ijc_servo_set_gains) or `reinit` (plain re-initialisation: a bump)",
       choices=("bumpless", "reinit")),
    # [controller.gains]: any subset, per joint
    *(_k("controller.gains", g, "joint", u, None, d, default_doc="the design", **NONNEG,
         hi=1e9)
      for g, u, d in (("K_P", "-", "position gain"), ("T_P", "s", "position integral time"),
                      ("K_V", "-", "velocity gain"), ("T_V", "s", "velocity integral time"),
                      ("K_A", "-", "acceleration gain"), ("T_A", "s", "acceleration integral time"))),
    # [controller.adaptive]
    _k("controller.adaptive", "model", "int", "-", 2, "plant model 1, 2 or 3", lo=1, hi=3),
    _k("controller.adaptive", "lam", "num", "-", 0.98, "RLS forgetting factor, in (0, 1]", lo=0.0,
       lo_open=True, hi=1.0),
    _k("controller.adaptive", "sigma", "num", "-", 100.0, "initial covariance F(0) = σ I", **POS, hi=1e12),
    _k("controller.adaptive", "c", "joint", "1/s", 10.0, "closed velocity-loop pole per joint", **POS, hi=1e4),
    _k("controller.adaptive", "c_R1", "num", "-", 0.0, "C_R = 1 + c_R1 z⁻¹ (0 = deadbeat)", lo=-1.0,
       lo_open=True, hi=1.0, hi_open=True),
    _k("controller.adaptive", "form", "str", "-", "apriori", "RLS form: or `exact`", choices=("apriori", "exact")),
    _k("controller.adaptive", "fact", "str", "-", "auto", "RLS covariance factorisation: `ud` (Bierman), "
       "`full`; `auto`: ud in float, full in double", choices=("auto", "ud", "full")),
    _k("controller.adaptive", "bound", "str", "-", "reset", "covariance bound: `none`, `reset`, `scale`",
       choices=("none", "reset", "scale")),
    _k("controller.adaptive", "trace_max", "num", "-", 1e4, "covariance trace bound", **POS, hi=1e12),
    _k("controller.adaptive", "reset_sigma", "num", "-", 100.0, "covariance after a reset (σ I)", **POS, hi=1e12),
    _k("controller.adaptive", "dead_zone", "num", "rad/s", 0.0, "no update while abs(ε) <= it (0 = off)",
       **NONNEG, hi=1e6),
    _k("controller.adaptive", "init", "str", "-", "drive", "initial estimate: from the drive data or `zero`",
       choices=("drive", "zero")),
    _k("controller.adaptive", "learn_amp", "joint", "V", 0.0, "learning signal amplitude per joint",
       **NONNEG, hi=1e4),
    _k("controller.adaptive", "learn_time", "num", "s", 0.0, "learning signal on 0..learn_time", **NONNEG, hi=DAY),
    _k("controller.adaptive", "learn_hold", "int", "-", 1, "samples per learning-signal bit", lo=1, hi=1000),
    _k("controller.adaptive", "learn_closed", "bool", "-", False, "add the learning signal to the control "
       "law (else open loop)"),
    _k("controller.adaptive", "b0_range", "num", "-", 10.0, "b̂0 kept in [b0/range, b0 range]", lo=1.0,
       lo_open=True, hi=1e6),
    _k("controller.adaptive", "init_J_scale", "joint", "-", 1.0, "initial estimate from the crude drive model "
       "with its inertia J times this factor (thesis Fig. 5.10 runs A/B: perturbed initial estimates; "
       "the b̂0 interval stays around the unscaled model)", **POS, hi=1e3),
    _k("controller.adaptive", "coordinates", "str", "-", "motor", "coordinates the loop regresses on: "
       "`motor` (θ = n q, the measured motor shaft) or `joint` (q = θ/n, the thesis's y; the same "
       "measurements divided by the gear; F(0) = σ I, the dead zone and the trace bound then act in joint "
       "units: docs/theory.md §7)", choices=("motor", "joint")),
    # [trajectory]
    _k("trajectory", "start", "vec", "rad, rad, m", REQUIRED, "start configuration (or `start_cartesian`)",
       size=3, default_doc="required (or `start_cartesian`)", lo=-100.0, hi=100.0),
    _k("trajectory", "start_cartesian", "vec", "m", REQUIRED, "start gripper point (or `start`)", size=3,
       default_doc="required (or `start`)", lo=-100.0, hi=100.0),
    _k("trajectory", "segment", "list", "-", REQUIRED, "one or more `[[trajectory.segment]]`",
       default_doc="required"),
    # [[trajectory.segment]]
    _k("trajectory.segment", "kind", "str", "-", REQUIRED, "`line`, `joint_quintic`, `joint_trapezoid`, "
       "`accel`", choices=("line", "joint_quintic", "joint_trapezoid", "accel")),
    _k("trajectory.segment", "from", "vec", "m", None, "line: start point (must be where the arm is)",
       size=3, default_doc="where the arm is", lo=-100.0, hi=100.0),
    _k("trajectory.segment", "to", "vec", "m (line); rad, rad, m", REQUIRED, "end point or configuration",
       size=3, default_doc="required (not accel)", lo=-100.0, hi=100.0),
    _k("trajectory.segment", "t0", "num", "s", REQUIRED, "segment start", default_doc="required (not accel)",
       **NONNEG, hi=DAY),
    _k("trajectory.segment", "t1", "num", "s", REQUIRED, "segment end (> t0)",
       default_doc="required (not accel)", **NONNEG, hi=DAY),
    _k("trajectory.segment", "blend", "num", "-", 0.25, "joint_trapezoid: blend fraction, in (0, 0.5]",
       lo=0.0, lo_open=True, hi=0.5),
    _k("trajectory.segment", "joint", "int", "-", REQUIRED, "accel: the joint (from 1)", lo=1, hi=N_JOINTS,
       default_doc="required (accel)"),
    _k("trajectory.segment", "pieces", "list", "s, s, rad/s² (m/s²)", REQUIRED,
       "accel: [[t_a, t_b, acceleration], ...]", default_doc="required (accel)"),
    # [payload]
    _k("payload", "time", "num", "s", REQUIRED, "grasp instant (inside the run)", **NONNEG, hi=DAY),
    _k("payload", "mass", "num", "kg", REQUIRED, "cube mass", **POS, hi=1e4),
    _k("payload", "side", "num", "m", CUBE_SIDE, "cube side (centred on the gripper point)", **POS, hi=10.0),
    # [[disturbance]]
    _k("disturbance", "joint", "int", "-", REQUIRED, "the joint (from 1)", lo=1, hi=N_JOINTS),
    _k("disturbance", "time", "num", "s", REQUIRED, "start", **NONNEG, hi=DAY),
    _k("disturbance", "torque", "num", "N m (N)", REQUIRED, "joint-side torque (force), aiding the motion",
       lo=-1e6, hi=1e6),
    _k("disturbance", "until", "num", "s", math.inf, "end (after `time`)", **NONNEG),
)

TABLES: tuple[str, ...] = tuple(dict.fromkeys(k.table for k in KEYS))
"""Every table, in file order."""


def keys(table: str) -> dict[str, Key]:
    """The keys of one table, by name.

    Parameters
    ----------
    table : str
        Dotted table name, one of :data:`TABLES`.

    Returns
    -------
    dict of str to Key
    """
    out = {k.name: k for k in KEYS if k.table == table}
    if not out:
        raise KeyError(f"no scenario table {table!r} (tables: {', '.join(TABLES)})")
    return out


def key(path: str) -> Key:
    """The key at a dotted path (``"controller.omega_n"``)."""
    table, _, name = path.rpartition(".")
    return keys(table)[name]


def default_text(k: Key) -> str:
    """The default as ``docs/scenarios.md`` writes it."""
    d = k.default
    if d is REQUIRED and not k.default_doc:
        return "required"
    if d is None or d is REQUIRED:
        return k.default_doc
    if isinstance(d, bool):
        return "true" if d else "false"
    if isinstance(d, str):
        return f'"{d}"'
    if isinstance(d, float) and math.isinf(d):
        return "∞"
    if isinstance(d, list):
        return "[" + ", ".join(f"{x:g}" for x in d) + "]"
    return f"{d:g}"


def fmt(x: float) -> str:
    """A bound as the docs write it (``1e6``, ``0.5``, ``2^63 - 1``)."""
    if isinstance(x, int) and abs(x) > 1e6:
        return f"2^{x.bit_length()} - 1" if x == 2 ** x.bit_length() - 1 else f"{x:.3g}"
    return f"{x:g}".replace("e+0", "e").replace("e+", "e")


def interval(k: Key) -> str:
    """The bounds of a number as an interval (``(0, 1000]``, ``>= 0``, ``any``)."""
    if k.lo is None and k.hi is None:
        return "any"
    if k.hi is None:
        return f"{'>' if k.lo_open else '>='} {fmt(k.lo)}"  # type: ignore[arg-type]
    if k.lo is None:
        return f"{'<' if k.hi_open else '<='} {fmt(k.hi)}"
    return f"{'(' if k.lo_open else '['}{fmt(k.lo)}, {fmt(k.hi)}{')' if k.hi_open else ']'}"


def domain_text(k: Key) -> str:
    """The domain as the ``domain`` column of ``docs/scenarios.md`` writes it (also used in messages)."""
    if k.kind == "num":
        return ("integer " if k.integer else "") + f"finite, {interval(k)}"
    if k.kind == "int":
        return f"integer, {interval(k)}"
    if k.kind == "joint":
        if k.integer:
            return f"0 or integer in {interval(k)}" if k.zero_ok else f"integer in {interval(k)}"
        return f"finite, {interval(k)}"
    if k.kind == "vec":
        return f"{k.size} finite numbers, each {interval(k)}"
    if k.kind in ("str", "schemes"):
        return ", ".join(f"`{c}`" for c in k.choices) if k.choices else "text"
    if k.kind == "bool":
        return "true or false"
    if k.kind == "table":
        return "table"
    return "array"
