"""The shipped scenario files (package data of ``firmware_sim``): list, describe, resolve a name."""
from __future__ import annotations

import difflib
import tomllib
from pathlib import Path

from .reader import ScenarioError

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "firmware_sim" / "scenarios"
"""Where the shipped scenario files are (in the checkout and in an installed copy)."""


def shipped() -> dict[str, Path]:
    """The shipped scenarios, file stem (``thesis_5_2``) -> path, sorted by name."""
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml"))}


def describe(path: Path) -> tuple[str, str]:
    """``(name, one-line description)`` of a scenario file: its ``[scenario]`` ``name`` and
    ``description`` keys, else the file stem and the first comment line."""
    text = path.read_text(encoding="utf-8")
    try:
        top = tomllib.loads(text).get("scenario", {})
    except tomllib.TOMLDecodeError:
        top = {}
    name = str(top.get("name", path.stem))
    desc = str(top.get("description", ""))
    if not desc:
        desc = next((ln.lstrip("# ").strip() for ln in text.splitlines() if ln.startswith("#")), "")
    return name, desc


def resolve(arg: str) -> Path:
    """The scenario file meant by ``arg``: an existing path, else a shipped scenario by file stem
    (``thesis_5_2``, ``default.toml``) or by its ``name`` key (``thesis-5.2``).

    Raises
    ------
    ScenarioError
        ``key = "file"``: no such file and no shipped scenario of that name; the message lists
        the close matches (or all shipped names) and points to ``ijc-rt scenarios``.
    """
    p = Path(arg)
    if p.exists():
        return p
    ship = shipped()
    stem = arg[:-5] if arg.endswith(".toml") else arg
    if "/" not in arg and stem in ship:
        return ship[stem]
    names = {describe(f)[0]: f for f in ship.values()}
    if "/" not in arg and stem in names:
        return names[stem]
    # a file stem and its name key are often the same word: offer each candidate once
    candidates = list(dict.fromkeys(list(ship) + list(names)))
    close = difflib.get_close_matches(stem, candidates, n=3, cutoff=0.5)
    hint = (f"did you mean {', '.join(close)}?" if close else f"shipped: {', '.join(ship)}")
    raise ScenarioError("file", arg, f"no such file and no shipped scenario of that name; {hint} "
                                     "(ijc-rt scenarios lists them)")
