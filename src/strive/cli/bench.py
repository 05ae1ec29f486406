"""``strive bench [NAME...] --json``: run benchmarks and print one JSON object."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from strive.bench import BENCHMARKS, run_benchmark

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> None:
    """Register the ``bench`` subcommand."""
    p = sub.add_parser("bench", help="run speed benchmarks")
    p.add_argument("names", nargs="*", metavar="NAME", help=f"any of {', '.join(BENCHMARKS)}")
    p.add_argument("--json", action="store_true", help="print one JSON object (default)")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")


def run(args: argparse.Namespace) -> int:
    """Run the benchmarks named (all when none) and print ``{name: entry}``."""
    from strive.core.checks import check_option

    names = list(args.names) or list(BENCHMARKS)
    for n in names:
        check_option(n, "NAME", tuple(BENCHMARKS))
    out: dict[str, Any] = {}
    for n in names:
        out[n] = run_benchmark(n, quick=args.quick)
    json.dump(out, sys.stdout, indent=2, sort_keys=True)
    sys.stdout.write("\n")
    return 0
