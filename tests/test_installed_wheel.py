"""The installed tool: build the wheel, install it into a fresh venv, run the README's
commands from an empty folder.  The venv sees the system site-packages (numpy, cffi) but not the
checkout nor the test venv, so a missing optional extra (matplotlib) is exercised for real; a
second pass adds the test venv's site-packages to ``PYTHONPATH`` for the plotting commands."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(tmp / "dist")], check=True, capture_output=True, cwd=ROOT)
    (whl,) = (tmp / "dist").glob("ijc_rt-*.whl")
    venv = tmp / "venv"
    base = getattr(sys, "_base_executable", sys.executable)
    subprocess.run([base, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    probe = subprocess.run([str(py), "-c", "import numpy, cffi"], capture_output=True)
    deps = [] if probe.returncode == 0 else ["numpy>=1.24", "cffi>=1.16"]   # from the pip cache / index
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", str(whl)],
                   check=True, capture_output=True)
    if deps:
        subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", *deps],
                       check=True, capture_output=True)
    work = tmp / "empty"
    work.mkdir()
    return {"exe": venv / "bin" / "ijc-rt", "py": py, "work": work, "cache": tmp / "pilcache"}


def _ijc(inst: dict[str, Path], *argv: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    e = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    e["IJC_RT_CACHE"] = str(inst["cache"])
    e.update(env or {})
    r = subprocess.run([str(inst["exe"]), *argv], capture_output=True, text=True, cwd=inst["work"], env=e,
                       timeout=300)
    assert "Traceback" not in r.stderr, r.stderr
    return r


def test_runs_the_installed_copy_not_the_checkout(installed: dict[str, Path]) -> None:
    r = subprocess.run([str(installed["py"]), "-c", "import ijc_rt, firmware_sim; print(ijc_rt.__file__);"
                        "print(firmware_sim.__file__)"], capture_output=True, text=True, cwd=installed["work"])
    for line in r.stdout.split():
        assert not line.startswith(str(ROOT)), line
    assert len(r.stdout.split()) == 2


def test_version_scenarios_and_shipped_names(installed: dict[str, Path]) -> None:
    r = _ijc(installed, "--version")
    assert r.returncode == 0 and r.stdout.startswith("ijc-rt ")
    r = _ijc(installed, "--help")
    assert r.returncode == 0 and "exit status" in r.stdout
    r = _ijc(installed, "scenarios")
    assert r.returncode == 0
    names = {ln.split()[0] for ln in r.stdout.splitlines() if ln and not ln.startswith("run one")}
    assert {"default", "thesis_5_2", "thesis_5_3", "thesis_5_4_1", "thesis_5_4_2"} <= names
    r = _ijc(installed, "run", "thesis_5_2", "--quiet")
    assert r.returncode == 0 and "scenario 'thesis-5.2'" in r.stdout and "servo ran on: host" in r.stdout
    r = _ijc(installed, "run", "default.toml", "--json", "--quiet")
    assert r.returncode == 0 and json.loads(r.stdout)["scenario"] == "default"
    r = _ijc(installed, "run", "firmware_sim/scenarios/default.toml")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "ijc-rt scenarios" in r.stderr
    # the design verdicts are pinned, both ways: omega_n 20 passes the sampled-data check (exit 0,
    # least damping 0.552 >= 0.3); omega_n 45 (X_R 300) is stable but fails the damping (exit 1, 0.160)
    r = _ijc(installed, "design", "scheme3", "--k-m", "9.9", "--T-m", "0.1", "--omega-n", "20", "--X-R", "80.8",
             "--svf-zeta", "1.5")
    assert r.returncode == 0 and "least damping 0.552 (required 0.3)" in r.stdout, r.stdout + r.stderr
    r = _ijc(installed, "design", "scheme3", "--k-m", "9.9", "--T-m", "0.1", "--omega-n", "45", "--X-R", "300",
             "--svf-zeta", "1.5")
    assert r.returncode == 1 and "least damping 0.160 (required 0.3: FAILS" in r.stdout, r.stdout + r.stderr


def test_missing_matplotlib_one_line_and_nothing_written(installed: dict[str, Path]) -> None:
    probe = subprocess.run([str(installed["py"]), "-c", "import matplotlib"], capture_output=True)
    if probe.returncode == 0:       # the system python has it: hide it
        pytest.fail("the system site-packages provide matplotlib; this test needs a python without it")
    for argv in (["demo", "--plot", "out/demo.png"], ["run", "thesis_5_3", "--json", "--plot", "out/5_3.png"],
                 ["compare"], ["adaptive-report"]):
        r = _ijc(installed, *argv)
        assert r.returncode == 2, (argv, r.stderr)
        assert r.stderr.count("\n") == 1 and "pip install 'ijc_rt[plot]'" in r.stderr, r.stderr
    assert list(installed["work"].iterdir()) == []


def test_plots_from_the_installed_copy_create_folders(installed: dict[str, Path], tmp_path: Path) -> None:
    site = sysconfig.get_paths()["purelib"]          # the test venv's matplotlib (not its ijc_rt: editable)
    env = {"PYTHONPATH": site}
    out = installed["work"] / "out"
    try:
        r = _ijc(installed, "run", "thesis_5_3", "--json", "--plot", "out/sub/5_3.png", env=env)
        assert r.returncode == 0, r.stderr
        assert (out / "sub" / "5_3.png").stat().st_size > 10_000
        r = _ijc(installed, "demo", "--plot", "out/demo.png", env=env)
        assert r.returncode == 0 and (out / "demo.png").exists()
    finally:
        shutil.rmtree(out, ignore_errors=True)


def test_pil_from_the_installed_copy(installed: dict[str, Path]) -> None:
    have = all(shutil.which(t) for t in ("arm-none-eabi-gcc", "arm-none-eabi-nm", "qemu-system-arm", "make"))
    r = _ijc(installed, "run", "thesis_5_2", "--target", "pil", "--quiet")
    if have:
        assert r.returncode == 0, r.stderr
        assert "servo ran on: emulated Cortex-M4F (QEMU mps2-an386)" in r.stdout
        assert (installed["cache"] / "build" / "cross" / "fw_semihost.elf").exists()
    else:
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and "apt-get install" in r.stderr
    # without the tools on PATH: one line naming what is missing
    r = _ijc(installed, "run", "thesis_5_2", "--target", "pil", "--quiet",
             env={"PATH": str(installed["exe"].parent), "IJC_RT_CACHE": str(installed["cache"]) + "-x"})
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "arm-none-eabi-gcc" in r.stderr and "qemu-system-arm" in r.stderr
