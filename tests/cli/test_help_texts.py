"""Every option of every ``strive`` command has help text, its choices are listed, and no
description or help text is a raw docstring (reST markup).

The parsers are walked, not their ``--help`` output, so a new option without ``help=`` fails
here naming the command and the option.
"""

from __future__ import annotations

import argparse
import re

import pytest

from strive.cli import build_parser

#: Commands whose parser another branch owns and still lacks help texts on this branch; the
#: marker goes once that branch has landed (a strict xfail fails as soon as they pass).
_OWNED_ELSEWHERE: dict[str, str] = {}


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


_MARKUP = re.compile(r"``|:(func|class|meth|mod|attr):`")


def _problems(parser: argparse.ArgumentParser) -> list[str]:
    out = []
    if _MARKUP.search(parser.description or ""):
        out.append("description: reST markup (a raw docstring?)")
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        name = "/".join(action.option_strings) or str(action.metavar or action.dest)
        if not (action.help or "").strip() or action.help == argparse.SUPPRESS:
            out.append(f"{name}: no help text")
        elif _MARKUP.search(action.help or ""):
            out.append(f"{name}: reST markup in the help text")
        if action.choices is not None and not isinstance(action, argparse._SubParsersAction):
            shown_in_usage = action.metavar is None
            help_text = action.help or ""
            if not shown_in_usage and not all(str(c) in help_text for c in action.choices):
                out.append(f"{name}: choices not listed")
    return out


def test_the_top_level_parser_has_help_everywhere() -> None:
    assert _problems(build_parser()) == []


_COMMANDS = sorted(_subparsers(build_parser()))


@pytest.mark.parametrize(
    "command",
    [
        pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=_OWNED_ELSEWHERE[c]))
        if c in _OWNED_ELSEWHERE
        else c
        for c in _COMMANDS
    ],
)
def test_every_option_has_help(command: str) -> None:
    sub = _subparsers(build_parser())[command]
    problems = ([] if sub.description else ["no description"]) + _problems(sub)
    assert not problems, f"strive {command}: " + "; ".join(problems)


def test_the_walk_catches_a_missing_help_text() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--plain")
    p.add_argument("--pick", choices=("a", "b"), metavar="X", help="one of them")
    p.add_argument("--raw", help="see ``other``")
    assert _problems(p) == [
        "--plain: no help text",
        "--pick: choices not listed",
        "--raw: reST markup in the help text",
    ]


def test_help_lists_choices_and_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        build_parser().parse_args(["demo", "--help"])
    text = capsys.readouterr().out
    for needle in (
        "{perfect,realistic}",
        "{offline,openai,gemini}",
        "{strive,viewpoint,frontier}",
        "Toilet",
        "--replay",
        "--json",
    ):
        assert needle in text


def test_one_command_parser_reads_like_the_full_one() -> None:
    # main() registers only the command it runs: its subparser must be the one of the full
    # parser (same options, same help), and parse the same arguments the same way.
    from strive.cli import command_of

    full = _subparsers(build_parser())
    argv = {
        "rooms": ["rooms", "a.png", "b.yaml", "--out", "o", "--negate"],
        "bench": ["bench", "rooms", "--json"],
        "demo": ["demo", "--out", "o", "--seed", "3"],
        "eval": ["eval", "--houses", "h", "--out", "o"],
        "build": ["build", "src", "--out", "o"],
    }
    assert sorted(argv) == _COMMANDS
    for command, args in argv.items():
        assert command_of(["-vv", *args]) == command
        only = build_parser(command)
        assert list(_subparsers(only)) == [command]
        assert _subparsers(only)[command].format_help() == full[command].format_help()
        assert vars(only.parse_args(["-v", *args])) == vars(
            build_parser().parse_args(["-v", *args])
        )


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["--help"],
        ["-h", "rooms"],
        ["--verb", "rooms"],
        ["-x", "rooms"],
        ["nope"],
        ["--", "rooms"],
    ],
)
def test_anything_but_a_plain_command_gets_the_full_parser(argv: list[str]) -> None:
    from strive.cli import command_of

    assert command_of(argv) is None


def test_build_parser_names_a_bad_command() -> None:
    from strive.core.errors import InputError

    with pytest.raises(InputError, match=r"^command: expected one of demo, eval"):
        build_parser("room")


def test_strive_rooms_imports_no_other_command() -> None:
    # A whole `strive rooms` process (here on a map that does not exist) loads nothing of the
    # other commands, the simulator, the recorders, scipy or matplotlib.
    import json
    import subprocess
    import sys

    code = (
        "import json, sys\n"
        "from strive.cli import main\n"
        "code = main(['rooms', 'no-such-map.png', '--out', 'never-written'])\n"
        "print(json.dumps([code, sorted(sys.modules)]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    rc, loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert rc == 2
    assert "no-such-map.png" in out.stderr
    assert "strive.cli.rooms" in loaded
    unwanted: tuple[str, ...] = ("strive.cli.demo", "strive.cli.eval", "strive.cli.build")
    unwanted += (
        "strive.cli.bench",
        "strive.sim",
        "strive.record",
        "strive.eval",
        "strive.viz",
        "strive.layers.objects",
    )
    assert [m for m in loaded if m.startswith(unwanted) or m in ("scipy", "matplotlib")] == []


@pytest.mark.parametrize("command", _COMMANDS)
def test_rendered_help_has_no_escaped_percent(command: str) -> None:
    # argparse %-formats argument help but not descriptions: "%%" written in a description
    # would show doubled in --help
    text = _subparsers(build_parser())[command].format_help()
    assert "%%" not in text, f"strive {command} --help shows '%%'"
