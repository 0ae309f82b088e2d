"""Every public Python name carries a docstring (the API reference of `make docs` is built from them).

Public: a module of ``ijc_rt`` or ``firmware_sim`` whose name has no leading underscore, and in it
every class, function, and public method or property defined there (not imported).  Generated
modules (``# GENERATED``) are exempt.  A dataclass's auto-generated ``Name(field: type, ...)``
docstring does not count as documentation.

The API proper -- the names exported by ``ijc_rt/__init__.py``, ``ijc_rt.core._lib.Backend`` and the
public functions and classes of ``ijc_rt.design``, ``ijc_rt.design.sampled``, ``ijc_rt.design.linear`` and
``ijc_rt.core.constants`` -- is held to numpydoc: a callable that takes parameters has a ``Parameters``
section naming every one of them (a class documents its constructor's), and a function or method
that returns something has a ``Returns`` (or ``Yields``) section.
"""
from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
import pkgutil
import re
import textwrap
from pathlib import Path
from typing import Any, Callable

import pytest

import firmware_sim
import ijc_rt
from ijc_rt.core._lib import Backend

PACKAGES = (ijc_rt, firmware_sim)

#: Modules that other engineers are reworking right now (issue 10: firmware_sim.plant and .rig are
#: being optimised in another branch; gen_stanford_closed came with the merged speed branch) and
#: that still lack docstrings; the names are listed in the issue-10 report instead of fixed here.
#: The lead empties this set once those branches have landed.  An entry (a module name, or a
#: package prefix ending in "." for its submodules) makes the module's test a non-strict xfail:
#: a module that becomes complete shows as XPASS, and should then leave the set.
IN_PROGRESS = {
    "firmware_sim.elastic",               # 'soft' branch (merged fcc2d3b): motor_speeds, Reduced*.reset/step
    "firmware_sim.vsa",                   # 'soft' branch: SinhSpring/ExpSpring methods, VsaJointPlant.reset
    "ijc_rt.core.vsa",                         # 'soft' branch, being edited: VsaCommand.reset
}


def _in_progress(modname: str) -> bool:
    return any(modname == p or (p.endswith(".") and modname.startswith(p)) for p in IN_PROGRESS)


def public_modules() -> list[str]:
    names: list[str] = []
    for pkg in PACKAGES:
        names.append(pkg.__name__)
        for info in pkgutil.walk_packages(pkg.__path__, prefix=pkg.__name__ + "."):
            if any(part.startswith("_") for part in info.name.split(".")[1:]):
                continue
            names.append(info.name)
    return sorted(names)


def _generated(mod) -> bool:
    src = Path(inspect.getfile(mod))
    return src.suffix == ".py" and "GENERATED" in src.read_text(encoding="utf-8")[:400]


def _has_doc(obj: Any) -> bool:
    doc = (obj.__doc__ or "").strip()
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj) and doc.startswith(obj.__name__ + "("):
        return False            # the signature dataclasses write when the class has no docstring
    return bool(doc)


def undocumented(modname: str) -> list[str]:
    mod = importlib.import_module(modname)
    if _generated(mod):
        return []
    missing = [] if inspect.getdoc(mod) else [modname]
    for name, obj in vars(mod).items():
        if name.startswith("_") or not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if getattr(obj, "__module__", None) != modname:
            continue
        if not _has_doc(obj):
            missing.append(f"{modname}.{name}")
        if inspect.isclass(obj):
            for mname, member in vars(obj).items():
                if mname.startswith("_"):
                    continue
                fn = member.fget if isinstance(member, property) else member
                if isinstance(fn, (staticmethod, classmethod)):
                    fn = fn.__func__
                if inspect.isfunction(fn) and not (fn.__doc__ or "").strip():
                    missing.append(f"{modname}.{name}.{mname}")
    return missing


def _module_params():
    for modname in public_modules():
        marks = [pytest.mark.xfail(reason="module in progress elsewhere (IN_PROGRESS)", strict=False)] \
            if _in_progress(modname) else []
        yield pytest.param(modname, marks=marks, id=modname)


