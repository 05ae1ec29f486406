"""The statistics/evaluation split of house files.

The offline reasoner's co-occurrence statistics are counted only on the *statistics* split of
the shared houses, and the evaluation never draws a house from it. The split is a fixed,
documented function of a house's file base name and line, so it is the same wherever the data
lies and needs no list of houses. :class:`StatisticsInfo` is what a run records about the
statistics it used (the evaluation receives it from the caller, which reads it from
:mod:`strive.vlm.stats`; the evaluation itself does not import the model layer).

>>> house_split("procthor-multiroom.jsonl.gz", 0)
'evaluation'
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

__all__ = ["STATS_SPLIT_FRACTION", "HouseSplit", "StatisticsInfo", "house_key", "house_split"]

HouseSplit = Literal["statistics", "evaluation"]

#: Share of the houses of a file that go to the statistics split.
STATS_SPLIT_FRACTION = 0.3


def house_split(file_name: str, index: int) -> HouseSplit:
    """The split of house ``index`` (0-based line) of the house file named ``file_name``.

    Deterministic and independent of the other houses: the first 8 hex digits of
    ``sha256("<file base name>:<index>")`` read as a fraction of 2³²; below
    :data:`STATS_SPLIT_FRACTION` is ``"statistics"``, the rest is ``"evaluation"``. Only the
    base name of the file counts.
    """
    key = f"{Path(file_name).name}:{int(index)}".encode()
    frac = int(hashlib.sha256(key).hexdigest()[:8], 16) / 2**32
    return "statistics" if frac < STATS_SPLIT_FRACTION else "evaluation"


def house_key(line: str | bytes) -> str:
    """The identity of a house: the first 16 hex digits of the SHA-256 of its JSON line
    (surrounding whitespace and the line break removed; the ``sha256_16`` column of the
    shared houses' ``SOURCES.tsv``). The same house has the same key in every file and at
    every line.

    >>> house_key('{"rooms": []}\\n') == house_key(b'{"rooms": []}')
    True
    """
    raw = line.encode("utf-8") if isinstance(line, str) else bytes(line)
    return hashlib.sha256(raw.strip()).hexdigest()[:16]


@dataclass(frozen=True)
class StatisticsInfo:
    """The statistics a run's reasoner uses, as recorded in its settings.

    Attributes
    ----------
    sha256 : str
        SHA-256 (hex) of the statistics file.
    split_files : tuple of str
        Base names of the house files whose ``counted_split`` was counted: houses of these
        files in that split are never evaluated.
    fraction : float
        :data:`STATS_SPLIT_FRACTION` when the file was built.
    counted_split : {"statistics", "evaluation"}
        The part of those files that was counted: ``"statistics"`` for the shipped file;
        ``"evaluation"`` for a development file counted on the other part
        (``scripts/build_cooccurrence.py --counted-split evaluation``), with which only the
        statistics split can be evaluated.
    counted_houses : frozenset of str
        :func:`house_key` of every house that was counted (the file's ``split.houses``);
        empty for a file that does not list them.
    """

    sha256: str
    split_files: tuple[str, ...] = ()
    fraction: float = STATS_SPLIT_FRACTION
    counted_split: HouseSplit = "statistics"
    counted_houses: frozenset[str] = frozenset()

    def excludes(self, file_name: str, index: int, key: str | None = None) -> bool:
        """Whether house ``index`` of ``file_name`` was counted in the statistics.

        With ``key`` (the house's :func:`house_key`) and a file that lists its houses, the
        answer is whether that house was counted, whatever file or line it is read from: a
        copy of a counted house elsewhere is excluded, and another house that happens to sit
        in a file of the same name at a counted line is not. Otherwise the split of
        ``(file name, index)`` decides (:func:`house_split`).
        """
        if key is not None and self.counted_houses:
            return key in self.counted_houses
        name = Path(file_name).name
        return name in self.split_files and house_split(name, index) == self.counted_split
