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
def test_all_is_the_stub_s_explicit_re_exports(package: str) -> None:
    # __init__.pyi is the one list of the package's names: type checkers read its imports,
    # and the package builds __getattr__, __dir__ and __all__ from the same lines.
    stub = _init(package).with_suffix(".pyi")
    tree = ast.parse(stub.read_text(encoding="utf-8"))
    typed: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            for a in node.names:
                assert a.asname == a.name, f"{stub}: import {a.name} as {a.name}"
                typed[a.name] = str(node.module)
    mod = importlib.import_module(package)
    assert set(mod.__all__) - {"__version__"} == set(typed)
    assert len(mod.__all__) == len(set(mod.__all__))
    for name, module in typed.items():
        assert getattr(mod, name) is getattr(importlib.import_module(module), name)


def test_stub_errors_name_the_file_and_line(tmp_path: Path) -> None:
    from strive.core._lazy import stub_exports

    with pytest.raises(ImportError, match="cannot be read"):
        stub_exports(str(tmp_path / "missing.pyi"))
    bad = tmp_path / "bad.pyi"
    bad.write_text("from strive.core.grid import GridSpec\n", encoding="utf-8")
    with pytest.raises(ImportError, match=r"bad.pyi:1: GridSpec must be imported as itself"):
        stub_exports(str(bad))
    bad.write_text("from .grid import GridSpec as GridSpec\n", encoding="utf-8")
    with pytest.raises(ImportError, match=r"bad.pyi:1: use 'from package.module import X as X'"):
        stub_exports(str(bad))


def test_the_stubs_are_package_data() -> None:
    # an installed wheel must carry the stubs: the packages read them at import time
    text = (SRC.parent / "pyproject.toml").read_text(encoding="utf-8")
    for package in LAZY:
        stub = _init(package).with_suffix(".pyi").relative_to(SRC / "strive").as_posix()
        pattern = stub.rsplit("/", 1)[0] + "/*.pyi" if "/" in stub else "*.pyi"
        assert f'"{pattern}"' in text, pattern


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
