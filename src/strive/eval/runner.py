"""Evaluation harness: the same N episodes for every policy, over processes or Ray.

Episodes are drawn from the houses by the seed (episode ``i`` uses the generator seeded with
``[seed, i]``), so reruns and other machines see the same set. With ``difficulty="hard"``
(the default) only houses with at least 4 rooms are drawn and every start is a hard one
(:func:`strive.sim.episodes.is_hard`). Houses of the offline reasoner's statistics split
(:func:`strive.core.split.house_split`) are never evaluated. Records are appended to
``episodes.jsonl`` one line per finished episode (a single write, flushed and fsynced); a
rerun reads the file, drops a torn last line, and runs only what is missing — after a
``kill -9`` nothing is lost or duplicated. ``settings.json``, written before the first
episode, holds the settings that change results; a rerun with other settings is refused.

Worker processes of the local backend die with their parent: a parent-death signal on
Linux (``PR_SET_PDEATHSIG``) and a watchdog thread on the parent's pid everywhere; on
``KeyboardInterrupt`` (SIGINT, or SIGTERM turned into one by the CLI) the pool is shut down
and its workers terminated, the records already written stay.
"""

from __future__ import annotations

import functools
import json
import logging
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, cast, get_args

import numpy as np

from strive.core.checks import check_int, check_option, check_positive
from strive.core.defaults import SUCCESS_DISTANCE_M
from strive.core.errors import ConfigurationError, FileFormatError, InputError
from strive.core.graph import atomic_write_text
from strive.core.split import StatisticsInfo
from strive.eval.episode import DETECTOR_PROFILES, DetectorProfile, EpisodeOutcome, run_episode
from strive.eval.metrics import aggregate, bootstrap_ci, mcnemar_exact, median
from strive.policy import POLICIES, PolicyConfig, PolicyName
from strive.protocols import VLMFactory
from strive.sim.episodes import DIFFICULTIES, HARD_MIN_ROOMS, Difficulty
from strive.sim.noise import NOISE_LEVELS, NoiseLevel

__all__ = [
    "ABLATIONS",
    "BACKENDS",
    "RESULT_KEYS",
    "Ablation",
    "Backend",
    "EpisodeSpec",
    "EvalConfig",
    "HouseSource",
    "StoredEpisode",
    "ablation_config",
    "load_records",
    "make_episode_specs",
    "paired_statistics",
    "run_evaluation",
    "run_names",
    "settings_for",
    "stored_episode",
    "summarize",
]

logger = logging.getLogger(__name__)

#: ``settings.json`` keys that change results; a rerun must match them (DESIGN.md §9).
RESULT_KEYS: tuple[str, ...] = (
    "seed",
    "houses",
    "procedural_houses",
    "procedural_rooms",
    "difficulty",
    "noise",
    "noise_sha256",
    "detector",
    "vlm",
    "model",
    "base_url",
    "max_steps",
    "success_distance_m",
    "stats_sha256",
    "stats_split",
    "reasoner_options",
)


Ablation = Literal["early_stop", "penalty", "verification", "room_selection"]
"""A switch of :class:`~strive.policy.PolicyConfig` to turn off (:func:`ablation_config`): the
early stop, the time penalty, target verification or the VLM's room selection."""
ABLATIONS: tuple[Ablation, ...] = get_args(Ablation)


def ablation_config(base: PolicyConfig, ablation: Ablation) -> PolicyConfig:
    """``base`` with the switch of ``ablation`` turned off.

    ``early_stop`` → ``early_stop=False``; ``penalty`` → ``time_penalty=False``;
    ``verification`` → ``verify=False, reverify=False``; ``room_selection`` →
    ``room_selection=False``.
    """
    check_option(ablation, "ablate", ABLATIONS)
    update: dict[str, bool] = {
        "early_stop": {"early_stop": False},
        "penalty": {"time_penalty": False},
        "verification": {"verify": False, "reverify": False},
        "room_selection": {"room_selection": False},
    }[ablation]
    return base.model_copy(update=update)


def run_names(policies: Sequence[str], ablate: Sequence[str]) -> tuple[str, ...]:
    """Policy names of a run: ``policies`` then ``strive-no_<ablation>`` for each ablation."""
    return (*policies, *(f"strive-no_{a}" for a in ablate))


def _split_name(name: str) -> tuple[PolicyName, Ablation | None]:
    if name.startswith("strive-no_"):
        return "strive", name[len("strive-no_") :]  # type: ignore[return-value]
    return name, None  # type: ignore[return-value]


