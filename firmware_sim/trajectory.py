"""Reference trajectories with analytic derivatives (joint side).

A ``Trajectory`` is a list of segments covering [0, duration]; between and after
segments the last position is held.  ``sample(t)`` returns joint position,
velocity, acceleration and jerk arrays of shape (len(t), n).

Segments:
* ``JointQuintic``     -- rest-to-rest quintic polynomial (continuous acceleration);
* ``JointTrapezoid``   -- trapezoidal velocity (accel / cruise / decel; jerk is zero
                          except for the impulses at the switching instants);
* ``JointAccelProfile``-- piecewise-constant acceleration of chosen joints
                          (thesis 5.4.1 bang-bang), integrated exactly;
* ``CartesianLine``    -- straight line of the gripper point with a quintic time
                          law, mapped through the arm's inverse kinematics;
                          q' = J^-1 p', q'' = J^-1 (p'' - J' q') (J of the arm).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from .keys import content_key

Arrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def quintic_law(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Normalised rest-to-rest quintic and its derivatives w.r.t. s in [0, 1].

    Parameters
    ----------
    s : numpy.ndarray
        Normalised time, clipped to [0, 1].

    Returns
    -------
    p, v, a, j : numpy.ndarray
        ``10 s³ − 15 s⁴ + 6 s⁵`` and its first three derivatives in s.
    """
    s = np.clip(s, 0.0, 1.0)
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    v = 30 * s**2 - 60 * s**3 + 30 * s**4
    a = 60 * s - 180 * s**2 + 120 * s**3
    j = 60 - 360 * s + 360 * s**2
    return p, v, a, j


def _check_interval(t0: float, t1: float, what: str) -> None:
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0 >= 0):
        raise ValueError(f"{what}: need 0 <= t0 < t1, got t0={t0!r}, t1={t1!r}")


@dataclass
class JointQuintic:
    """Rest-to-rest quintic from ``q_from`` to ``q_to`` on [t0, t1] (continuous acceleration).

    Parameters
    ----------
    q_from, q_to : sequence of float
        Start and end joint positions [rad or m], (n,).
    t0, t1 : float
        Start and end time [s], 0 <= t0 < t1.

    Raises
    ------
    ValueError
        For an invalid interval.
    """

    q_from: Sequence[float]
    q_to: Sequence[float]
    t0: float
    t1: float

    def __post_init__(self) -> None:
        _check_interval(self.t0, self.t1, "JointQuintic")

    def eval(self, t: np.ndarray, n: int) -> Arrays:
        """Position, velocity, acceleration and jerk of the segment at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s], (m,), inside the segment.
        n : int
            Number of joints.

        Returns
        -------
        q, qd, qdd, qddd : numpy.ndarray
            (m, n) each [rad or m, /s, /s², /s³].
        """
        q0, q1 = np.asarray(self.q_from, float), np.asarray(self.q_to, float)
        D = self.t1 - self.t0
        p, v, a, j = quintic_law((t - self.t0) / D)
        dq = q1 - q0
        return (q0 + np.outer(p, dq), np.outer(v, dq) / D, np.outer(a, dq) / D**2,
                np.outer(j * ((t >= self.t0) & (t <= self.t1)), dq) / D**3)

    def end(self, n: int) -> np.ndarray:
        """Joint position the segment ends at (held afterwards).

        Parameters
        ----------
        n : int
            Number of joints.

        Returns
        -------
        numpy.ndarray
            (n,) position [rad or m].
        """
        return np.asarray(self.q_to, float)


