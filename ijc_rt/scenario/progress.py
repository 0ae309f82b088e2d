"""The progress line of a scenario run, from its first step: building, allocating, running.

A long scenario spends as long building (the desired path, the inertia averaged along it, the
computed-torque feedforward) as running; a bar that starts with the control loop leaves the
user without a sign of life for the whole build.  :class:`RunProgress` is one line on stderr
that names the phase, the fraction done and the time left in that phase:

    default: feedforward [###########                   ]  37.5%  eta 4.1 s

It is drawn once ``min_time`` has passed since the run started (short runs print nothing) and
redrawn at most every ``every`` seconds; :meth:`close` ends the line with the elapsed time.
The work of a phase is counted in samples, so the bar moves as the build works through its
chunks (:func:`ijc_rt.scenario.build.build`) and as the rig steps (:meth:`tick`).

A line redrawn with carriage returns belongs on a terminal: on the default stream it is drawn
only when stderr is one (a log file gets no ``\r`` debris).  Used as a context manager it wraps
:func:`warnings.showwarning` so that a warning raised mid-run first ends the progress line and
then prints on a line of its own.
"""
from __future__ import annotations

import sys
import time
import warnings
from typing import Any, Callable, TextIO

#: width of the bar [characters]
WIDTH = 30


class RunProgress:
    """One progress line for every phase of a run.

    Parameters
    ----------
    label : str
        What runs (the scenario name), first on the line.
    stream : file, optional
        Where the line goes (default ``sys.stderr``).
    min_time : float
        Seconds after the start before anything is drawn [s].
    every : float
        Least time between two redraws [s].
    clock : callable
        ``() -> seconds``; :func:`time.perf_counter` by default (tests pass their own).
    """

    def __init__(self, label: str, stream: TextIO | None = None, min_time: float = 0.5, every: float = 0.1,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.label, self.stream = label, stream if stream is not None else sys.stderr
        #: drawing at all: always on a given stream, on stderr only when it is a terminal
        self.enabled = stream is not None or bool(getattr(sys.stderr, "isatty", lambda: False)())
        self.min_time, self.every, self.clock = min_time, every, clock
        self.t0 = clock()
        self.shown = False
        self.phases: list[str] = []          # the phases in the order they started
        self._name, self._total, self._done = "", 0, 0
        self._t_phase = self.t0
        self._last = -float("inf")
        self._shown_before: Callable[..., None] = warnings.showwarning

    def phase(self, name: str, total: int = 0) -> None:
        """Start phase ``name`` of ``total`` units of work (0: no fraction, elapsed time only)."""
        self._name, self._total, self._done = name, max(int(total), 0), 0
        self._t_phase = self.clock()
        self.phases.append(name)
        self._draw(force=True)

    def advance(self, n: int = 1) -> None:
        """``n`` more units of the current phase are done."""
        self._done += int(n)
        self._draw()

    def tick(self, k: int) -> None:
        """The rig is about to run step ``k`` (0-based) of the current phase (``on_tick`` hook;
        looks at the clock every 64 steps only)."""
        if k & 63:
            return
        self._done = k
        self._draw()

    def update(self, k: int) -> None:
        """Step ``k`` (0-based) of the current phase is done: the progress-bar protocol of
        :func:`firmware_sim.rig.run_loop`, which calls it from both rig paths (fused and reference)."""
        self.tick(k + 1)

    def line(self) -> str:
        """The current line (without the carriage return)."""
        now = self.clock()
        head = f"{self.label}: {self._name}"
        if self._total <= 0:
            return f"{head} ... {now - self._t_phase:.1f} s"
        frac = min(max(self._done / self._total, 0.0), 1.0)
        bar = "#" * int(WIDTH * frac)
        el = now - self._t_phase
        eta = f"eta {el * (1 - frac) / frac:.1f} s" if frac > 0 else "eta ?"
        return f"{head} [{bar:<{WIDTH}}] {100 * frac:5.1f}%  {eta}"

    def __enter__(self) -> "RunProgress":
        self._shown_before = warnings.showwarning

        def show(*args: Any, **kw: Any) -> None:
            self.clear()
            self._shown_before(*args, **kw)
        warnings.showwarning = show  # type: ignore[assignment]
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        warnings.showwarning = self._shown_before  # type: ignore[assignment]
        if exc_type is None:
            self.close()
        elif self.shown:                  # interrupted or failed: keep where it was, end the line
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False

    def clear(self) -> None:
        """Blank the line drawn so far (before something else prints); the next draw redraws it."""
        if self.shown:
            self.stream.write("\r" + " " * 79 + "\r")
            self.stream.flush()
            self._last = -float("inf")

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = self.clock()
        if now - self.t0 < self.min_time or (not force and now - self._last < self.every):
            return
        self._last = now
        self.shown = True
        self.stream.write(f"\r{self.line():<79}")
        self.stream.flush()

    def close(self) -> None:
        """End the line with the total elapsed time (when it was drawn at all); idempotent."""
        if self.shown:
            self.stream.write(f"\r{f'{self.label}: done in {self.clock() - self.t0:.1f} s':<79}\n")
            self.stream.flush()
            self.shown = False


def chain(*hooks: Callable[[int], Any] | None) -> Callable[[int], None] | None:
    """One ``on_tick(k)`` hook calling each given hook in order (None when none is given)."""
    hs = [h for h in hooks if h is not None]
    if not hs:
        return None
    if len(hs) == 1:
        return hs[0]

    def both(k: int) -> None:
        for h in hs:
            h(k)
    return both