@dataclass(frozen=True)
class HouseSource:
    """Where houses come from: ProcTHOR files, or procedural houses when ``paths`` is empty.

    Attributes
    ----------
    paths : tuple of str
        ProcTHOR ``.jsonl(.gz)`` or ``.json(.gz)`` files, or folders of JSON Lines files
        (:func:`strive.sim.procthor.procthor_files`); every house in them is indexed in order.
    procedural_houses : int
        Number of procedural houses when ``paths`` is empty.
    procedural_rooms : (int, int)
        Room-count range of procedural houses (default 6–10: large enough for hard
        episodes). Up to 10 rooms :func:`~strive.sim.procedural.generate_house`; above,
        :func:`~strive.sim.procedural.generate_building` (homes at even, offices at odd
        indices), up to 25.
    """

    paths: tuple[str, ...] = ()
    procedural_houses: int = 8
    procedural_rooms: tuple[int, int] = (6, 10)

    def _procedural_rooms(self, index: int) -> tuple[np.random.Generator, int]:
        lo, hi = self.procedural_rooms
        rng = np.random.default_rng([7919, index])
        return rng, int(rng.integers(lo, hi + 1))

    def locate(self, index: int) -> tuple[str | None, int]:
        """``(house file, index in that file)`` of house ``index`` (file ``None``: procedural)."""
        if not self.paths:
            return None, index
        from strive.sim.procthor import count_procthor_houses

        offset = 0
        for f in self._files():
            n = count_procthor_houses(f)
            if index < offset + n:
                return f, index - offset
            offset += n
        raise InputError(f"house index {index} is out of range (there are {offset} houses)")

    def room_counts(self) -> list[int]:
        """Rooms of every house, in index order (read from the JSON, no house is built)."""
        if not self.paths:
            return [self._procedural_rooms(i)[1] for i in range(self.procedural_houses)]
        return [rooms for rooms, _ in _house_index(tuple(self._files()))]

    def house_keys(self) -> list[str | None]:
        """:func:`~strive.core.split.house_key` of every house, in index order (``None`` for
        procedural houses)."""
        if not self.paths:
            return [None] * self.procedural_houses
        return [key for _, key in _house_index(tuple(self._files()))]

    def file_names(self) -> list[tuple[str | None, int]]:
        """``locate`` of every house, in index order."""
        if not self.paths:
            return [(None, i) for i in range(self.procedural_houses)]
        from strive.sim.procthor import count_procthor_houses

        out: list[tuple[str | None, int]] = []
        for f in self._files():
            out.extend((f, i) for i in range(count_procthor_houses(f)))
        return out

    def count(self) -> int:
        """Number of houses."""
        if not self.paths:
            return self.procedural_houses
        from strive.sim.procthor import count_procthor_houses

        return sum(count_procthor_houses(p) for p in self._files())

    def _files(self) -> list[str]:
        """The house files of ``paths`` (:func:`strive.sim.procthor.procthor_files` of each)."""
        from strive.sim.procthor import procthor_files

        return [str(f) for p in self.paths for f in procthor_files(p)]

    def load(self, index: int) -> Any:
        """House number ``index`` (a :class:`strive.sim.house.House`)."""
        if not self.paths:
            from strive.sim.procedural import generate_house

            rng, n_rooms = self._procedural_rooms(index)
            if n_rooms > 10:
                from strive.sim.procedural import generate_building

                return generate_building(
                    n_rooms=n_rooms, kind="office" if index % 2 else "home", rng=rng
                )
            return generate_house(n_rooms=n_rooms, rng=rng)
        from strive.sim.procthor import count_procthor_houses, load_procthor_houses

        offset = 0
        for f in self._files():
            n = count_procthor_houses(f)
            if index < offset + n:
                return load_procthor_houses(f, indices=[index - offset])[0]
            offset += n
        raise InputError(f"house index {index} is out of range (there are {offset} houses)")


