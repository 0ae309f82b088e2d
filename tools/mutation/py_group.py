#!/usr/bin/env python3
"""Run mutmut for one mutation group: its modules, its own oracle (test selection), its own
mutants directory.

``python tools/mutation/py_group.py GROUP run ...`` / ``... GROUP show NAME``: the mutmut
command line (``... GROUP show-many NAME...``: the diffs of several mutants in one process), with the ``[tool.mutmut]`` table of pyproject.toml overlaid by the group of
``[tool.ijc_mutation.groups]``:

- ``only_mutate``: the group's ``files``;
- ``pytest_add_cli_args_test_selection``: the group's ``tests`` (small known-answer tests that
  pin the module's numbers; the thesis runs and the whole suite are too slow to be an oracle run
  once per mutant);
- ``mutants_dir``: ``out/mutation/py/<group>/mutants`` (each group has its own stats run, so a
  test of another group never runs against this group's mutants);
- ``timeout_constant`` when the group sets it: the seconds added to a mutant's test time before
  mutmut's CPU-time limit (a group whose tests build module fixtures -- runs of a whole study --
  that mutmut's per-test durations do not include needs more than the default 1 s, or an
  unchanged run is taken for a timeout and counted killed).

mutmut 3 reads its configuration only from the working directory's pyproject.toml, with no
command-line or environment override, so the overlay replaces its reader function
(``mutmut.configuration._config_reader``) before the first ``config()`` call.  Only
tools/mutation/py_mutate.py calls this script.
"""
from __future__ import annotations

import os
import sys
import tomllib

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
MUT_OUT = os.path.join("out", "mutation", "py")


def groups() -> dict[str, dict]:
    """The mutation groups of pyproject.toml: name -> {files, tests}."""
    data = tomllib.load(open(os.path.join(ROOT, "pyproject.toml"), "rb"))
    g = data["tool"]["ijc_mutation"]["groups"]
    for name, spec in g.items():
        if not spec.get("files") or not spec.get("tests"):
            sys.exit(f"py_group: [tool.ijc_mutation.groups.{name}] needs 'files' and 'tests'")
    return g


def mutants_dir(group: str) -> str:
    return os.path.join(MUT_OUT, group, "mutants")


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: py_group.py GROUP MUTMUT-ARGS...", file=sys.stderr)
        return 2
    name, rest = argv[0], argv[1:]
    g = groups()
    if name not in g:
        print(f"py_group: unknown group {name!r} (known: {', '.join(sorted(g))})", file=sys.stderr)
        return 2
    spec = g[name]
    overlay = {"only_mutate": list(spec["files"]),
               "pytest_add_cli_args_test_selection": list(spec["tests"]),
               "mutants_dir": mutants_dir(name)}
    if "timeout_constant" in spec:
        overlay["timeout_constant"] = float(spec["timeout_constant"])
    import mutmut.configuration as mc
    base_reader = mc._config_reader

    def reader():
        base = base_reader()
        return lambda key, default: overlay[key] if key in overlay else base(key, default)

    mc._config_reader = reader
    mc.reset_config()
    os.chdir(ROOT)
    if rest[:1] == ["show-many"]:
        # the diffs of many mutants in one process (``mutmut show`` per name costs a start-up each)
        import time
        from mutmut.__main__ import find_mutant, get_diff_for_mutant
        for n in rest[1:]:
            for attempt in range(5):     # a run of the group may be rewriting its .meta files
                try:
                    diff = get_diff_for_mutant(n, path=find_mutant(n).path)
                    break
                except (OSError, ValueError) as exc:
                    diff = f"(diff not available: {exc})"
                    time.sleep(0.2)
            print(f"## {n}\n{diff}")
        return 0
    from mutmut.__main__ import cli
    return cli.main(args=rest, prog_name=f"mutmut[{name}]", standalone_mode=True) or 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
