"""Lazy package exports (PEP 562): a package's public names load their modules on first use.

A lazy package lists its public names once, in its type stub ``__init__.pyi``, as explicit
re-exports (``from strive.core.grid import GridSpec as GridSpec``): type checkers read the
stub, and :func:`attach_stub` reads the same imports at run time to build the package's
``__getattr__``, ``__dir__`` and ``__all__`` (the scientific-Python lazy-loading pattern,
SPEC 1).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["attach_stub", "lazy_exports", "stub_exports"]


def lazy_exports(
    package: str, exports: Mapping[str, str], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package``.

    ``exports`` maps each public name to the module that defines it; the first look-up of a
    name imports that module and stores the value in ``namespace`` (the package's
    ``globals()``), so later look-ups do not come back here.
    """

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *exports})

    return __getattr__, __dir__


def stub_exports(stub_path: str) -> dict[str, str]:
    """Public name -> defining module, from the ``from M import X as X`` lines of a stub.

    Raises
    ------
    ImportError
        The stub is missing, or holds an import that is not an absolute explicit re-export.
    """
    import ast

    try:
        with open(stub_path, encoding="utf-8") as fh:
            tree = ast.parse(fh.read(), filename=stub_path)
    except OSError as exc:
        raise ImportError(f"{stub_path}: the package's export stub cannot be read: {exc}") from exc
    exports: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.Import) or (isinstance(node, ast.ImportFrom) and node.level):
            raise ImportError(f"{stub_path}:{node.lineno}: use 'from package.module import X as X'")
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if alias.asname != alias.name:
                    raise ImportError(
                        f"{stub_path}:{node.lineno}: {alias.name} must be imported as itself "
                        f"('{alias.name} as {alias.name}') to be a public name"
                    )
                exports[alias.name] = str(node.module)
    return exports


def attach_stub(
    package: str, init_file: str, namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` of ``package`` from its ``__init__.pyi``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    init_file : str
        The package's ``__file__`` (its ``__init__.py``); the stub lies beside it.
    namespace : dict
        The package's ``globals()``. Public names it defines itself (``__version__``) are
        added to ``__all__``.
    """
    exports = stub_exports(init_file[: -len(".py")] + ".pyi")
    own = [n for n in ("__version__",) if n in namespace]
    getattr_, dir_ = lazy_exports(package, exports, namespace)
    return getattr_, dir_, [*sorted(exports), *own]