@functools.lru_cache(maxsize=8)
def _house_index(files: tuple[str, ...]) -> tuple[tuple[int, str], ...]:
    """Rooms and :func:`~strive.core.split.house_key` of every house of ``files`` (read from
    the JSON; cached per file list)."""
    from strive.core.split import house_key
    from strive.sim.procthor import house_texts

    out: list[tuple[int, str]] = []
    for f in files:
        for n, text in enumerate(house_texts(f)):
            try:
                rooms = json.loads(text).get("rooms", [])
            except (json.JSONDecodeError, AttributeError):
                raise FileFormatError(f"{f}: house {n} is not a house JSON object") from None
            out.append((len(rooms) if isinstance(rooms, list) else 0, house_key(text)))
    return tuple(out)


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run: a house, an episode index inside the draw, and its seed."""

    index: int
    house_index: int
    seed: int


Backend = Literal["local", "ray"]
"""Where episodes run: ``"local"`` in worker processes of this machine, ``"ray"`` as Ray tasks."""
BACKENDS: tuple[Backend, ...] = get_args(Backend)


@dataclass(frozen=True)
class EvalConfig:
    """Configuration of :func:`run_evaluation` (recorded in ``summary.json``).

    ``vlm_factory`` builds the VLM named by ``vlm``/``model``/``base_url`` inside each worker
    (:func:`strive.vlm.make_vlm`, injected by the CLI: the evaluation does not import
    :mod:`strive.vlm`); it is needed by every policy but ``frontier`` and is not recorded.
    ``statistics`` describes the offline reasoner's co-occurrence statistics
    (:func:`strive.vlm.stats.statistics_info`, injected by the CLI): houses of their
    statistics split are never drawn, and its hash is recorded. ``None`` excludes no house and
    records no hash. ``reasoner_options`` records the offline reasoner's keyword arguments
    that the factory was built with (``strive eval --reasoner-option``; the factory applies
    them, this records them in the settings, where they change what a resume accepts).
    """

    episodes: int = 20
    policies: tuple[PolicyName, ...] = POLICIES
    detector: DetectorProfile = "realistic"
    noise: NoiseLevel = "realistic"
    difficulty: Difficulty = "hard"
    ablate: tuple[Ablation, ...] = ()
    seed: int = 0
    workers: int = 1
    backend: Backend = "local"
    ray_address: str | None = None
    vlm: str = "offline"
    model: str | None = None
    base_url: str | None = None
    max_steps: int = 500
    success_distance_m: float = SUCCESS_DISTANCE_M
    vlm_factory: VLMFactory | None = field(default=None, compare=False, repr=False)
    statistics: StatisticsInfo | None = field(default=None, compare=False, repr=False)
    reasoner_options: tuple[tuple[str, float | str], ...] = ()

    def validate(self) -> EvalConfig:
        """Check every field; raise with the parameter named."""
        check_int(self.episodes, "episodes", minimum=1)
        check_int(self.workers, "workers", minimum=1)
        check_int(self.max_steps, "max_steps", minimum=1)
        check_option(self.detector, "detector", DETECTOR_PROFILES)
        check_option(self.noise, "noise", NOISE_LEVELS)
        check_option(self.difficulty, "difficulty", DIFFICULTIES)
        for a in self.ablate:
            check_option(a, "ablate", ABLATIONS)
        if len(set(self.ablate)) != len(self.ablate):
            raise InputError(f"ablate must not repeat; got {list(self.ablate)}")
        check_positive(self.success_distance_m, "success_distance_m")
        check_option(self.backend, "backend", BACKENDS)
        if not self.policies:
            raise InputError("policies must name at least one policy")
        for p in self.policies:
            check_option(p, "policy", POLICIES)
        if len(set(self.policies)) != len(self.policies):
            raise InputError(f"policies must not repeat; got {list(self.policies)}")
        check_option(self.vlm, "vlm", ("offline", "openai", "gemini"))
        if self.ray_address is not None and self.backend != "ray":
            raise ConfigurationError("ray_address needs backend 'ray'")
        if self.reasoner_options and self.vlm != "offline":
            raise ConfigurationError(
                "reasoner_options: only the offline reasoner takes them (--reasoner-option); "
                f"got vlm {self.vlm!r}"
            )
        names = [name for name, _ in self.reasoner_options]
        if len(set(names)) != len(names):
            raise InputError(f"reasoner_options must not repeat a name; got {names}")
        if self.vlm_factory is None and any(p != "frontier" for p in self.policies):
            raise ConfigurationError(
                "vlm_factory is needed by every policy but 'frontier': pass the factory that "
                "builds the VLM named by vlm/model/base_url (the CLI passes strive.vlm.make_vlm)"
            )
        return self

    @property
    def names(self) -> tuple[str, ...]:
        """The policies of the run with the ablation variants (:func:`run_names`)."""
        return run_names(self.policies, self.ablate)


def make_episode_specs(
    n_houses: int, *, episodes: int, seed: int, houses: Sequence[int] | None = None
) -> list[EpisodeSpec]:
    """The seeded draw of ``episodes`` (house, seed) pairs, houses spread evenly.

    ``houses`` restricts the draw to these house indices (default: all ``n_houses``).
    """
    pool = np.arange(n_houses) if houses is None else np.asarray(list(houses), dtype=np.int64)
    if len(pool) == 0:
        raise InputError("no house to draw episodes from")
    rng = np.random.default_rng([seed, 0])
    order = rng.permutation(pool)
    return [
        EpisodeSpec(index=i, house_index=int(order[i % len(pool)]), seed=int(rng.integers(2**31)))
        for i in range(episodes)
    ]


def eligible_houses(source: HouseSource, config: EvalConfig) -> list[int]:
    """House indices the run may draw: not counted in the statistics
    (:meth:`StatisticsInfo.excludes`: by the house's key when the statistics file lists its
    houses, else by the split of its file name and line), and with ``difficulty="hard"`` at
    least 4 rooms."""
    stats = config.statistics
    rooms = source.room_counts() if config.difficulty == "hard" else None
    keys = source.house_keys() if stats is not None and stats.counted_houses else None
    out = []
    for i, (f, k) in enumerate(source.file_names()):
        key = keys[i] if keys is not None else None
        if f is not None and stats is not None and stats.excludes(f, k, key):
            continue
        if rooms is not None and rooms[i] < HARD_MIN_ROOMS:
            continue
        out.append(i)
    if not out:
        why = f" with at least {HARD_MIN_ROOMS} rooms" if config.difficulty == "hard" else ""
        split = stats.counted_split if stats is not None else "statistics"
        raise InputError(
            f"houses: no house{why} outside the {split} split"
            + (" (use --difficulty any or larger houses)" if why else "")
        )
    return out


def _episode_for(house: Any, spec: EpisodeSpec, gt: Any, config: EvalConfig) -> Any:
    from strive.sim.episodes import generate_episodes

    rng = np.random.default_rng([spec.seed, 3])
    eps = generate_episodes(
        house,
        rng=rng,
        per_category=1,
        gt_map=gt,
        success_distance_m=config.success_distance_m,
        difficulty=config.difficulty,
    )
    if not eps:
        return None
    return eps[int(rng.integers(len(eps)))]


def _record_key(record: dict[str, Any]) -> tuple[str, int]:
    return (str(record["policy"]), int(record["index"]))


def _run_shard(
    source: HouseSource,
    house_index: int,
    specs: Sequence[EpisodeSpec],
    policies: Sequence[str],
    config: EvalConfig,
    done: frozenset[tuple[str, int]] = frozenset(),
) -> Iterator[dict[str, Any]]:
    """Run every (episode, policy) of one house not yet done; yields records.

    ``policies`` are run names (:func:`run_names`): ``strive-no_<ablation>`` runs ``strive``
    with :func:`ablation_config`.
    """
    from strive.sim.noise import noise_config
    from strive.sim.world import ground_truth_map

    house = source.load(house_index)
    house_file, index_in_file = source.locate(house_index)
    where = {
        "source_index": house_index,
        "house_file": Path(house_file).name if house_file is not None else None,
        "house_index": index_in_file,
    }
    gt = ground_truth_map(house)
    factory = config.vlm_factory
    vlm = (
        None
        if factory is None
        else factory(config.vlm, model=config.model, base_url=config.base_url)
    )
    noise = noise_config(config.noise)
    for spec in specs:
        episode = None
        drawn = False
        for name in policies:
            if (name, spec.index) in done:
                continue
            if not drawn:
                episode, drawn = _episode_for(house, spec, gt, config), True
            if episode is None:
                yield {
                    "index": spec.index,
                    "policy": name,
                    **where,
                    "skipped": f"no {config.difficulty} episode with a reachable target category",
                }
                continue
            outcome = _run_named(house, episode, gt, spec, name, config, vlm, noise)
            yield {"index": spec.index, **where, **outcome.record, "policy": name}


def _run_named(
    house: Any,
    episode: Any,
    gt: Any,
    spec: EpisodeSpec,
    name: str,
    config: EvalConfig,
    vlm: Any,
    noise: Any,
) -> EpisodeOutcome:
    """Run the run name ``name`` (``strive-no_<ablation>``: ``strive`` with
    :func:`ablation_config`) on one drawn episode with the run's settings."""
    base, ablation = _split_name(name)
    pcfg = PolicyConfig(max_steps=config.max_steps, success_distance_m=config.success_distance_m)
    return run_episode(
        house,
        episode,
        policy=base,
        vlm=vlm,
        detector=config.detector,
        seed=spec.seed,
        config=pcfg if ablation is None else ablation_config(pcfg, ablation),
        gt_map=gt,
        noise=noise,
    )


