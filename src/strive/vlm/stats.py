"""Co-occurrence statistics behind the offline reasoner: P(target in room | objects seen).

The statistics (``strive/vlm/data/cooccurrence.json``, built by
``scripts/build_cooccurrence.py`` from the *statistics split* of the shared ProcTHOR houses,
see :func:`house_split`) count, per room type
(Kitchen, LivingRoom, Bedroom, Bathroom), the rooms and the rooms containing each detector
label. The room type is the latent variable:

* ``P(type)`` = share of rooms of that type;
* ``P(label present | type)`` = (rooms of the type with the label + 1) / (rooms of the type + 2)
  (Laplace smoothing, so no label ever rules a type out);
* ``P(type | L) ∝ P(type) · Π_{l ∈ L} P(l | type) ^ τ`` over the set ``L`` of *known* labels
  seen in the room, with the tempering exponent ``τ = 1 / sqrt(|L|)`` because labels of one
  room are correlated evidence (a plain naive Bayes product over 30 kitchen objects would be
  absurdly certain);
* ``P(target | L) = Σ_type P(type | L) · P(target present | type)``.

Labels the table has never seen carry no evidence and are ignored (so does an empty room,
which gets the prior). Only presence is used: rooms are seen partially, so a missing label is
not evidence of absence. Labels are compared by their canonical label
(:func:`strive.core.labels.canonical_label`: case, ``_``, plurals and synonyms folded, so
``"Couches"`` is ``"sofa"`` and ``"tv monitor"`` is ``"tv_monitor"``).

>>> stats = CooccurrenceStats.load()
>>> p_kitchen = stats.target_probability("bed", ["fridge", "stove burner"])
>>> p_bedroom = stats.target_probability("bed", ["dresser", "alarm clock"])
>>> p_kitchen < 0.1 < 0.5 < p_bedroom
True
>>> stats.target_probability("bed", ["zzz unknown thing"]) == stats.target_probability("bed", [])
True
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from strive.core.errors import FileFormatError, InputError
from strive.core.split import STATS_SPLIT_FRACTION, HouseSplit, StatisticsInfo, house_split

__all__ = [
    "STATS_FORMAT",
    "STATS_SPLIT_FRACTION",
    "CooccurrenceStats",
    "HouseSplit",
    "house_split",
    "normalize_label",
    "same_label",
    "statistics_info",
    "stats_sha256",
]

STATS_FORMAT = "strive.cooccurrence"
_HEX = frozenset("0123456789abcdef")


def stats_sha256(path: str | os.PathLike[str] | None = None) -> str:
    """SHA-256 (hex) of a statistics file; ``None``: the file shipped with the package."""
    if path is None:
        data = resources.files("strive.vlm").joinpath("data", "cooccurrence.json").read_bytes()
    else:
        data = Path(path).read_bytes()
    return hashlib.sha256(data).hexdigest()


def statistics_info(path: str | os.PathLike[str] | None = None) -> StatisticsInfo:
    """What an evaluation records about a statistics file (``None``: the packaged one)."""
    stats = CooccurrenceStats.load(path)
    return StatisticsInfo(
        sha256=stats_sha256(path),
        split_files=stats.split_files,
        counted_split=stats.counted_split,
        counted_houses=stats.counted_houses,
    )


def normalize_label(label: str) -> str:
    """Lower-case, trim, ``_`` → space, collapse whitespace: the key used for lookups.

    >>> normalize_label("  TV_Monitor ")
    'tv monitor'
    """
    return " ".join(label.replace("_", " ").lower().split())


def _key(label: str) -> str:
    """The lookup key of a label: its canonical label (synonyms, plurals and case folded)."""
    from strive.core.labels import canonical_label

    return canonical_label(label)


def same_label(a: str, b: str) -> bool:
    """Whether two labels name the same thing: equal canonical labels
    (:func:`strive.core.labels.canonical_label`: case, plurals and the synonyms of the
    label table folded), as a language model reads "lavatory" for a toilet.

    >>> same_label("tv_monitor", "TV monitor"), same_label("lavatory", "toilet")
    (True, True)
    >>> same_label("sofa", "chair")
    False
    """
    return _key(a) == _key(b)


@dataclass(frozen=True)
class CooccurrenceStats:
    """Room-type counts and per-label room counts (see the module docstring).

    Attributes
    ----------
    room_types : dict of str to int
        Number of rooms of each type.
    labels : dict of str to dict of str to int
        Normalised label -> room type -> rooms of the type containing the label.
    source : str
        Where the numbers came from.
    split_files : tuple of str
        Base names of the house files whose ``counted_split`` was counted (houses of these
        files in that split must not be evaluated).
    counted_split : {"statistics", "evaluation"}
        Which part of those files was counted (the file's ``split.counted``; absent means
        ``"statistics"``, the shipped file's).
    counted_houses : frozenset of str
        :func:`~strive.core.split.house_key` of every counted house (the file's
        ``split.houses``; empty when the file does not list them).
    """

    room_types: Mapping[str, int]
    labels: Mapping[str, Mapping[str, int]]
    source: str = ""
    split_files: tuple[str, ...] = ()
    counted_split: HouseSplit = "statistics"
    counted_houses: frozenset[str] = frozenset()

    @classmethod
    def load(cls, path: str | os.PathLike[str] | None = None) -> CooccurrenceStats:
        """Read a statistics file; ``None`` reads the one shipped with the package."""
        if path is None:
            ref = resources.files("strive.vlm").joinpath("data", "cooccurrence.json")
            text = ref.read_text("utf-8")
            where = "strive/vlm/data/cooccurrence.json"
        else:
            p = Path(path)
            where = str(p)
            try:
                text = p.read_text("utf-8")
            except OSError as exc:
                raise FileFormatError(f"{p}: cannot read statistics: {exc}") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"{where}: not valid JSON ({exc.msg})") from None
        if not isinstance(data, dict) or data.get("format") != STATS_FORMAT:
            raise FileFormatError(f"{where}: format must be {STATS_FORMAT!r}")
        if data.get("version") != 1:
            raise FileFormatError(f"{where}: unsupported version {data.get('version')!r}")
        try:
            types = {str(k): int(v) for k, v in data["room_types"].items()}
            labels: dict[str, dict[str, int]] = {}
            for label, per_type in data["labels"].items():
                key = _key(str(label))
                merged = labels.setdefault(key, {})
                for t, c in per_type.items():
                    merged[str(t)] = merged.get(str(t), 0) + int(c)
        except (KeyError, AttributeError, TypeError, ValueError) as exc:
            raise FileFormatError(f"{where}: malformed statistics ({exc})") from None
        if not types or any(v <= 0 for v in types.values()):
            raise FileFormatError(f"{where}: room_types must hold positive room counts")
        split = data.get("split") or {}
        if not isinstance(split, dict):
            raise FileFormatError(f"{where}: split must be an object")
        files = tuple(str(f) for f in split.get("files", ()))
        counted = split.get("counted", "statistics")
        if counted not in ("statistics", "evaluation"):
            raise FileFormatError(
                f"{where}: split.counted must be 'statistics' or 'evaluation'; got {counted!r}"
            )
        keys = split.get("houses", [])
        if not isinstance(keys, list) or not all(
            isinstance(k, str) and len(k) == 16 and all(c in _HEX for c in k) for k in keys
        ):
            raise FileFormatError(
                f"{where}: split.houses must be a list of house keys (16 lower-case hex digits)"
            )
        return cls(
            room_types=types,
            labels=labels,
            source=str(data.get("source", where)),
            split_files=files,
            counted_split=counted,
            counted_houses=frozenset(keys),
        )

    def knows(self, label: str) -> bool:
        """Whether ``label`` is in the table."""
        return _key(label) in self.labels

    def _p_label(self, label: str, room_type: str) -> float:
        n = self.room_types[room_type]
        c = self.labels.get(label, {}).get(room_type, 0)
        return (c + 1.0) / (n + 2.0)

    def room_type_posterior(
        self, labels: Iterable[str], weights: Iterable[float] | None = None
    ) -> dict[str, float]:
        """``P(type | labels)`` over the room types (known labels only, tempered).

        Each known label counts once, its log-likelihood multiplied by ``tau = 1 / sqrt(n)``
        for ``n`` known labels. With ``weights`` (one per label, in [0, 1], e.g. detection
        confidences) a label counts with its largest weight ``w`` and ``n`` is the sum of the
        weights (at least 1), so that weakly supported labels move the posterior less; all
        weights 1 give the unweighted posterior.
        """
        if weights is None:
            weight = {k: 1.0 for k in {_key(s) for s in labels} & self.labels.keys()}
        else:
            labels, weights = list(labels), list(weights)
            if len(weights) != len(labels):
                raise InputError(
                    f"weights: expected one per label ({len(labels)}); got {len(weights)}"
                )
            weight = {}
            for s, wt in zip(labels, weights, strict=True):
                k = _key(s)
                if k in self.labels:
                    weight[k] = max(weight.get(k, 0.0), min(max(float(wt), 0.0), 1.0))
        known = sorted(weight)
        total = sum(self.room_types.values())
        tau = 1.0 / math.sqrt(max(sum(weight.values()), 1.0)) if known else 1.0
        logp = {}
        for t, c in self.room_types.items():
            lp = math.log(c / total)
            for label in known:
                lp += tau * weight[label] * math.log(self._p_label(label, t))
            logp[t] = lp
        top = max(logp.values())
        w = {t: math.exp(v - top) for t, v in logp.items()}
        z = sum(w.values())
        return {t: v / z for t, v in sorted(w.items())}

    def target_probability(
        self, target: str, labels: Iterable[str], weights: Iterable[float] | None = None
    ) -> float:
        """``P(target present in the room | labels seen in it)``, in [0, 1].

        ``weights``: one per label, as in :meth:`room_type_posterior`. A target the table has
        never seen gets the label-free base rate 0.5.
        """
        key = _key(target)
        if key not in self.labels:
            return 0.5
        post = self.room_type_posterior(labels, weights)
        return float(sum(p * self._p_label(key, t) for t, p in post.items()))
