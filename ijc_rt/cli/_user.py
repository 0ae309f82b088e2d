"""The user boundary of ``ijc-rt``: input errors, optional extras, output paths, warnings.

Everything a subcommand needs to refuse bad input *before* a run and to report problems in one
line: :class:`UserError` (exit 2), :func:`require_extra` (a missing optional dependency named with
the extra that installs it), :func:`output_file` / :func:`output_dir` (parent folders created and
checked for writability up front) and :class:`WarningLog` (one clean line per warning kind).
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import tempfile
import sys
import warnings
from pathlib import Path
from typing import Any, Callable

#: optional module -> the extra of ``pyproject.toml`` that installs it
EXTRAS: dict[str, str] = {"matplotlib": "plot", "control": "control", "scipy": "test", "sympy": "test",
                          "pdoc": "docs", "hypothesis": "test", "pyarrow": "sweep", "dask": "sweep",
                          "distributed": "sweep", "fmpy": "fmu"}


class UserError(Exception):
    """Bad input or environment: ``ijc-rt`` prints the message in one line and exits 2."""


class MissingExtra(UserError):
    """An optional dependency is not installed (the message names the extra)."""

    def __init__(self, module: str, what: str = "", alt: str = "") -> None:
        self.module = module
        extra = EXTRAS.get(module)
        fix = f"pip install 'ijc_rt[{extra}]'" if extra else f"pip install {module}"
        super().__init__(f"{what + ' needs ' if what else ''}{module}, which is not installed: {fix}"
                         + (f" ({alt})" if alt else ""))


def require_extra(module: str, what: str = "", alt: str = "") -> None:
    """Raise :class:`MissingExtra` unless ``module`` can be imported (checked without importing it);
    ``what`` names what needs it, ``alt`` an alternative (``or run with --no-plots``)."""
    if importlib.util.find_spec(module) is None:
        raise MissingExtra(module, what, alt)


def _writable_dir(d: Path, option: str, shown: str) -> None:
    try:
        d.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise UserError(f"{option} {shown}: {d} exists and is not a folder") from None
    except OSError as exc:
        raise UserError(f"{option} {shown}: cannot create the folder {d}: {exc.strerror}") from None
    if not d.is_dir():
        raise UserError(f"{option} {shown}: {d} exists and is not a folder")
    if not os.access(d, os.W_OK | os.X_OK):
        raise UserError(f"{option} {shown}: the folder {d} is not writable")
    # os.access says yes to root everywhere (and /proc, read-only mounts): create a probe file
    try:
        fd, probe = tempfile.mkstemp(prefix=".ijc-rt-probe-", dir=d)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"{option} {shown}: cannot write in the folder {d}: {exc.strerror}") from None


def output_file(path: str, option: str) -> str:
    """Check an output file of ``option`` before the run: create its parent folders, check that
    the folder is writable and that ``path`` is not a folder.  Returns ``path``."""
    p = Path(path)
    if p.is_dir():
        raise UserError(f"{option} {path}: is a folder, expected a file name")
    _writable_dir(p.parent if str(p.parent) else Path("."), option, path)
    if p.exists() and not os.access(p, os.W_OK):
        raise UserError(f"{option} {path}: the file exists and is not writable")
    return path


def plot_formats() -> dict[str, str]:
    """Extension -> description of every format matplotlib's non-interactive canvas saves."""
    from matplotlib.backend_bases import FigureCanvasBase

    return dict(FigureCanvasBase.get_supported_filetypes())


def plot_file(path: str, option: str = "--plot") -> str:
    """Check a ``--plot`` file name before the run and return the name the plot will have.

    An empty name is refused; a name without an extension gets ``.png`` (what matplotlib would
    write, said up front so that the message names the real file); an extension matplotlib
    cannot write is refused with the list of those it can; then :func:`output_file`.
    Needs matplotlib (:func:`require_extra` names the extra when it is missing).
    """
    if not path.strip():
        raise UserError(f"{option} {path!r}: expected a file name such as out/plot.png")
    require_extra("matplotlib", option)
    if path.endswith(("/", os.sep)) or Path(path).name in ("", ".", "..") or Path(path).is_dir():
        raise UserError(f"{option} {path}: is a folder, expected a file name such as out/plot.png")
    suffix = Path(path).suffix
    if not suffix or suffix == ".":
        path = path.rstrip(".") + ".png"
        suffix = ".png"
    fmts = plot_formats()
    if suffix[1:].lower() not in fmts:
        raise UserError(f"{option} {path}: matplotlib cannot write '{suffix}' files "
                        f"(it writes {', '.join('.' + k for k in sorted(fmts))})")
    return output_file(path, option)


def output_dir(path: str, option: str) -> str:
    """Check an output folder of ``option`` before the run (created, writable).  Returns ``path``."""
    _writable_dir(Path(path), option, path)
    return path