def _shard_list(
    source: HouseSource,
    house_index: int,
    specs: Sequence[EpisodeSpec],
    policies: Sequence[str],
    config: EvalConfig,
    done: frozenset[tuple[str, int]],
) -> list[dict[str, Any]]:
    return list(_run_shard(source, house_index, specs, policies, config, done))


def load_records(path: Path) -> list[dict[str, Any]]:
    """Records of an ``episodes.jsonl``; a torn last line (a crash mid-write) is cut off."""
    if not path.exists():
        return []
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if end < len(data):
        # the last line has no newline: the writer died mid-line; drop it from the file
        with path.open("r+b") as fh:
            fh.truncate(end)
    records: list[dict[str, Any]] = []
    for n, line in enumerate(data[:end].splitlines(), start=1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            raise FileFormatError(f"{path}: line {n} is not JSON") from None
    return records


def _append(path: Path, record: dict[str, Any]) -> None:
    line = (json.dumps(record, sort_keys=True) + "\n").encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)


class _Progress:
    def __init__(self, total: int, done: int) -> None:
        self.total = total
        self.done = done
        self.tty = sys.stderr.isatty()
        self.t0 = time.perf_counter()

    def tick(self, record: dict[str, Any]) -> None:
        self.done += 1
        if self.tty:
            width = 30
            k = int(width * self.done / max(self.total, 1))
            sys.stderr.write(
                f"\r[{'#' * k}{'.' * (width - k)}] {self.done}/{self.total} "
                f"{record.get('policy', '')} {'ok' if record.get('success') else '--'}   "
            )
            sys.stderr.flush()
        else:
            logger.info("episode %d/%d done", self.done, self.total)

    def close(self) -> None:
        if self.tty:
            sys.stderr.write("\n")