@dataclass
class JointTrapezoid:
    """Trapezoidal velocity from q_from to q_to on [t0, t1]; ``blend`` is the
    fraction of the duration spent accelerating (and decelerating), in (0, 0.5].

    Parameters
    ----------
    q_from, q_to : sequence of float
        Start and end joint positions [rad or m], (n,).
    t0, t1 : float
        Start and end time [s], 0 <= t0 < t1.
    blend : float
        Acceleration fraction of the duration [-], in (0, 0.5].

    Raises
    ------
    ValueError
        For an invalid interval or blend.
    """

    q_from: Sequence[float]
    q_to: Sequence[float]
    t0: float
    t1: float
    blend: float = 0.25

    def __post_init__(self) -> None:
        _check_interval(self.t0, self.t1, "JointTrapezoid")
        if not (0 < self.blend <= 0.5):
            raise ValueError(f"JointTrapezoid.blend must be in (0, 0.5], got {self.blend!r}")

    def eval(self, t: np.ndarray, n: int) -> Arrays:
        """Position, velocity, acceleration and jerk of the segment at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s], (m,), inside the segment.
        n : int
            Number of joints.

        Returns
        -------
        q, qd, qdd, qddd : numpy.ndarray
            (m, n) each [rad or m, /s, /s², /s³].
        """
        q0, q1 = np.asarray(self.q_from, float), np.asarray(self.q_to, float)
        D = self.t1 - self.t0
        tb = self.blend * D
        vmax_n = 1.0 / (D - tb)                 # normalised cruise speed
        a_n = vmax_n / tb
        tau = np.clip(t - self.t0, 0.0, D)
        s = np.where(tau < tb, 0.5 * a_n * tau**2,
                     np.where(tau <= D - tb, 0.5 * a_n * tb**2 + vmax_n * (tau - tb),
                              1.0 - 0.5 * a_n * (D - tau) ** 2))
        inside = (t >= self.t0) & (t <= self.t1)
        sd = np.where(tau < tb, a_n * tau, np.where(tau <= D - tb, vmax_n, a_n * (D - tau))) * inside
        sdd = np.where(tau < tb, a_n, np.where(tau <= D - tb, 0.0, -a_n)) * inside
        dq = q1 - q0
        return q0 + np.outer(s, dq), np.outer(sd, dq), np.outer(sdd, dq), np.zeros((t.size, dq.size))

    def end(self, n: int) -> np.ndarray:
        """Joint position the segment ends at (held afterwards).

        Parameters
        ----------
        n : int
            Number of joints.

        Returns
        -------
        numpy.ndarray
            (n,) position [rad or m].
        """
        return np.asarray(self.q_to, float)


