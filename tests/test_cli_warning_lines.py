"""Issue 18: a warning of ``ijc-rt`` is one clean line whatever was drawn on stderr before it.

The fresh-clone failure of ``test_cli_boundary.py::test_plant_limit_warning_one_clean_line_once_and_in_json``
was a race with the progress bar: ``ijc-rt run`` draws its bar (``\\r...``, line left open) once a
run has taken 1 s, so on a loaded machine (or after earlier test files in the same process) the
joint-limit warning at t = 0.78 s was written onto the bar's line and no stderr line started with
``warning:``.  These tests draw the bar from the first step, so the race is always lost, and check
that every warning and error starts a line of its own.
"""
from __future__ import annotations

import io
import warnings
from typing import Any

import pytest

import firmware_sim.rig as rig
from ijc_rt import cli
from ijc_rt.cli._user import LineTrackingStream, WarningLog, fresh_line


@pytest.fixture
def bar_from_first_step(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every progress line is drawn at once (min_time 0, every redraw) instead of after 0.5 s, and
    on the captured stderr although it is not a terminal: the rig's own bar and the CLI's run line."""
    import sys

    import ijc_rt.scenario.runner as runner

    real = rig.Progress
    real_run = runner.RunProgress

    def eager(total: int, label: str = "", stream: Any = None, min_time: float = 1.0) -> Any:
        return real(total, label, stream, min_time=0.0)

    def eager_run(label: str, stream: Any = None, min_time: float = 0.5, **kw: Any) -> Any:
        return real_run(label, stream=sys.stderr, min_time=0.0, every=0.0)

    monkeypatch.setattr(rig, "Progress", eager)
    monkeypatch.setattr(runner, "RunProgress", eager_run)


def test_warning_after_open_progress_bar_is_its_own_line(bar_from_first_step: None,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli.main(["run", "centralized_op_space_pd"])
    err = capsys.readouterr().err
    assert rc == 0
    assert "%  eta" in err, "the progress line was not drawn: this test would not test anything"
    warn = [ln for ln in err.split("\n") if "warning:" in ln]
    assert len(warn) == 1, err
    assert warn[0].startswith("warning: joint 3 left its stroke"), repr(warn[0])
    assert err.endswith("\n")


def test_same_warning_printed_by_every_command_of_the_process(capsys: pytest.CaptureFixture[str]) -> None:
    """Nothing a command left behind (warning filters, registries, a plant's per-joint memory)
    swallows the next command's warning: the same run three times prints it each time."""
    seen = []
    for _ in range(3):
        assert cli.main(["run", "centralized_op_space_pd"]) == 0
        seen.append([ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("warning:")])
    assert len(seen[0]) == 1 and seen == [seen[0]] * 3


def test_line_tracking_stream_and_fresh_line() -> None:
    raw = io.StringIO()
    s = LineTrackingStream(raw)
    fresh_line(s)
    assert raw.getvalue() == ""                       # nothing open: nothing written
    s.write("\rbar [###   ] 50%")
    assert s.midline
    fresh_line(s)
    s.write("warning: x\n")
    assert not s.midline
    fresh_line(s)
    assert raw.getvalue() == "\rbar [###   ] 50%\nwarning: x\n"
    assert s.getvalue() == raw.getvalue()             # everything else is the wrapped stream's
    fresh_line(io.StringIO("open"))                   # a plain stream: a no-op, no error


def test_warning_log_context_restores_stderr() -> None:
    import sys

    before = sys.stderr
    with warnings.catch_warnings(), WarningLog(quiet=True) as log:
        assert isinstance(sys.stderr, LineTrackingStream)
        warnings.warn("x", RuntimeWarning)
    assert sys.stderr is before
    assert [e["message"] for e in log.entries] == ["x"]