class LineTrackingStream:
    """A text stream proxy that remembers whether its last write ended a line.

    A progress bar redraws its line with ``\\r`` and leaves it open; a message written then
    would be glued to the bar.  :func:`fresh_line` ends such an open line first, so every
    warning and error of ``ijc-rt`` starts a line of its own whatever was drawn before.
    Everything else (``isatty``, ``fileno``, ``encoding``...) is the wrapped stream's.
    """

    def __init__(self, raw: Any) -> None:
        self.raw = raw
        self.midline = False

    def write(self, s: str) -> int:
        """Write ``s`` to the wrapped stream and note whether the line is left open."""
        n = self.raw.write(s)
        if s:
            self.midline = not s.endswith("\n")
        return n

    def __getattr__(self, name: str) -> Any:
        return getattr(self.raw, name)


def fresh_line(stream: Any = None) -> None:
    """End the open line of ``stream`` (default ``sys.stderr``) if a :class:`LineTrackingStream`
    says one is open (a progress bar); a no-op on any other stream."""
    stream = sys.stderr if stream is None else stream
    if getattr(stream, "midline", False):
        stream.write("\n")


class WarningLog:
    """Collects the warnings of a command: one clean line each, once per kind.

    Installed as ``warnings.showwarning`` by :func:`ijc_rt.cli.main`; a warning carrying a
    ``kind`` attribute (:class:`firmware_sim.plant.PlantLimitWarning`) is deduplicated by that
    kind, any other by its category and text.  Lines go to stderr unless ``quiet``, each on a
    line of its own (used as a context manager, stderr is a :class:`LineTrackingStream` for the
    command, so a line a progress bar left open is ended first); every entry is kept in
    :attr:`entries` for ``--json``.  The log is per command: nothing an earlier command or
    warning filter of the process left behind changes what it prints.
    """

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet
        self.entries: list[dict[str, Any]] = []
        self._seen: set[tuple[str, str]] = set()

    def add(self, w: Warning | str, category: type[Warning] = UserWarning) -> None:
        """Record one warning (``w`` an instance or a message)."""
        msg = str(w)
        kind = str(getattr(w, "kind", "") or f"{category.__name__}:{msg}")
        key = (category.__name__, kind)
        if key in self._seen:
            return
        self._seen.add(key)
        entry: dict[str, Any] = {"kind": kind, "category": category.__name__, "message": msg}
        fields = getattr(w, "fields", None)
        if isinstance(fields, dict):
            entry.update(fields)
        self.entries.append(entry)
        if not self.quiet:
            fresh_line()
            print(f"warning: {msg}", file=sys.stderr)

    def showwarning(self, message: Warning | str, category: type[Warning], _filename: str, _lineno: int,
                    _file: Any = None, _line: str | None = None) -> None:
        """A drop-in for :func:`warnings.showwarning` (called positionally; where the warning
        came from is not shown: one clean line)."""
        self.add(message, category)

    def install(self) -> "WarningLog":
        """Route :mod:`warnings` through :meth:`showwarning` (every occurrence reaches it)."""
        warnings.simplefilter("always")
        warnings.showwarning = self.showwarning  # type: ignore[assignment]
        return self

    def __enter__(self) -> "WarningLog":
        """:meth:`install` and track stderr's open line (inside ``warnings.catch_warnings()``)."""
        self._stderr = sys.stderr
        sys.stderr = LineTrackingStream(sys.stderr)  # type: ignore[assignment]
        return self.install()

    def __exit__(self, *exc: object) -> None:
        fresh_line()
        sys.stderr = self._stderr

def add_report_options(p: argparse.ArgumentParser, out: str, quiet_help: str) -> None:
    """The options of a report command (``compare``, ``adaptive-report``): ``--out``, ``--no-plots``,
    ``--quiet``."""
    p.add_argument("--out", default=out, help=f"output folder (default {out})")
    p.add_argument("--no-plots", action="store_true", help="no PNGs (the report then links none)")
    p.add_argument("--quiet", action="store_true", help=quiet_help)


def write_report(a: argparse.Namespace, command: str, run: Callable[[], str]) -> int:
    """A report command: check matplotlib (unless ``--no-plots``) and ``--out`` before anything
    runs, run ``run() -> Markdown text``, print it (unless ``--quiet``), say where it went; exit 0."""
    if not a.no_plots:
        require_extra("matplotlib", f"{command} (its plots)", "or run with --no-plots")
    output_dir(a.out, "--out")
    text = run()
    if not a.quiet:
        print(text)
    print(f"report written to {a.out}/report.md", file=sys.stderr)
    return 0


def write_output(out: str, text: str, option: str) -> None:
    """Write ``text`` to ``out`` (checked before by :func:`output_file`), or to standard output when
    ``out`` is ``-``; a file goes through a temporary file in its folder (never half written)."""
    if out == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    d = os.path.dirname(os.path.abspath(out))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ijc-rt-out-", dir=d)
    except OSError as exc:
        raise UserError(f"{option} {out}: cannot write in {d}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