def settings_for(config: EvalConfig, source: HouseSource) -> dict[str, Any]:
    """The settings of a run that change its results (:data:`RESULT_KEYS`)."""
    from strive.sim.noise import noise_sha256

    stats = config.statistics
    return {
        "seed": config.seed,
        "houses": [str(Path(p).resolve()) for p in source.paths],
        "procedural_houses": None if source.paths else source.procedural_houses,
        "procedural_rooms": None if source.paths else list(source.procedural_rooms),
        "difficulty": config.difficulty,
        "noise": config.noise,
        "noise_sha256": noise_sha256(),
        "detector": config.detector,
        "vlm": config.vlm,
        "model": config.model or _default_model(config),
        "base_url": config.base_url,
        "max_steps": config.max_steps,
        "success_distance_m": config.success_distance_m,
        "stats_sha256": stats.sha256 if stats is not None else None,
        "stats_split": _split_settings(stats) if stats is not None else None,
        # only when set, so that the settings of runs without options keep their form
        **({"reasoner_options": dict(config.reasoner_options)} if config.reasoner_options else {}),
    }


def _split_settings(stats: StatisticsInfo) -> dict[str, Any]:
    """``stats_split`` of the settings; ``counted`` only when it is not the statistics split,
    ``houses`` (how many the file lists) only when it lists them."""
    out: dict[str, Any] = {"fraction": stats.fraction, "files": list(stats.split_files)}
    if stats.counted_split != "statistics":
        out["counted"] = stats.counted_split
    if stats.counted_houses:
        out["houses"] = len(stats.counted_houses)
    return out


@dataclass(frozen=True)
class StoredEpisode:
    """One episode of a ``strive eval`` folder, drawn again from its ``settings.json``.

    Attributes
    ----------
    index : int
        The episode's index in ``episodes.jsonl``.
    spec : EpisodeSpec
        Its (house, seed) draw.
    house, episode, gt_map
        The house, the start and target, and the house's ground-truth map.
    config : EvalConfig
        The run's settings (with the VLM factory given to :func:`stored_episode`).
    records : dict of str to dict
        The stored record of each policy run on the episode, by run name.
    """

    index: int
    spec: EpisodeSpec
    house: Any
    episode: Any
    gt_map: Any
    config: EvalConfig
    records: dict[str, dict[str, Any]]

    def run(self, policy: str = "strive") -> EpisodeOutcome:
        """Run ``policy`` (a run name: ``strive``, ``strive-no_<ablation>``, ...) on the
        episode as the evaluation ran it."""
        from strive.sim.noise import noise_config

        name = check_option(policy, "policy", run_names(POLICIES, ABLATIONS))
        cfg = self.config
        factory = cfg.vlm_factory
        if name != "frontier" and factory is None:
            raise ConfigurationError(f"vlm_factory is needed to run {policy!r}")
        vlm = (
            None
            if name == "frontier" or factory is None
            else factory(cfg.vlm, model=cfg.model, base_url=cfg.base_url)
        )
        return _run_named(
            self.house,
            self.episode,
            self.gt_map,
            self.spec,
            name,
            cfg,
            vlm,
            noise_config(cfg.noise),
        )