@pytest.mark.parametrize("modname", list(_module_params()))
def test_every_public_name_has_a_docstring(modname):
    missing = undocumented(modname)
    assert not missing, f"{len(missing)} public names without a docstring: {missing}"


# --------------------------------------------------------------------------- numpydoc sections
_SECTION = re.compile(r"^([A-Z][A-Za-z ]+)\n-{3,}[ \t]*$", re.MULTILINE)


def numpydoc_sections(doc: str) -> dict[str, str]:
    """Section title -> body of a numpydoc docstring (dedented, as ``inspect.cleandoc`` gives it)."""
    doc = inspect.cleandoc(doc or "")
    heads = list(_SECTION.finditer(doc))
    return {m.group(1).strip(): doc[m.end(): heads[k + 1].start() if k + 1 < len(heads) else len(doc)]
            for k, m in enumerate(heads)}


def documented_names(body: str) -> set[str]:
    """Names declared in a Parameters-like section: unindented ``name : type`` / ``a, b`` lines."""
    names: set[str] = set()
    for line in textwrap.dedent(body.strip("\n")).splitlines():
        if not line.strip() or line[0].isspace():
            continue
        for part in line.split(" : ")[0].split(","):
            names.add(part.strip().lstrip("*"))
    return names


def _arg_names(fn: Callable[..., Any], drop_first: bool) -> list[str]:
    params = list(inspect.signature(fn).parameters.values())
    if drop_first and params:
        params = params[1:]
    return [p.name for p in params]


def _returns_value(fn: Callable[..., Any]) -> bool:
    ann = inspect.signature(fn).return_annotation
    if ann is not inspect.Signature.empty:
        return str(ann).strip("'\"") not in ("None", "NoReturn")
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    body = tree.body[0]

    def walk(node: ast.AST):   # this function's own returns, not those of nested defs/lambdas
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                continue
            yield child
            yield from walk(child)

    return any(isinstance(n, (ast.Return, ast.Yield)) and n.value is not None for n in walk(body))


def numpydoc_problems(qualname: str, fn: Callable[..., Any], drop_first: bool) -> list[str]:
    """What a function's docstring lacks: Parameters for its arguments, Returns for its value."""
    sections = numpydoc_sections(fn.__doc__ or "")
    problems = []
    args = _arg_names(fn, drop_first)
    if args:
        if "Parameters" not in sections:
            problems.append(f"{qualname}: no Parameters section (takes {args})")
        else:
            absent = [a for a in args if a not in documented_names(sections["Parameters"])]
            if absent:
                problems.append(f"{qualname}: Parameters does not name {absent}")
    if _returns_value(fn) and not ({"Returns", "Yields"} & sections.keys()):
        problems.append(f"{qualname}: returns a value but has no Returns section")
    return problems


def class_problems(qualname: str, cls: type) -> list[str]:
    """A class documents its constructor's parameters (class docstring, numpydoc) and methods."""
    problems: list[str] = []
    if issubclass(cls, enum.Enum):
        return problems                      # enum members are documented by the enum's docstring
    init = cls.__dict__.get("__init__")
    try:
        has_init = init is not None or dataclasses.is_dataclass(cls)
        args = list(inspect.signature(cls).parameters) if has_init else []
    except (TypeError, ValueError):
        args = []
    if args:
        sections = numpydoc_sections(cls.__doc__ or "")
        declared = (documented_names(sections.get("Parameters", ""))
                    | documented_names(sections.get("Attributes", "")))
        if not ({"Parameters", "Attributes"} & sections.keys()):
            problems.append(f"{qualname}: no Parameters section for the constructor (takes {args})")
        else:
            absent = [a for a in args if a not in declared]
            if absent:
                problems.append(f"{qualname}: Parameters does not name {absent}")
    for mname, member in vars(cls).items():
        if mname.startswith("_") or isinstance(member, property):
            continue
        drop = not isinstance(member, staticmethod)
        fn = member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
        if inspect.isfunction(fn):
            problems += numpydoc_problems(f"{qualname}.{mname}", fn, drop_first=drop)
    return problems


