"""The packages whose names load on first use (PEP 562 ``__getattr__``): ``strive``,
``strive.core`` and ``strive.layers`` keep their public API, and importing one name does not
import the modules of the others."""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
LAZY = ("strive", "strive.core", "strive.layers")


def _init(package: str) -> Path:
    return SRC.joinpath(*package.split("."), "__init__.py")


@pytest.mark.parametrize("package", LAZY)
def test_every_name_in_all_resolves(package: str) -> None:
    mod = importlib.import_module(package)
    for name in mod.__all__:
        value = getattr(mod, name)
        assert value is not None, name
        if name != "__version__":
            assert name in dir(mod)
    with pytest.raises(AttributeError, match="no_such_name"):
        mod.no_such_name  # noqa: B018


@pytest.mark.parametrize("package", LAZY)
def test_table_matches_all_and_the_type_checking_imports(package: str) -> None:
    # The lazy table, ``__all__`` and the imports mypy sees name the same things.
    tree = ast.parse(_init(package).read_text(encoding="utf-8"))
    exports: dict[str, str] = {}
    typed: dict[str, str] = {}
    names: list[str] = []
    for node in tree.body:
        if isinstance(node, ast.AnnAssign) and getattr(node.target, "id", "") == "_EXPORTS":
            exports = ast.literal_eval(node.value)  # type: ignore[arg-type]
        elif isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "__all__":
            names = ast.literal_eval(node.value)
        elif isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom)
                typed.update({a.name: str(imp.module) for a in imp.names})
    assert exports == typed
    assert set(names) - {"__version__"} == set(exports)


def test_star_imports_and_identity() -> None:
    import strive
    import strive.core
    import strive.layers
    from strive.core.grid import GridSpec
    from strive.layers.rooms import RoomLayer

    assert strive.GridSpec is strive.core.GridSpec is GridSpec
    assert strive.layers.RoomLayer is RoomLayer
    ns: dict[str, object] = {}
    exec("from strive.layers import *", ns)
    assert set(strive.layers.__all__) <= set(ns)


def _modules_after(statement: str) -> list[str]:
    code = f"import json, sys\n{statement}\nprint(json.dumps(sorted(sys.modules)))\n"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    loaded: list[str] = json.loads(out.stdout.strip().splitlines()[-1])
    return loaded


def test_one_name_loads_only_its_module() -> None:
    loaded = set(_modules_after("from strive.core.errors import StriveError; import strive"))
    assert not {"pydantic", "numpy", "strive.core.graph", "strive.core.camera"} & loaded
    loaded = set(_modules_after("from strive.layers import segment_occupancy"))
    assert "strive.layers.rooms" in loaded
    assert not {"strive.layers.objects", "strive.layers.viewpoints", "strive.core.graph"} & loaded
