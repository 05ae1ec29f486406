"""Package structure: the import direction of DESIGN.md §2, and ``__all__`` in every module.

Layering:
Each ``import strive.X`` / ``from strive.X import`` / relative import / ``import_module("strive.X")``
is mapped to the top-level subpackage ``X`` and checked against :data:`ALLOWED`. Imports inside
``if TYPE_CHECKING:`` blocks and inside functions count too. A new top-level subpackage must be
added to the table (and to DESIGN.md) before it can land.

Structure (STYLE.md rules 10 and "no print"): every module but ``__main__.py`` defines a
literal ``__all__`` whose names it binds, and only ``strive.cli`` may call ``print``.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "strive"

#: "*" means any subpackage may be imported.
ALLOWED: dict[str, frozenset[str] | str] = {
    "__init__": frozenset({"core"}),
    "core": frozenset(),
    "protocols": frozenset({"core"}),
    "geometry": frozenset({"core"}),
    "mapping": frozenset({"geometry", "core"}),
    "layers": frozenset({"mapping", "geometry", "core", "protocols"}),
    "builder": frozenset({"layers", "mapping", "geometry", "core", "protocols"}),
    "prompt": frozenset({"core"}),
    "vlm": frozenset({"prompt", "core", "protocols"}),
    "sim": frozenset({"core", "geometry", "protocols"}),
    "policy": frozenset(
        {"builder", "layers", "mapping", "geometry", "prompt", "core", "protocols"}
    ),
    "eval": frozenset(
        {
            "policy",
            "sim",
            "builder",
            "layers",
            "mapping",
            "geometry",
            "prompt",
            "core",
            "protocols",
        }
    ),
    "io": frozenset({"core", "geometry"}),
    "detect": frozenset({"core", "geometry", "protocols"}),
    "record": frozenset(
        {"builder", "layers", "mapping", "geometry", "sim", "io", "detect", "core", "protocols"}
    ),
    "viz": frozenset({"core", "geometry"}),
    "bench": "*",
    "cli": "*",
}


@dataclass(frozen=True)
class Violation:
    path: Path
    line: int
    source: str
    target: str
    statement: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.source} must not import {self.target} ({self.statement})"


def _package_of(path: Path, root: Path) -> str:
    """Top-level subpackage of a module file (``__init__`` for ``strive/__init__.py``)."""
    rel = path.relative_to(root)
    if len(rel.parts) == 1:
        return rel.stem  # strive/__init__.py -> "__init__", strive/protocols.py -> "protocols"
    return rel.parts[0]


def _module_parts(path: Path, root: Path) -> list[str]:
    rel = path.relative_to(root).with_suffix("")
    parts = ["strive", *rel.parts]
    return parts[:-1] if parts[-1] == "__init__" else parts


def _target(dotted: str, root: Path) -> str | None:
    """Top-level subpackage named by an absolute dotted import, ``None`` when not strive."""
    parts = dotted.split(".")
    if parts[0] != "strive":
        return None
    if len(parts) == 1:
        return "__init__"
    return parts[1]


def _from_strive_names(names: list[str], root: Path) -> set[str]:
    """``from strive import a, b``: subpackages by name, anything else comes from ``__init__``."""
    out = set()
    for n in names:
        if (root / n).is_dir() or (root / f"{n}.py").is_file():
            out.add(n)
        else:
            out.add("__init__")
    return out


def imports_of(path: Path, root: Path) -> list[tuple[int, str, str]]:
    """``(line, target subpackage, statement)`` for every strive import in one file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = _module_parts(path, root)
    is_pkg = path.name == "__init__.py"
    out: list[tuple[int, str, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                t = _target(alias.name, root)
                if t is not None:
                    out.append((node.lineno, t, f"import {alias.name}"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here if is_pkg else here[:-1]
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                dotted = ".".join(base + ([node.module] if node.module else []))
            else:
                dotted = node.module or ""
            names = [a.name for a in node.names]
            stmt = f"from {'.' * node.level}{node.module or ''} import {', '.join(names)}"
            if dotted == "strive":
                out.extend((node.lineno, t, stmt) for t in _from_strive_names(names, root))
            else:
                t = _target(dotted, root)
                if t is not None:
                    out.append((node.lineno, t, stmt))
        elif (
            isinstance(node, ast.Call)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
            and (
                (isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                or (isinstance(node.func, ast.Name) and node.func.id == "import_module")
            )
        ):
            t = _target(node.args[0].value, root)
            if t is not None:
                out.append((node.lineno, t, f"import_module({node.args[0].value!r})"))
    return out


def violations(root: Path) -> list[Violation]:
    """Every import of ``root`` (a ``strive`` source folder) that breaks :data:`ALLOWED`."""
    found: list[Violation] = []
    for path in sorted(root.rglob("*.py")):
        source = _package_of(path, root)
        allowed = ALLOWED.get(source)
        if allowed is None:
            found.append(Violation(path, 1, source, "?", "unknown subpackage: add it to ALLOWED"))
            continue
        for line, target, stmt in imports_of(path, root):
            if target == source or allowed == "*":
                continue
            # "from strive import Name" loads strive/__init__, which re-exports core only.
            effective = "core" if target == "__init__" and source != "__init__" else target
            if effective != source and effective not in allowed:
                found.append(Violation(path, line, source, target, stmt))
    return found


def test_source_tree_exists() -> None:
    assert (SRC / "__init__.py").is_file(), SRC


def test_import_direction() -> None:
    bad = violations(SRC)
    assert not bad, "import direction (DESIGN.md §2) violated:\n" + "\n".join(map(str, bad))


def _write(root: Path, rel: str, text: str) -> None:
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text, encoding="utf-8")


@pytest.fixture
def fake_tree(tmp_path: Path) -> Path:
    root = tmp_path / "strive"
    _write(root, "__init__.py", "from strive.core import X\n")
    _write(root, "core/__init__.py", "")
    _write(root, "core/a.py", "from . import b\nfrom .b import c\n")
    _write(root, "geometry/__init__.py", "from strive.core import X\n")
    _write(root, "policy/__init__.py", "")
    return root


def test_checker_accepts_clean_tree(fake_tree: Path) -> None:
    assert violations(fake_tree) == []


def test_from_strive_import_name_counts_as_core(fake_tree: Path) -> None:
    _write(fake_tree, "geometry/ok.py", "from strive import SceneGraph\n")
    _write(fake_tree, "core/bad.py", "from strive import SceneGraph\n")
    assert violations(fake_tree) == []


@pytest.mark.parametrize(
    ("rel", "text", "target"),
    [
        ("core/bad.py", "import strive.geometry\n", "geometry"),
        ("core/bad.py", "from strive.mapping.grid import Map\n", "mapping"),
        ("geometry/bad.py", "from ..mapping import Map\n", "mapping"),
        ("sim/bad.py", "from strive.layers import rooms\n", "layers"),
        ("sim/bad.py", "from strive import policy\n", "policy"),
        ("prompt/bad.py", "import importlib\nimportlib.import_module('strive.vlm')\n", "vlm"),
        (
            "mapping/bad.py",
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from strive.layers import x\n",
            "layers",
        ),
        ("core/bad.py", "def f():\n    from strive.protocols import Robot\n", "protocols"),
        ("__init__.py", "from strive.geometry import cast_rays\n", "geometry"),
    ],
)
def test_checker_reports_violation_with_line(
    fake_tree: Path, rel: str, text: str, target: str
) -> None:
    _write(fake_tree, rel, text)
    bad = violations(fake_tree)
    assert len(bad) == 1
    v = bad[0]
    assert v.target == target
    assert v.path == fake_tree / rel
    assert v.line == len(text.splitlines())
    assert f"{fake_tree / rel}:{v.line}:" in str(v)


def test_checker_flags_unknown_subpackage(fake_tree: Path) -> None:
    _write(fake_tree, "utils/__init__.py", "")
    bad = violations(fake_tree)
    assert [v.source for v in bad] == ["utils"]
    assert "unknown subpackage" in str(bad[0])


def test_cli_and_bench_may_import_anything(fake_tree: Path) -> None:
    _write(fake_tree, "cli/demo.py", "from strive.eval import run\nfrom strive.sim import House\n")
    _write(fake_tree, "bench/rooms.py", "from strive.layers.rooms import segment\n")
    assert violations(fake_tree) == []


# module structure ---------------------------------------------------------------------------
def _literal_all(tree: ast.Module) -> list[str] | None:
    for node in tree.body:
        targets = (
            node.targets
            if isinstance(node, ast.Assign)
            else [node.target]
            if isinstance(node, ast.AnnAssign)
            else []
        )
        # ``__all__ = [...]``, or one of several targets (``__getattr__, __dir__, __all__ =
        # attach_stub(...)`` in the lazy packages, whose names are checked against their stubs
        # in tests/test_lazy_imports.py)
        names = [e for t in targets for e in (t.elts if isinstance(t, ast.Tuple) else [t])]
        if any(isinstance(t, ast.Name) and t.id == "__all__" for t in names):
            value = node.value
            if isinstance(value, ast.List | ast.Tuple) and all(
                isinstance(e, ast.Constant) and isinstance(e.value, str) for e in value.elts
            ):
                return [e.value for e in value.elts]  # type: ignore[attr-defined]
            return []
    return None


_TYPE_ALIAS: Any = getattr(ast, "TypeAlias", ())


def _bound_names(tree: ast.Module) -> set[str]:
    names: set[str] = set()
    nodes: list[ast.stmt] = list(tree.body)
    while nodes:
        node = nodes.pop()
        if isinstance(node, ast.If | ast.Try | ast.With):  # module-level blocks bind names too
            nodes.extend(node.body)
            nodes.extend(getattr(node, "orelse", []))
            nodes.extend(getattr(node, "finalbody", []))
            for handler in getattr(node, "handlers", []):
                nodes.extend(handler.body)
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
        elif isinstance(node, ast.Assign):
            for target in node.targets:
                elts = target.elts if isinstance(target, ast.Tuple | ast.List) else [target]
                names.update(e.id for e in elts if isinstance(e, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, _TYPE_ALIAS) and isinstance(node.name, ast.Name):  # 3.12+
            names.add(node.name.id)
    return names


def structure_problems(root: Path) -> list[str]:
    """``file:line: problem`` for modules without ``__all__``, unbound exports and prints."""
    problems: list[str] = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        if path.name != "__main__.py":
            exported = _literal_all(tree)
            if exported is None:
                problems.append(f"{path}:1: no __all__")
            else:
                unbound = sorted(set(exported) - _bound_names(tree))
                if unbound:
                    problems.append(f"{path}:1: __all__ names unbound {unbound}")
        if _package_of(path, root) != "cli":
            problems.extend(
                f"{path}:{n.lineno}: print() outside strive.cli (use logging)"
                for n in ast.walk(tree)
                if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "print"
            )
    return problems


def test_module_structure() -> None:
    bad = structure_problems(SRC)
    assert not bad, "module structure (STYLE.md):\n" + "\n".join(bad)


def test_structure_checker_reports(tmp_path: Path) -> None:
    root = tmp_path / "strive"
    _write(root, "__init__.py", '__all__ = ["x"]\nx = 1\n')
    _write(root, "core/__init__.py", "__all__: list[str] = []\n")
    _write(root, "core/a.py", "import math\n")
    _write(root, "core/b.py", '__all__ = ["f", "g"]\n\ndef f():\n    print("hi")\n')
    _write(root, "cli/__init__.py", '__all__ = ["main"]\n\ndef main():\n    print("ok")\n')
    _write(root, "cli/__main__.py", "main()\n")
    assert structure_problems(root) == [
        f"{root / 'core' / 'a.py'}:1: no __all__",
        f"{root / 'core' / 'b.py'}:1: __all__ names unbound ['g']",
        f"{root / 'core' / 'b.py'}:4: print() outside strive.cli (use logging)",
    ]