@dataclass
class JointAccelProfile:
    """Start at ``q_from`` at rest; joint ``joint`` (0-based) follows the
    piecewise-constant acceleration ``pieces = [(t_a, t_b, acc), ...]``; the other
    joints hold.  Position and velocity are integrated exactly.

    Parameters
    ----------
    q_from : sequence of float
        Start joint positions [rad or m], (n,).
    joint : int
        The moving joint, 0-based.
    pieces : sequence of (t_a, t_b, acc)
        Ordered, disjoint intervals [s] of constant acceleration acc [rad/s² or m/s²].

    Raises
    ------
    ValueError
        For a malformed, invalid or unordered piece.
    """

    q_from: Sequence[float]
    joint: int
    pieces: Sequence[Sequence[float]]

    def __post_init__(self) -> None:
        last = 0.0
        for p in self.pieces:
            if len(p) != 3:
                raise ValueError(f"JointAccelProfile piece must be (t_a, t_b, acc), got {p!r}")
            _check_interval(float(p[0]), float(p[1]), "JointAccelProfile piece")
            if p[0] < last - 1e-12:
                raise ValueError(f"JointAccelProfile pieces must be ordered and disjoint, got {self.pieces!r}")
            last = float(p[1])

    @property
    def t0(self) -> float:
        """Start of the first piece [s]."""
        return float(self.pieces[0][0])

    @property
    def t1(self) -> float:
        """End of the last piece [s]."""
        return float(self.pieces[-1][1])

    def _integrate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos = np.zeros_like(t)
        vel = np.zeros_like(t)
        acc = np.zeros_like(t)
        v_end, p_end, t_end = 0.0, 0.0, 0.0
        for ta, tb, a in self.pieces:
            # coast from t_end to ta at v_end
            coast = (t >= t_end) & (t < ta)
            pos = np.where(coast, p_end + v_end * (t - t_end), pos)
            vel = np.where(coast, v_end, vel)
            p_a = p_end + v_end * (ta - t_end)
            on = (t >= ta) & (t < tb)
            dt = t - ta
            pos = np.where(on, p_a + v_end * dt + 0.5 * a * dt**2, pos)
            vel = np.where(on, v_end + a * dt, vel)
            acc = np.where(on, a, acc)
            D = tb - ta
            p_end, v_end, t_end = p_a + v_end * D + 0.5 * a * D**2, v_end + a * D, tb
        after = t >= t_end
        pos = np.where(after, p_end + v_end * (t - t_end), pos)
        vel = np.where(after, v_end, vel)
        return pos, vel, acc

    def eval(self, t: np.ndarray, n: int) -> Arrays:
        """Position, velocity, acceleration and jerk of the segment at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s], (m,), inside the segment.
        n : int
            Number of joints.

        Returns
        -------
        q, qd, qdd, qddd : numpy.ndarray
            (m, n) each [rad or m, /s, /s², /s³].
        """
        q0 = np.asarray(self.q_from, float)
        p, v, a = self._integrate(t)
        Q = np.tile(q0, (t.size, 1))
        V = np.zeros_like(Q)
        A = np.zeros_like(Q)
        Q[:, self.joint] += p
        V[:, self.joint] = v
        A[:, self.joint] = a
        return Q, V, A, np.zeros_like(Q)

    def end(self, n: int) -> np.ndarray:
        """Joint position the segment ends at (held afterwards).

        Parameters
        ----------
        n : int
            Number of joints.

        Returns
        -------
        numpy.ndarray
            (n,) position [rad or m].
        """
        q = np.asarray(self.q_from, float).copy()
        p, _, _ = self._integrate(np.array([self.t1]))
        q[self.joint] += p[0]
        return q