NUMPYDOC_MODULES = ("ijc_rt.design.gains", "ijc_rt.design.sampled", "ijc_rt.design.linear", "ijc_rt.core.constants")


def numpydoc_targets() -> list[tuple[str, Any]]:
    """The API held to numpydoc: ``ijc_rt.__all__``, Backend, and the four analysis/design modules."""
    out: list[tuple[str, Any]] = [(f"ijc_rt.{n}", getattr(ijc_rt, n)) for n in ijc_rt.__all__]
    out.append(("ijc_rt.core._lib.Backend", Backend))
    for modname in NUMPYDOC_MODULES:
        mod = importlib.import_module(modname)
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != modname:
                continue
            if inspect.isfunction(obj) or inspect.isclass(obj):
                out.append((f"{modname}.{name}", obj))
    return [(q, o) for q, o in out if inspect.isfunction(o) or inspect.isclass(o)]


@pytest.mark.parametrize("qualname,obj", numpydoc_targets(), ids=[q for q, _ in numpydoc_targets()])
def test_api_docstrings_have_numpydoc_sections(qualname, obj):
    if inspect.isclass(obj):
        problems = class_problems(qualname, obj)
    else:
        problems = numpydoc_problems(qualname, obj, False)
    assert not problems, "\n".join(problems)


# --------------------------------------------------------------------------- the checker itself
def test_the_numpydoc_checker_catches_what_it_should():
    def good(a: int, *rest: int, key: str = "k", **kw: Any) -> int:
        """Sum.

        Parameters
        ----------
        a, rest : int
            Terms.
        key : str
            Unused.
        **kw
            Unused.

        Returns
        -------
        int
        """
        return a

    def no_params(a, b):
        """Only a summary."""
        return a

    def half(a: float, b: float) -> None:
        """Half documented.

        Parameters
        ----------
        a : float
            First.
        """

    def hidden_return(x):
        """Returns without saying so.

        Parameters
        ----------
        x : float
            Input.
        """
        def inner():
            return None
        return x

    @dataclasses.dataclass
    class Bare:
        x: float = 0.0

    assert numpydoc_problems("good", good, False) == []
    assert numpydoc_problems("no_params", no_params, False) == [
        "no_params: no Parameters section (takes ['a', 'b'])",
        "no_params: returns a value but has no Returns section"]
    assert "['b']" in numpydoc_problems("half", half, False)[0]
    assert numpydoc_problems("hidden_return", hidden_return, False) == [
        "hidden_return: returns a value but has no Returns section"]
    assert not _has_doc(Bare)
    assert class_problems("Bare", Bare) == ["Bare: no Parameters section for the constructor (takes ['x'])"]


def test_every_c_struct_and_member_is_documented():
    """csrc/ijc_rt.h: each struct typedef has a Doxygen block above it and each member a ``/**<``
    comment with its meaning (``make docs`` runs Doxygen with WARN_IF_UNDOCUMENTED on the same)."""
    import re

    lines = (Path(__file__).resolve().parents[1] / "csrc" / "ijc_rt.h").read_text(encoding="utf-8").split("\n")
    missing = []
    for i, line in enumerate(lines):
        if not line.startswith("typedef struct"):
            continue
        k = i - 1
        while k > 0 and "/*" not in lines[k]:
            k -= 1
        if not lines[k].lstrip().startswith("/**"):
            missing.append(f"struct at line {i + 1}")
        j = i + 1
        while not lines[j].startswith("}"):
            decl = re.match(r"^\s+(const\s+)?[\w]+[\s\*]+\w+(\[[^\]]*\])*\s*;", lines[j])
            if decl and "/**<" not in lines[j]:
                missing.append(f"member at line {j + 1}: {lines[j].strip()}")
            j += 1
    assert not missing, missing
