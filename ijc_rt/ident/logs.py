"""Joint logs for identification: read (CSV or Parquet), check, convert units.

A log has one row per control period and the columns ``t`` [s], ``u`` [V] (the voltage the
amplifier applied over the period that starts at ``t``), ``q`` (motor position at ``t``: [rad],
or encoder counts with ``cpr``) and optionally ``v`` [rad/s].  :func:`check` refuses, in one
line naming the column and the row, what would make the identification silently wrong:
non-finite values, time that does not increase, gaps, a saturated voltage, a log too short, a
constant input, positions that look like counts or degrees.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: accepted spellings of each column (first match wins)
ALIASES = {"t": ("t", "time", "time_s"), "u": ("u", "voltage", "u_applied", "v_cmd"),
           "q": ("q", "pos", "position", "q_meas", "counts"), "v": ("v", "vel", "velocity", "qd")}
#: fewest samples a log must have: 40 periods per parameter (5).  A relay experiment on the
#: Stanford joint 1 stops after ~230 periods and its 330-row log (with the 100-period tail) gives
#: k_m and T_m within 0.3 % of a 2 000-row PRBS identification (docs/tuning.md)
MIN_SAMPLES = 200


class LogError(ValueError):
    """A log that cannot be identified from, with the column and row named."""


@dataclass
class JointLog:
    """A checked log, positions in rad.

    Attributes
    ----------
    t, u, q : ndarray
        Time [s], voltage [V], motor position [rad].
    v : ndarray or None
        Motor velocity [rad/s] when logged.
    T : float
        The sample period [s] (median of the time steps).
    source : str
        Where it came from.
    """

    t: np.ndarray
    u: np.ndarray
    q: np.ndarray
    v: np.ndarray | None
    T: float
    source: str


def _columns(names: list[str], src: str) -> dict[str, int]:
    low = [n.strip().lower() for n in names]
    out: dict[str, int] = {}
    for key, al in ALIASES.items():
        for a in al:
            if a in low:
                out[key] = low.index(a)
                break
    missing = [k for k in ("t", "u", "q") if k not in out]
    if missing:
        raise LogError(f"{src}: no column {missing[0]!r} (accepted names: {', '.join(ALIASES[missing[0]])}; "
                       f"the file has {', '.join(names) or 'none'})")
    return out


def read(path: str | Path) -> dict[str, np.ndarray]:
    """The raw columns ``t``, ``u``, ``q`` (and ``v``) of a CSV or Parquet file (no checks)."""
    p = Path(path)
    if not p.is_file():
        raise LogError(f"{p}: no such file")
    if p.suffix.lower() in (".parquet", ".pq"):
        try:
            import pyarrow.parquet as pq
        except ImportError:
            raise LogError(f"{p}: reading Parquet needs pyarrow (pip install 'ijc_rt[sweep]'), "
                           "or write the log as CSV") from None
        try:
            tab = pq.read_table(p)
        except Exception as exc:      # pyarrow raises several types for a damaged file
            raise LogError(f"{p}: not a readable Parquet file ({exc})") from None
        names = list(tab.column_names)
        idx = _columns(names, str(p))
        return {k: np.asarray(tab.column(names[i]).to_numpy(zero_copy_only=False), float) for k, i in idx.items()}
    with open(p, newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise LogError(f"{p}: empty file")
    idx = _columns(rows[0], str(p))
    out: dict[str, np.ndarray] = {}
    for k, i in idx.items():
        col = np.empty(len(rows) - 1)
        for r, row in enumerate(rows[1:]):
            try:
                col[r] = float(row[i])
            except (ValueError, IndexError):
                raise LogError(f"{p}: column {rows[0][i]!r}, row {r + 1}: "
                               f"{row[i] if i < len(row) else '(missing)'!r} is not a number") from None
        out[k] = col
    return out


def check(cols: dict[str, np.ndarray], source: str = "<log>", cpr: float | None = None,
          u_max: float | None = None) -> JointLog:
    """Check raw columns and convert them: see the module text for what is refused.

    Parameters
    ----------
    cols : dict
        ``t``, ``u``, ``q`` (and ``v``) arrays.
    source : str
        Name for the messages.
    cpr : float, optional
        Encoder counts per motor revolution when ``q`` is in counts.
    u_max : float, optional
        The amplifier's limit [V]; samples at it count as saturated.

    Raises
    ------
    LogError
    """
    t, u, q = (np.asarray(cols[k], float) for k in ("t", "u", "q"))
    v = np.asarray(cols["v"], float) if "v" in cols else None
    n = len(t)
    for name, x in (("t", t), ("u", u), ("q", q)) + ((("v", v),) if v is not None else ()):
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise LogError(f"{source}: column {name!r}, row {bad[0] + 1}: {float(x[bad[0]])!r} is not finite")
    if n < MIN_SAMPLES:
        raise LogError(f"{source}: {n} rows; identification needs at least {MIN_SAMPLES} "
                       f"(at T = 10 ms: {MIN_SAMPLES * 0.01:g} s of data)")
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    if back.size:
        raise LogError(f"{source}: column 't', row {back[0] + 2}: time {t[back[0] + 1]!r} does not increase "
                       f"(previous {t[back[0]]!r})")
    T = float(np.median(dt))
    gap = np.flatnonzero(np.abs(dt - T) > 0.01 * T)
    if gap.size:
        raise LogError(f"{source}: column 't', row {gap[0] + 2}: step {dt[gap[0]]:.6g} s, not the period "
                       f"{T:.6g} s (a gap or jitter over 1 %); identification needs a fixed-rate log")
    if cpr is not None:
        if not (math.isfinite(cpr) and cpr > 0):
            raise LogError(f"--cpr must be a positive number, got {cpr!r}")
        q = q * (2 * math.pi / cpr)
    else:
        span = float(np.max(q) - np.min(q))
        if np.all(q == np.round(q)) and span > 50:
            raise LogError(f"{source}: column 'q' holds integers spanning {span:g}: these look like encoder "
                           "counts; pass --cpr (counts per motor revolution)")
    su = float(np.std(u))
    if su <= 1e-9 * max(1.0, float(np.max(np.abs(u)))):
        raise LogError(f"{source}: column 'u' is constant ({u[0]!r} V): a constant input cannot tell gain from "
                       "offset; excite the joint (ijc-rt excite)")
    if u_max is not None:      # without the amplifier's limit a PRBS at +-A is not saturation
        at = np.abs(u) >= u_max * (1 - 1e-6)
        run = _longest_run(at)
        if run[1]:
            raise LogError(f"{source}: column 'u', row {run[0] + 1}: the voltage reaches the limit {u_max:g} V for "
                           f"{run[1]} rows ({100 * float(np.mean(at)):.1f} % of the log): the amplifier saturated "
                           "and the log no longer says what the motor saw; lower the excitation amplitude")
    return JointLog(t, u, q, v, T, source)


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    """(start, length) of the longest run of True in ``mask``."""
    d = np.diff(np.concatenate(([0], np.asarray(mask, int), [0])))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if not starts.size:
        return 0, 0
    i = int(np.argmax(ends - starts))
    return int(starts[i]), int(ends[i] - starts[i])


def load(path: str | Path, cpr: float | None = None, u_max: float | None = None) -> JointLog:
    """:func:`read` then :func:`check`."""
    return check(read(path), str(path), cpr=cpr, u_max=u_max)


def write_csv(path: str | Path, t: np.ndarray, u: np.ndarray, q: np.ndarray, v: np.ndarray | None = None,
              header_lines: tuple[str, ...] = ()) -> None:
    """Write a log in the format :func:`read` reads (``#`` comment lines first)."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        for h in header_lines:
            fh.write(f"# {h}\n")
        w = csv.writer(fh)
        w.writerow(["t", "u", "q"] + (["v"] if v is not None else []))
        for i in range(len(t)):
            row = [f"{t[i]:.6f}", repr(float(u[i])), repr(float(q[i]))]
            if v is not None:
                row.append(repr(float(v[i])))
            w.writerow(row)