@dataclass
class CartesianLine:
    """Gripper straight line p_from -> p_to [m] on [t0, t1], quintic time law.

    ``ik(p) -> q`` and ``jac(q) -> J (3 x n)``, ``jdot_qd(q, qd) -> J' q'`` come
    from the arm (see ``firmware_sim.stanford``); unreachable points raise the
    arm's ValueError naming the point.

    Parameters
    ----------
    p_from, p_to : sequence of float
        Start and end gripper point [m], (3,).
    t0, t1 : float
        Start and end time [s], 0 <= t0 < t1.
    ik : callable
        ``p (m, 3) -> q (m, n)`` inverse kinematics.
    jac : callable
        ``q (m, n) -> J (m, 3, n)`` position Jacobian.
    jdot_qd : callable
        ``(q, qd) -> J' q'`` (m, 3).

    Raises
    ------
    ValueError
        For an invalid interval or a missing arm function.
    """

    p_from: Sequence[float]
    p_to: Sequence[float]
    t0: float
    t1: float
    ik: Callable[[np.ndarray], np.ndarray] = field(repr=False, default=None)  # type: ignore[assignment]
    jac: Callable[[np.ndarray], np.ndarray] = field(repr=False, default=None)  # type: ignore[assignment]
    jdot_qd: Callable[[np.ndarray, np.ndarray], np.ndarray] = field(repr=False, default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        _check_interval(self.t0, self.t1, "CartesianLine")
        if self.ik is None or self.jac is None or self.jdot_qd is None:
            raise ValueError("CartesianLine needs ik, jac and jdot_qd of the arm")

    def cartesian(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gripper point, velocity and acceleration along the line.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s], (m,).

        Returns
        -------
        p, pd, pdd : numpy.ndarray
            (m, 3) each [m, m/s, m/s²].
        """
        p0, p1 = np.asarray(self.p_from, float), np.asarray(self.p_to, float)
        D = self.t1 - self.t0
        s, sd, sdd, _ = quintic_law((t - self.t0) / D)
        inside = ((t >= self.t0) & (t <= self.t1)).astype(float)
        dp = p1 - p0
        return p0 + np.outer(s, dp), np.outer(sd * inside, dp) / D, np.outer(sdd * inside, dp) / D**2

    def eval(self, t: np.ndarray, n: int) -> Arrays:
        """Position, velocity, acceleration and jerk of the segment at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s], (m,), inside the segment.
        n : int
            Number of joints.

        Returns
        -------
        q, qd, qdd, qddd : numpy.ndarray
            (m, n) each [rad or m, /s, /s², /s³]; the jerk by finite differences.
        """
        p, pd, pdd = self.cartesian(t)
        q = self.ik(p)
        J = self.jac(q)
        qd = np.linalg.solve(J, pd[..., None])[..., 0]
        qdd = np.linalg.solve(J, (pdd - self.jdot_qd(q, qd))[..., None])[..., 0]
        jerk = np.gradient(qdd, t, axis=0) if t.size > 2 else np.zeros_like(qdd)
        return q, qd, qdd, jerk

    def end(self, n: int) -> np.ndarray:
        """Joint position the segment ends at (held afterwards).

        Parameters
        ----------
        n : int
            Number of joints.

        Returns
        -------
        numpy.ndarray
            (n,) position [rad or m].
        """
        return self.ik(np.asarray(self.p_to, float)[None, :])[0]


Segment = Any


@dataclass
class Trajectory:
    """Segments on [0, duration]; outside every segment the last position is held.

    Parameters
    ----------
    n : int
        Number of joints.
    q_start : numpy.ndarray
        (n,) position [rad or m] held before the first segment.
    segments : list
        ``JointQuintic``, ``JointTrapezoid``, ``JointAccelProfile`` or ``CartesianLine`` objects.
    duration : float
        Length of the trajectory [s].
    """

    n: int
    q_start: np.ndarray
    segments: list[Segment]
    duration: float

    def sample(self, t: np.ndarray) -> Arrays:
        """Joint position, velocity, acceleration and jerk at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            Times [s], (m,).

        Returns
        -------
        q, qd, qdd, qddd : numpy.ndarray
            (m, n) each [rad or m, /s, /s², /s³].
        """
        t = np.asarray(t, float)
        # a rebuilt scenario samples the same path again (the Cartesian line: IK and two solves per
        # sample): the last result is kept, keyed by the times and the values of every field
        # (the arm functions a segment calls by identity, held by the key)
        key = (t.shape, t.tobytes(), content_key(self))
        last = self.__dict__.get("_last_sample")
        if last is not None and last[0] == key:
            return tuple(x.copy() for x in last[1])  # type: ignore[return-value]
        out = self._sample(t)
        self.__dict__["_last_sample"] = (key, tuple(x.copy() for x in out))
        return out

    def _sample(self, t: np.ndarray) -> Arrays:
        Q = np.tile(np.asarray(self.q_start, float), (t.size, 1))
        V, A, Jk = np.zeros_like(Q), np.zeros_like(Q), np.zeros_like(Q)
        held = np.asarray(self.q_start, float)
        for seg in sorted(self.segments, key=lambda s: s.t0):
            Q[t >= seg.t0] = held
            m = (t >= seg.t0) & (t <= seg.t1)
            if m.any():
                q, v, a, j = seg.eval(t[m], self.n)
                Q[m], V[m], A[m], Jk[m] = q, v, a, j
            held = seg.end(self.n)
            Q[t > seg.t1] = held
            V[t > seg.t1] = 0.0
            A[t > seg.t1] = 0.0
            Jk[t > seg.t1] = 0.0
        return Q, V, A, Jk