def stored_episode(
    eval_dir: str | os.PathLike[str],
    index: int,
    *,
    vlm_factory: VLMFactory | None = None,
    statistics: StatisticsInfo | None = None,
) -> StoredEpisode:
    """Episode ``index`` of the evaluation stored in ``eval_dir``, to run again.

    The episode is drawn from ``settings.json`` exactly as the run drew it: same houses,
    statistics split, difficulty, seeds and settings. ``vlm_factory`` and ``statistics``
    are what :class:`EvalConfig` takes (the CLI passes :func:`strive.vlm.make_vlm` and
    :func:`strive.vlm.stats.statistics_info`); the run's ``reasoner_options``, if any, are
    passed to ``vlm_factory`` as its ``reasoner_options`` keyword.

    Raises
    ------
    FileFormatError
        ``eval_dir`` has no readable ``settings.json``.
    ConfigurationError
        ``statistics`` are not the statistics the run used (their hash differs), so the
        houses it could draw would differ.
    InputError
        ``index`` is not an episode of the run.
    """
    from strive.sim.world import ground_truth_map

    folder = Path(eval_dir)
    path = folder / "settings.json"
    try:
        settings = json.loads(path.read_text("utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise FileFormatError(f"{path}: cannot read the run's settings ({exc})") from None
    records = [r for r in load_records(folder / "episodes.jsonl") if "skipped" not in r]
    indices = {int(r["index"]) for r in records}
    index = check_int(index, "index", minimum=0)
    if index not in indices:
        raise InputError(
            f"index: episode {index} has no record in {folder / 'episodes.jsonl'}"
            f" ({len(indices)} episodes stored)"
        )
    stored_hash = settings.get("stats_sha256")
    if stored_hash is not None and (statistics is None or statistics.sha256 != stored_hash):
        got = None if statistics is None else statistics.sha256
        raise ConfigurationError(
            f"statistics: the run used statistics {stored_hash[:12]}, given {str(got)[:12]}"
        )
    vlm = str(settings.get("vlm", "offline"))
    options = dict(settings.get("reasoner_options") or {})
    if options and vlm_factory is not None:
        # the run's reasoner options go to the factory as the CLI passed them (a factory
        # for such a run takes them: strive.vlm.make_vlm does)
        vlm_factory = functools.partial(cast(Any, vlm_factory), reasoner_options=options)
    cfg = EvalConfig(
        episodes=index + 1,
        # which policies run does not change the draw; without a factory only frontier can
        policies=POLICIES if vlm_factory is not None else ("frontier",),
        detector=settings["detector"],
        noise=settings["noise"],
        difficulty=settings["difficulty"],
        seed=int(settings["seed"]),
        vlm=vlm,
        # the offline reasoner's recorded model name is its default
        model=None if vlm == "offline" else settings.get("model"),
        base_url=settings.get("base_url"),
        max_steps=int(settings["max_steps"]),
        success_distance_m=float(settings["success_distance_m"]),
        vlm_factory=vlm_factory,
        statistics=statistics,
        reasoner_options=tuple(options.items()),
    ).validate()
    houses = tuple(settings["houses"] or ())
    source = (
        HouseSource(paths=houses)
        if houses
        else HouseSource(
            paths=(),
            procedural_houses=int(settings["procedural_houses"]),
            procedural_rooms=tuple(settings["procedural_rooms"]),
        )
    )
    specs = make_episode_specs(
        source.count(), episodes=index + 1, seed=cfg.seed, houses=eligible_houses(source, cfg)
    )
    spec = specs[index]
    house = source.load(spec.house_index)
    gt = ground_truth_map(house)
    episode = _episode_for(house, spec, gt, cfg)
    return StoredEpisode(
        index=index,
        spec=spec,
        house=house,
        episode=episode,
        gt_map=gt,
        config=cfg,
        records={str(r["policy"]): r for r in records if int(r["index"]) == index},
    )


_OUTPUTS = ("episodes.jsonl", "summary.json", "summary.png", "settings.json")


def _prepare_out(out: Path, settings: dict[str, Any], *, overwrite: bool) -> None:
    """Create ``out`` and write ``settings.json``, or refuse a mismatching rerun."""
    stored_path = out / "settings.json"
    if overwrite:
        for name in _OUTPUTS:
            (out / name).unlink(missing_ok=True)
    elif stored_path.exists():
        try:
            stored = json.loads(stored_path.read_text("utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise FileFormatError(
                f"{stored_path}: cannot read the stored settings ({exc}); use --overwrite"
            ) from None
        keys = [k for k in RESULT_KEYS if stored.get(k) != settings.get(k)]
        if keys:
            diff = ", ".join(
                f"{k} (stored {stored.get(k)!r}, now {settings.get(k)!r})" for k in keys
            )
            raise ConfigurationError(
                f"{out}: settings differ from the run stored there: {diff}; "
                "use another --out or pass --overwrite to start again"
            )
        return
    elif (out / "episodes.jsonl").exists() or (out / "summary.json").exists():
        raise ConfigurationError(
            f"{out}: holds results but no settings.json, so a resume cannot be checked; "
            "pass --overwrite to start again"
        )
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(stored_path, json.dumps(settings, indent=2, sort_keys=True) + "\n")


def run_evaluation(
    source: HouseSource,
    config: EvalConfig,
    out_dir: str | os.PathLike[str],
    *,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    overwrite: bool = False,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) an evaluation and write ``settings.json``, ``episodes.jsonl``,
    ``summary.json`` and ``summary.png``.

    Parameters
    ----------
    source : HouseSource
    config : EvalConfig
    out_dir : path
    on_record : callable, optional
        Called with every new record.
    overwrite : bool
        Delete the outputs of an earlier run in ``out_dir`` first.
    log : callable, optional
        Receives progress notes such as the resume count (default: the module logger).

    Raises
    ------
    ConfigurationError
        ``out_dir`` holds a run with other result-changing settings (the message names the
        keys), or results without ``settings.json``.

    Returns
    -------
    dict
        The summary: ``{"policies": {name: metrics}, "paired": {...}, "config": {...}}``.
    """
    config.validate()
    note = log if log is not None else logger.info
    out = Path(out_dir)
    n_houses = source.count()
    houses = eligible_houses(source, config)
    settings = settings_for(config, source)
    _prepare_out(out, settings, overwrite=overwrite)
    records_path = out / "episodes.jsonl"
    existing = load_records(records_path)
    done = frozenset(_record_key(r) for r in existing if "policy" in r and "index" in r)
    specs = make_episode_specs(n_houses, episodes=config.episodes, seed=config.seed, houses=houses)
    names = config.names
    shards: dict[int, list[EpisodeSpec]] = {}
    for s in specs:
        if any((p, s.index) not in done for p in names):
            shards.setdefault(s.house_index, []).append(s)
    total = len(specs) * len(names)
    todo = sum(1 for s in specs for p in names if (p, s.index) not in done)
    if total - todo:
        note(f"resuming {out}: {total - todo} of {total} episodes already done, {todo} to run")
    progress = _Progress(total=total, done=total - todo)

    def sink(rec: dict[str, Any]) -> None:
        _append(records_path, rec)
        progress.tick(rec)
        if on_record is not None:
            on_record(rec)

    try:
        if config.backend == "ray":
            _run_ray(_Work(source, shards, config, done), sink)
        elif config.workers > 1:
            _run_processes(_Work(source, shards, config, done), sink)
        else:
            for h, sp in shards.items():
                for rec in _run_shard(source, h, sp, names, config, done):
                    sink(rec)
    finally:
        progress.close()
    summary = summarize(load_records(records_path), config, source, n_houses=n_houses)
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2))
    _plot(summary, out / "summary.png")
    return summary


def _worker_init(parent_pid: int) -> None:
    """Initializer of local worker processes: die with the parent, leave SIGINT to it."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            pr_set_pdeathsig = 1
            libc.prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - exotic libc
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watchdog() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watchdog, name="strive-parent-watchdog", daemon=True).start()


@dataclass(frozen=True)
class _Work:
    """What a parallel backend runs: every house shard's episodes that are not in ``done``."""

    source: HouseSource
    shards: dict[int, list[EpisodeSpec]]
    config: EvalConfig
    done: frozenset[tuple[str, int]]


def _run_processes(work: _Work, sink: Callable[[dict[str, Any]], None]) -> None:
    import concurrent.futures as cf
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    pool = cf.ProcessPoolExecutor(
        max_workers=work.config.workers,
        mp_context=ctx,
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )
    try:
        futures = [
            pool.submit(_one_episode, work.source, h, s, policy, work.config)
            for h, sp in work.shards.items()
            for s in sp
            for policy in work.config.names
            if (policy, s.index) not in work.done
        ]
        for fut in cf.as_completed(futures):
            sink(fut.result())
    except BaseException:
        # interrupted or failed: stop the workers now, keep what was written
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
        raise
    pool.shutdown(wait=True)


def _one_episode(
    source: HouseSource, house_index: int, spec: EpisodeSpec, policy: str, config: EvalConfig
) -> dict[str, Any]:
    recs = list(_run_shard(source, house_index, [spec], [policy], config))
    return recs[0]


def _run_ray(work: _Work, sink: Callable[[dict[str, Any]], None]) -> None:
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - exercised without the extra
        from strive.core.errors import MissingDependencyError

        raise MissingDependencyError(
            'the ray backend needs Ray: pip install "strive[ray]"'
        ) from exc
    started = False
    reaper = None
    if not ray.is_initialized():
        kwargs: dict[str, Any] = (
            {"address": work.config.ray_address}
            if work.config.ray_address
            else {
                "num_cpus": work.config.workers,
                "include_dashboard": False,
            }
        )
        # A local cluster started here shares the driver's fate: Ray ends its GCS, raylet and
        # task workers with a killed driver, and a watcher process (strive.eval._reaper)
        # kills whatever else of the cluster outlives it (dashboard and runtime-env agents).
        from strive.eval._reaper import start_reaper

        reaper = start_reaper() if not work.config.ray_address else None
        ray.init(ignore_reinit_error=True, log_to_driver=False, **kwargs)
        started = True
    pending: list[Any] = []
    try:
        remote = ray.remote(_shard_list)
        pending = [
            remote.remote(work.source, h, sp, work.config.names, work.config, work.done)
            for h, sp in work.shards.items()
        ]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for rec in ray.get(ready[0]):
                sink(rec)
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started:
            ray.shutdown()
        from strive.eval._reaper import stop_reaper

        stop_reaper(reaper)


def paired_statistics(
    records: Iterable[dict[str, Any]], names: Sequence[str], *, seed: int
) -> dict[str, dict[str, Any]]:
    """``{"A-vs-B": {"episodes", "spl_diff", "spl_diff_ci", "mcnemar_p"}}`` for every pair.

    Pairs follow the order strive, strive-no_*, viewpoint, frontier (then any other name);
    only episodes both policies finished count. ``spl_diff`` = mean(SPL_A − SPL_B); its 95 %
    interval is a 10,000-resample percentile bootstrap seeded by ``seed``; ``mcnemar_p`` is
    the exact two-sided McNemar test on success (1.0 without discordant pairs).
    """
    rank = {"strive": 0, "viewpoint": 2, "frontier": 3}
    order = sorted(names, key=lambda n: (rank.get(n, 1 if n.startswith("strive-no_") else 4),))
    by: dict[str, dict[int, dict[str, Any]]] = {n: {} for n in order}
    for r in records:
        if "skipped" in r or r.get("policy") not in by:
            continue
        by[str(r["policy"])][int(r["index"])] = r
    out: dict[str, dict[str, Any]] = {}
    for i, a in enumerate(order):
        for b in order[i + 1 :]:
            shared = sorted(set(by[a]) & set(by[b]))
            diffs = [float(by[a][k]["spl"]) - float(by[b][k]["spl"]) for k in shared]
            only_a = sum(1 for k in shared if by[a][k]["success"] and not by[b][k]["success"])
            only_b = sum(1 for k in shared if by[b][k]["success"] and not by[a][k]["success"])
            out[f"{a}-vs-{b}"] = {
                "episodes": len(shared),
                "spl_diff": sum(diffs) / len(diffs) if diffs else 0.0,
                "spl_diff_ci": bootstrap_ci(diffs, seed=seed),
                "mcnemar_p": mcnemar_exact(only_a, only_b),
                "only_a_succeeded": only_a,
                "only_b_succeeded": only_b,
            }
    return out


def summarize(
    records: Iterable[dict[str, Any]], config: EvalConfig, source: HouseSource, *, n_houses: int
) -> dict[str, Any]:
    """``{"policies": {NAME: metrics}, "paired": {...}, "config": {...}}`` (DESIGN.md §7, §9).

    Each policy adds ``success_rate_ci`` and ``spl_ci`` (95 % percentile bootstrap, 10,000
    resamples seeded by ``config.seed``, over the episodes in index order, so the intervals do
    not depend on the order the records were written in) and ``room_decisions_per_episode``
    (median of the next-room and early-stop decisions per episode, fallbacks included).
    """
    from strive import __version__

    all_records = list(records)
    houses = eligible_houses(source, config)
    wanted = {
        s.index
        for s in make_episode_specs(
            n_houses, episodes=config.episodes, seed=config.seed, houses=houses
        )
    }
    # Episode order, not the order the workers finished in: the bootstrap resamples by
    # position, so an interval must not depend on scheduling.
    rows = sorted(
        (r for r in all_records if "skipped" not in r and int(r["index"]) in wanted),
        key=lambda r: int(r["index"]),
    )
    policies: dict[str, Any] = {}
    for p in config.names:
        mine = [r for r in rows if r.get("policy") == p]
        m: dict[str, Any] = dict(aggregate(mine))
        m["success_rate_ci"] = bootstrap_ci(
            [1.0 if r["success"] else 0.0 for r in mine], seed=config.seed
        )
        m["spl_ci"] = bootstrap_ci([float(r["spl"]) for r in mine], seed=config.seed)
        m["room_decisions_per_episode"] = median([float(r.get("room_decisions", 0)) for r in mine])
        policies[p] = m
    settings = settings_for(config, source)
    return {
        "policies": policies,
        "paired": paired_statistics(rows, config.names, seed=config.seed),
        "config": {
            **settings,
            "episodes": config.episodes,
            "policies": list(config.names),
            "ablate": list(config.ablate),
            "houses": list(source.paths)
            if source.paths
            else f"procedural x{source.procedural_houses}",
            "n_houses": n_houses,
            "eligible_houses": len(houses),
            "backend": config.backend,
            "workers": config.workers,
            "version": __version__,
            "skipped_episodes": len(
                {
                    int(r["index"])
                    for r in all_records
                    if "skipped" in r and int(r["index"]) in wanted
                }
            ),
        },
    }


def _default_model(config: EvalConfig) -> str:
    """The model the factory's VLM reports (``""`` without a factory)."""
    if config.vlm_factory is None:
        return ""
    vlm = config.vlm_factory(config.vlm, model=None, base_url=config.base_url)
    return str(getattr(vlm, "model", ""))


def _plot(summary: dict[str, Any], path: Path) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        logger.warning('no summary plot: install matplotlib (pip install "strive[plot]")')
        return
    names = list(summary["policies"])
    # (field, legend, field of its 95 % interval)
    metrics = [
        ("success_rate", "success rate", "success_rate_ci"),
        ("spl", "SPL", "spl_ci"),
        ("soft_spl", "SoftSPL", None),
    ]
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=120)
    width = 0.8 / len(metrics)
    for k, (m, label, ci_key) in enumerate(metrics):
        rows = [summary["policies"][n] for n in names]
        vals = np.array([r[m] for r in rows], dtype=float)
        err = None
        if ci_key is not None and all(ci_key in r for r in rows):
            ci = np.array([r[ci_key] for r in rows], dtype=float)
            err = np.clip(np.stack([vals - ci[:, 0], ci[:, 1] - vals]), 0.0, None)
        ax.bar(
            np.arange(len(names)) + k * width,
            vals,
            width,
            label=label + (" (95 % CI)" if err is not None else ""),
            yerr=err,
            capsize=2,
            error_kw={"elinewidth": 0.8},
        )
    ax.set_xticks(np.arange(len(names)) + width)
    ax.set_xticklabels(names, rotation=20, fontsize=7, ha="right")
    ax.set_ylim(0, 1)
    ax.grid(axis="y", alpha=0.3)
    # above the axes, so that no bar hides behind it
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3, fontsize=8, frameon=False)
    fig.suptitle(
        f"{summary['config']['episodes']} {summary['config']['difficulty']} episodes, "
        f"noise {summary['config']['noise']}, detector {summary['config']['detector']}",
        fontsize=10,
    )
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, path)
