"""Regenerate the measured regions of docs/tuning.md (``python docs/gen_tuning_md.py [--check]``).

Each region ``<!-- gen:NAME -->`` ... ``<!-- /gen:NAME -->`` holds the real output of a command of
the walk-through, run here in a temporary folder, or a table measured by the same code the tests
use.  ``--check`` exits 1 when the document differs from a fresh run (tests/test_tuning_doc.py).
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "tuning.md"
sys.path.insert(0, str(ROOT))


def _cli(argv: list[str]) -> str:
    """``ijc-rt ARGV`` in-process: its stdout and stderr, as a user sees them, and the exit code."""
    from ijc_rt.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    text = out.getvalue() + err.getvalue()
    return f"$ ijc-rt {' '.join(argv)}\n{text}" + ("" if text.endswith("\n") else "\n") + f"(exit {rc})\n"


def _tables() -> dict[str, str]:
    from ijc_rt import scenario as S
    from ijc_rt.core.relay import RelayConfig
    from ijc_rt.ident.excite import play, signal
    from ijc_rt.ident.logs import check
    from ijc_rt.ident.model import fit
    from ijc_rt.ident.relay import run_relay
    from ijc_rt.ident.report import identify
    import dataclasses

    s = S.load(S.resolve("default"))
    s = s.replace(sensors=dataclasses.replace(s.sensors, pos_noise=5e-4, vel_noise=0.05, seed=7))
    rows = ["| joint | b_jj at the hold pose | k_m true | k_m identified [95 % interval] | error | "
            "T_m true [s] | T_m identified [95 % interval] | error | held-out fit |", "|---|---|---|---|---|---|---|---|---|"]
    rrows = ["| joint | relay period [s] | amplitude [motor rad] | K_u [V/rad] | k_m from the relay log | "
             "vs PRBS | T_m from the relay log [s] | vs PRBS |", "|---|---|---|---|---|---|---|---|"]
    cover = []
    for j in range(3):
        pl = play(s, j, signal("prbs", 1500, s.T, 10.0, bit=3))
        r = identify(check({"t": pl.t, "u": pl.u, "q": pl.q}, "sim"))
        b = np.ones(3)
        b[j] = pl.link_inertia
        kt, Tt = (float(x[j]) for x in s.drives.first_order(b, friction=True))
        p = r["parameters"]
        k, klo, khi = p["k_m"]["value"], *p["k_m"]["interval95"]
        T, tlo, thi = p["T_m"]["value"], *p["T_m"]["interval95"]
        rows.append(f"| {j + 1} | {pl.link_inertia:.4g} | {kt:.5g} | {k:.5g} [{klo:.5g}, {khi:.5g}] | "
                    f"{100 * (k / kt - 1):+.2f} % | {Tt:.5g} | {T:.5g} [{tlo:.5g}, {thi:.5g}] | "
                    f"{100 * (T / Tt - 1):+.2f} % | {r['fit_percent']:.1f} % |")
        cover += [f"joint {j + 1} {nm} {'covers' if lo <= tv <= hi else 'misses'} the true value"
                  for nm, lo, hi, tv in (("k_m", klo, khi, kt), ("T_m", tlo, thi, Tt))]
        rr = run_relay(s, j, RelayConfig(d=10.0, u_max=150.0, hyst=5.0, e_max=200.0, max_steps=1500, tol=0.02))
        fr = fit(rr.u, rr.q, s.T)
        rrows.append(f"| {j + 1} | {rr.period:.4g} | {rr.amplitude:.4g} | {rr.K_u:.4g} | {fr.k_m:.5g} | "
                     f"{100 * (fr.k_m / k - 1):+.2f} % | {fr.T_m:.5g} | {100 * (fr.T_m / T - 1):+.2f} % |")
    return {"ident-table": "\n".join(rows) + "\n\nIntervals: " + "; ".join(cover) + ".\n",
            "relay-table": "\n".join(rrows) + "\n", "tuned-table": _tuned(s)}


def _tuned(s0: object) -> str:
    """thesis 5.2: servos designed on the identified drives vs on the true drives (same scheme,
    zeta, omega_n; the true drives at the start pose, where the experiments ran)."""
    import dataclasses
    from ijc_rt import scenario as S
    from ijc_rt.core.servo import ServoBank
    from ijc_rt.ident.excite import play, signal
    from ijc_rt.ident.logs import check
    from ijc_rt.ident.report import identify
    from ijc_rt.ident.tune import tune

    s = S.load(S.resolve("thesis_5_2"))
    s = s.replace(sensors=dataclasses.replace(s.sensors, pos_noise=5e-4, vel_noise=0.05, seed=7),
                  controller=s.controller.replace(inertia_average="start"))
    cfgs = []
    for j in range(3):
        pl = play(s, j, signal("prbs", 1500, s.T, 10.0, bit=3))
        r = identify(check({"t": pl.t, "u": pl.u, "q": pl.q}, "sim"))
        cfgs.append(tune(s, j, r["fit"], omega_n=float(s.controller.omega_n[j])).config)
    true_run = S.run(s, progress=False)
    tuned = S.run(s, progress=False, servo_factory=lambda flat: ServoBank(cfgs, precision=s.controller.precision))
    rows = ["| joint | max error, designed on the true drive | designed on the identified drive | ratio |",
            "|---|---|---|---|"]
    for j, unit in enumerate(S.JOINT_UNITS):
        a, b = true_run.metrics[j]["max_abs_err"], tuned.metrics[j]["max_abs_err"]
        rows.append(f"| {j + 1} | {a:.4g} {unit} | {b:.4g} {unit} | {b / a:.3f} |")
    return "\n".join(rows) + "\n"


def regions() -> dict[str, str]:
    """Every generated region's body."""
    old = os.getcwd()
    with tempfile.TemporaryDirectory() as d:
        os.chdir(d)
        try:
            out = {
                "excite-csv": _cli(["excite", "--amplitude", "10", "--duration", "20", "-o", "prbs.csv"])
                + "$ head -4 prbs.csv\n" + "".join(open("prbs.csv").readlines()[:4]),
                "excite-run": _cli(["excite", "--run", "default", "--joint", "1", "--amplitude", "10",
                                    "--duration", "20", "--counts", "-o", "j1.csv"])
                + "$ head -5 j1.csv\n" + "".join(open("j1.csv").readlines()[:5]),
                "identify": _cli(["identify", "j1.csv", "--cpr", "4096"]),
                "identify-counts": _cli(["identify", "j1.csv"]),
                "relay": _cli(["excite", "--kind", "relay", "--run", "default", "--joint", "1", "--amplitude", "10",
                               "--hyst", "5", "--duration", "15", "-o", "r1.csv"])
                + _cli(["identify", "r1.csv"]),
                "tune": _cli(["tune", "j1.csv", "--cpr", "4096", "--scenario", "default", "--joint", "1",
                              "-o", "joint_config.h"])
                + "$ grep -n 'tuned\\|identified' joint_config.h\n"
                + "".join(f"{i + 1}:{ln}" for i, ln in enumerate(open("joint_config.h").readlines())
                          if "tuned" in ln or "identified" in ln),
            }
        finally:
            os.chdir(old)
    out = {k: "```\n" + v.replace(str(Path(tempfile.gettempdir())), "/tmp") + "```\n" for k, v in out.items()}
    out.update(_tables())
    return out


def rewrite(text: str, bodies: dict[str, str]) -> str:
    """``text`` with every generated region replaced by its body."""
    def sub(m: re.Match) -> str:
        name = m.group(1)
        return f"<!-- gen:{name} -->\n{bodies[name]}<!-- /gen:{name} -->"
    return re.sub(r"<!-- gen:([\w-]+) -->\n.*?<!-- /gen:\1 -->", sub, text, flags=re.S)


def main(argv: list[str]) -> int:
    text = DOC.read_text(encoding="utf-8")
    new = rewrite(text, regions())
    if "--check" in argv:
        if new != text:
            print("docs/tuning.md is stale: run python docs/gen_tuning_md.py", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
