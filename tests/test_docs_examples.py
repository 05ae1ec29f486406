"""The documentation stays true: examples run, the CLI page matches the parser, links resolve.

- every ``>>>`` example inside a fenced block of README.md and docs/**/*.md runs (doctest);
- every subcommand and option of the real ``strive`` parser is documented in docs/cli.md;
- README's quick start has exactly the two commands, and .ci/run runs the same test command;
- every page listed in mkdocs.yml exists, and relative links in README.md resolve.
"""

from __future__ import annotations

import argparse
import doctest
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(
    r"^(?P<indent>[ ]*)```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```", re.M | re.S
)


def _markdown_files() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    return [f for f in files if f.is_file()]


def _doctest_blocks(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    return [m["body"] for m in FENCE.finditer(text) if ">>>" in m["body"]]


MD_WITH_EXAMPLES = [p for p in _markdown_files() if _doctest_blocks(p)]


@pytest.mark.parametrize("path", MD_WITH_EXAMPLES, ids=lambda p: str(p.relative_to(ROOT)))
def test_markdown_examples_run(path: Path) -> None:
    parser = doctest.DocTestParser()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    globs: dict[str, object] = {}
    for i, block in enumerate(_doctest_blocks(path)):
        test = parser.get_doctest(block, globs, f"{path.name}[{i}]", str(path), 0)
        runner.run(test, clear_globs=False)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} example(s) failed in {path}"


def test_some_markdown_has_examples() -> None:
    assert ROOT / "README.md" in MD_WITH_EXAMPLES


# CLI page ----------------------------------------------------------------------------------
def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def test_cli_page_documents_every_command_and_option() -> None:
    from strive.cli import build_parser

    doc = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    commands = _subparsers(build_parser())
    assert "bench" in commands
    missing = []
    for name, sub in commands.items():
        if f"## `strive {name}`" not in doc:
            missing.append(f"section '## `strive {name}`'")
            continue
        section = doc.split(f"## `strive {name}`", 1)[1].split("\n## ", 1)[0]
        for action in sub._actions:
            for opt in action.option_strings:
                if opt in ("-h", "--help"):
                    continue
                if not re.search(rf"(?<![\w-]){re.escape(opt)}(?![\w-])", section):
                    missing.append(f"{name} {opt}")
            if not action.option_strings and action.dest not in ("help",):
                meta = action.metavar or action.dest.upper()
                if isinstance(meta, str) and meta not in section:
                    missing.append(f"{name} positional {meta}")
    assert not missing, "docs/cli.md lacks: " + ", ".join(missing)


def test_cli_page_documents_no_option_the_parser_lacks() -> None:
    """Every ``--option`` a documented, implemented command mentions exists in its parser."""
    from strive.cli import build_parser

    doc = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    commands = _subparsers(build_parser())
    extra = []
    for name, sub in commands.items():
        if f"## `strive {name}`" not in doc:
            continue
        section = doc.split(f"## `strive {name}`", 1)[1].split("\n## ", 1)[0]
        known = {o for a in sub._actions for o in a.option_strings}
        for opt in set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", section)):
            if opt not in known:
                extra.append(f"{name} {opt}")
    assert not extra, "docs/cli.md documents options the parser lacks: " + ", ".join(sorted(extra))


# README and CI -----------------------------------------------------------------------------
def _quick_start_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [m["body"].strip() for m in FENCE.finditer(section) if m["lang"] == "bash"]


def test_readme_quick_start_has_two_commands() -> None:
    commands = _quick_start_commands()
    assert len(commands) == 2
    demo, tests = commands
    assert "\n" not in demo
    assert "\n" not in tests
    assert demo.endswith("strive demo --out out/demo")
    assert "pip install -e" in demo
    assert 'pip install -e ".[all]"' in tests
    assert tests.endswith("pytest -n 2")


def test_ci_runs_the_readme_test_command() -> None:
    test_cmd = _quick_start_commands()[1]
    pytest_part = test_cmd.rsplit("&&", 1)[1].strip()
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert pytest_part in ci
    assert re.search(r"pip install (-q )?-e \"\.\[all\]\"", ci)


def test_readme_links_resolve() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    missing = [t for t in targets if "://" not in t and not (ROOT / t).exists()]
    assert not missing, f"README.md links to missing files: {missing}"


def test_mkdocs_nav_pages_exist() -> None:
    config = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    nav = config.split("\nnav:", 1)[1].split("\n\n", 1)[0]
    pages = re.findall(r":\s*([\w/.-]+\.md)\s*$", nav, re.M)
    assert pages
    missing = [p for p in pages if not (ROOT / "docs" / p).is_file()]
    assert not missing, f"mkdocs.yml nav lists missing pages: {missing}"


# API reference -----------------------------------------------------------------------------
DOCUMENTED_PACKAGES = (
    "core",
    "geometry",
    "mapping",
    "layers",
    "builder",
    "protocols",
    "prompt",
    "vlm",
    "policy",
    "sim",
    "eval",
    "io",
    "viz",
    "cli",
)


def _exists(name: str) -> bool:
    src = ROOT / "src" / "strive"
    return (src / name / "__init__.py").is_file() or (src / f"{name}.py").is_file()


@pytest.mark.parametrize("name", [n for n in DOCUMENTED_PACKAGES if _exists(n)])
def test_every_package_has_an_api_page_in_the_nav(name: str) -> None:
    page = ROOT / "docs" / "api" / f"{name}.md"
    assert page.is_file(), f"add {page.relative_to(ROOT)} with '::: strive.{name}'"
    assert f"::: strive.{name}" in page.read_text(encoding="utf-8")
    assert f"api/{name}.md" in (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
