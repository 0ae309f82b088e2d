"""Reading one TOML table against the schema: types, domains, named errors."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .schema import N_JOINTS, REQUIRED, Key, domain_text, fmt, keys


class ScenarioError(ValueError):
    """A scenario file problem.

    Parameters
    ----------
    key : str
        The dotted key (``controller.omega_n``).
    value : Any
        What the file gave.
    why : str
        What is wrong with it.
    source : str
        The file, prefixed to the message when given.
    """

    def __init__(self, key: str, value: Any, why: str, source: str = "") -> None:
        self.key, self.value, self.why = key, value, why
        where = f"{source}: " if source else ""
        shown = repr(value)
        if len(shown) > 60 and key != "file":   # a 400-digit integer, a long string: one short line
            shown = f"{shown[:40]}... ({len(shown)} characters)"
        super().__init__(f"{where}[{key}] = {shown}: {why}")


def finite_number(x: Any) -> bool:
    """A finite real number (an int too large for a float, e.g. 400 digits, is not)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


def out_of_domain(s: Key, x: Any) -> str | None:
    """Why the number ``x`` is outside the domain of key ``s`` (None when inside)."""
    if not finite_number(x):
        return "must be a finite number" + (f" ({domain_text(s)})" if s.lo is not None or s.hi is not None else "")
    if s.zero_ok and x == 0:
        return None
    if s.integer and float(x) != math.floor(float(x)):
        return f"must be an integer ({domain_text(s)})"
    if s.lo is not None and (x <= s.lo if s.lo_open else x < s.lo):
        return f"must be {'>' if s.lo_open else '>='} {fmt(s.lo)} ({domain_text(s)})"
    if s.hi is not None and (x >= s.hi if s.hi_open else x > s.hi):
        return f"must be {'<' if s.hi_open else '<='} {fmt(s.hi)} ({domain_text(s)})"
    return None


class Table:
    """One TOML table checked against the schema table ``schema`` (unknown keys raise).

    Parameters
    ----------
    data : dict
        The raw table.
    name : str
        Its dotted name in messages (``"disturbance[0]"``).
    src : str
        The file, for messages.
    schema : str
        The schema table whose keys are allowed (default: ``name``).
    allowed : set of str, optional
        A narrower set of allowed keys.
    """

    def __init__(self, data: Any, name: str, src: str, schema: str | None = None,
                 allowed: set[str] | None = None) -> None:
        if not isinstance(data, dict):
            raise ScenarioError(name, data, "must be a table", src)
        self.data, self.name, self.src = data, name, src
        self.schema: dict[str, Key] = keys(schema if schema is not None else name)
        allowed = set(self.schema) if allowed is None else allowed
        for k in data:
            if k not in allowed:
                v = data[k]
                raise ScenarioError(self.key(k), "{...}" if isinstance(v, dict) else v,
                                    f"unknown {'table' if isinstance(v, dict) else 'key'} "
                                    f"(allowed: {', '.join(sorted(allowed))})", src)

    def key(self, k: str) -> str:
        """Dotted name of key ``k`` of this table."""
        return f"{self.name}.{k}" if self.name else k

    def err(self, k: str, why: str) -> ScenarioError:
        """A ScenarioError for key ``k`` with the file's value."""
        return ScenarioError(self.key(k), self.data.get(k), why, self.src)

    def has(self, k: str) -> bool:
        """Whether the file gives key ``k``."""
        return k in self.data

    def get(self, k: str, default: Any = None) -> Any:
        """Key ``k`` read and checked as its schema kind and domain (``default`` overrides the schema's)."""
        s = self.schema[k]
        d = s.default if default is None else default
        if k not in self.data:
            if d is REQUIRED:
                raise self.err(k, {"num": "required number is missing", "int": "required integer is missing",
                                   "str": "required string is missing",
                                   "joint": f"required (a number or a list of {N_JOINTS})",
                                   "vec": f"required list of {s.size} numbers is missing"}.get(s.kind, "required"))
            if s.kind == "joint" and d is not None:
                return np.full(N_JOINTS, float(d))
            if s.kind == "vec" and d is not None:
                return np.array(d, float)
            return d
        if s.kind == "num":
            return self._num(s)
        if s.kind == "int":
            return self._int(s)
        if s.kind == "str":
            return self._str(s)
        if s.kind == "bool":
            if not isinstance(self.data[k], bool):
                raise self.err(k, "must be true or false")
            return self.data[k]
        if s.kind == "joint":
            return self._joint(s)
        if s.kind == "vec":
            v = self.data[k]
            if not isinstance(v, list) or len(v) != s.size or not all(finite_number(x) for x in v):
                raise self.err(k, f"must be a list of {s.size} finite numbers ({domain_text(s)})")
            for x in v:
                why = out_of_domain(s, x)
                if why:
                    raise self.err(k, f"entry {x!r} {why}")
            return np.array(v, float)
        raise TypeError(f"{s.path}: kind {s.kind!r} is read by the parser")

    def read(self, *names: str) -> dict[str, Any]:
        """Several keys (all of the table's scalar kinds when none are named), by name."""
        simple = ("num", "int", "str", "bool", "joint", "vec")
        return {n: self.get(n) for n in (names or [n for n, s in self.schema.items() if s.kind in simple])}

    def _num(self, s: Key) -> float:
        v = self.data[s.name]
        why = out_of_domain(s, v)
        if why:
            raise self.err(s.name, why)
        return float(v)

    def _int(self, s: Key) -> int:
        v = self.data[s.name]
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.err(s.name, "must be an integer")
        lo = None if s.lo is None else int(s.lo)
        hi = None if s.hi is None else int(s.hi)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise self.err(s.name, f"must be in [{fmt(lo)}, {fmt(hi)}] ({domain_text(s)})")
        return int(v)

    def _str(self, s: Key) -> str:
        v = self.data[s.name]
        if not isinstance(v, str):
            raise self.err(s.name, "must be a string")
        if s.choices and v not in s.choices:
            raise self.err(s.name, f"must be one of {list(s.choices)}")
        return v

    def _joint(self, s: Key) -> np.ndarray:
        v = self.data[s.name]
        vals = v if isinstance(v, list) else [v] * N_JOINTS
        if len(vals) != N_JOINTS:
            raise self.err(s.name, f"needs {N_JOINTS} values (one per joint), got {len(vals)}")
        for j, x in enumerate(vals):
            why = out_of_domain(s, x)
            if why:
                which = f"joint {j + 1}: {x!r} " if isinstance(v, list) else ""
                raise self.err(s.name, f"{which}every entry {why}")
        return np.array(vals, float)

    def sub(self, k: str) -> "Table":
        """The sub-table ``k`` (empty when absent), checked against schema table ``<schema>.k``."""
        return Table(self.data.get(k, {}), self.key(k), self.src, f"{self.schema[k].table}.{k}")
