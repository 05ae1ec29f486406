"""The shipped co-occurrence statistics and the script that builds them."""

from __future__ import annotations

import importlib.util
import json
from importlib import resources
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from strive.vlm import CooccurrenceStats, normalize_label

TARGETS = ["bed", "chair", "plant", "sofa", "toilet", "tv_monitor"]


@pytest.fixture(scope="module")
def stats() -> CooccurrenceStats:
    return CooccurrenceStats.load()


def test_shipped_file_is_small_and_covers_targets(stats: CooccurrenceStats) -> None:
    ref = resources.files("strive.vlm").joinpath("data", "cooccurrence.json")
    assert len(ref.read_bytes()) < 200_000
    assert set(stats.room_types) == {"Bathroom", "Bedroom", "Kitchen", "LivingRoom"}
    for t in TARGETS:
        assert stats.knows(t)


@pytest.mark.parametrize(
    ("target", "labels"),
    [
        ("toilet", ["toilet paper", "soap bottle"]),
        ("bed", ["dresser", "alarm clock"]),
        ("sofa", ["tv stand", "coffee table"]),
    ],
)
def test_context_raises_the_right_target(
    stats: CooccurrenceStats, target: str, labels: list[str]
) -> None:
    assert stats.target_probability(target, labels) > 0.5 > stats.target_probability(target, [])


@given(st.lists(st.text(max_size=12), max_size=8))
def test_probability_bounded_and_unknown_labels_ignored(labels: list[str]) -> None:
    s = CooccurrenceStats.load()
    p = s.target_probability("bed", labels)
    assert 0.0 <= p <= 1.0
    known = [lab for lab in labels if s.knows(lab)]
    assert p == pytest.approx(s.target_probability("bed", known))


def test_posterior_sums_to_one(stats: CooccurrenceStats) -> None:
    post = stats.room_type_posterior(["fridge", "stove burner", "never seen"])
    assert sum(post.values()) == pytest.approx(1.0)
    assert max(post, key=post.__getitem__) == "Kitchen"


def test_unknown_target_gets_half(stats: CooccurrenceStats) -> None:
    assert stats.target_probability("spaceship", ["fridge"]) == 0.5


def test_normalize() -> None:
    assert normalize_label("TV_Monitor") == normalize_label("tv monitor") == "tv monitor"


def _build_module(repo_root: Path) -> object:
    script = repo_root / "scripts" / "build_cooccurrence.py"
    spec = importlib.util.spec_from_file_location("build_cooccurrence", script)
    assert spec is not None
    assert spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_build_script_reproduces_the_shipped_file(procthor_dir: Path, repo_root: Path) -> None:
    mod = _build_module(repo_root)
    built = mod.build(procthor_dir, min_rooms=3)  # type: ignore[attr-defined]
    shipped = json.loads(
        resources.files("strive.vlm").joinpath("data", "cooccurrence.json").read_text("utf-8")
    )
    assert built == shipped


def test_statistics_come_only_from_the_statistics_split(procthor_dir: Path) -> None:
    from strive.sim.procthor import count_procthor_houses
    from strive.vlm.stats import house_split, stats_sha256

    shipped = CooccurrenceStats.load()
    files = sorted((procthor_dir / "houses").glob("*.jsonl.gz"))
    assert sorted(shipped.split_files) == sorted(f.name for f in files)
    n_stats = sum(
        house_split(f.name, i) == "statistics"
        for f in files
        for i in range(count_procthor_houses(f))
    )
    data = json.loads(
        resources.files("strive.vlm").joinpath("data", "cooccurrence.json").read_text()
    )
    assert data["houses"] == n_stats
    assert 0.2 < n_stats / sum(count_procthor_houses(f) for f in files) < 0.4
    assert len(stats_sha256()) == 64


def test_lookups_fold_synonyms(stats: CooccurrenceStats) -> None:
    assert stats.knows("Couches")
    assert stats.target_probability("Couch", ["TV stand"]) == stats.target_probability(
        "sofa", ["tv stand"]
    )


_SOME_LABELS = ["fridge", "toilet", "faucet", "bed", "sofa", "dresser", "sink", "picture", "plant"]


@given(
    st.lists(st.sampled_from(_SOME_LABELS), max_size=6),
    st.sampled_from(TARGETS),
)
def test_unit_weights_give_the_unweighted_posterior(labels: list[str], target: str) -> None:
    s = CooccurrenceStats.load()
    ones = [1.0] * len(labels)
    assert s.room_type_posterior(labels, ones) == s.room_type_posterior(labels)
    assert s.target_probability(target, labels, ones) == s.target_probability(target, labels)


def test_a_weak_label_moves_the_posterior_less(stats: CooccurrenceStats) -> None:
    prior = stats.room_type_posterior([])["Bathroom"]
    shares = [stats.room_type_posterior(["faucet"], [w])["Bathroom"] for w in (0.0, 0.3, 1.0)]
    assert shares[0] == pytest.approx(prior)
    assert prior < shares[1] < shares[2]
    # a label seen twice counts with its larger weight, once
    assert stats.room_type_posterior(["faucet", "faucet"], [0.3, 0.6]) == pytest.approx(
        stats.room_type_posterior(["faucet"], [0.6])
    )
    with pytest.raises(ValueError, match="weights: expected one per label"):
        stats.room_type_posterior(["faucet", "sink"], [0.5])


def test_a_development_file_counts_the_evaluation_split_and_says_so(
    procthor_dir: Path, repo_root: Path, tmp_path: Path
) -> None:
    from strive.sim.procthor import count_procthor_houses
    from strive.vlm.stats import house_split, statistics_info

    mod = _build_module(repo_root)
    built = mod.build(procthor_dir, min_rooms=3, counted="evaluation")  # type: ignore[attr-defined]
    files = sorted((procthor_dir / "houses").glob("*.jsonl.gz"))
    pairs = [(f.name, i) for f in files for i in range(count_procthor_houses(f))]
    assert built["houses"] == sum(house_split(n, i) == "evaluation" for n, i in pairs)
    assert built["split"]["counted"] == "evaluation"
    path = tmp_path / "dev.json"
    path.write_text(json.dumps(built))
    info = statistics_info(path)
    assert info.counted_split == "evaluation"
    assert CooccurrenceStats.load(path).counted_split == "evaluation"
    # the houses it counted are the ones an evaluation with it must not draw
    assert all(info.excludes(n, i) == (house_split(n, i) == "evaluation") for n, i in pairs)
    shipped = statistics_info()
    assert shipped.counted_split == "statistics"
    assert all(shipped.excludes(n, i) == (house_split(n, i) == "statistics") for n, i in pairs)


def test_the_shipped_file_lists_the_keys_of_the_houses_it_counted(procthor_dir: Path) -> None:
    import csv
    import gzip

    from strive.core.split import house_key
    from strive.vlm.stats import house_split

    shipped = CooccurrenceStats.load()
    keys: set[str] = set()
    for f in sorted((procthor_dir / "houses").glob("*.jsonl.gz")):
        with gzip.open(f, "rt", encoding="utf-8") as fh:
            lines = [line for line in fh if line.strip()]
        keys |= {
            house_key(x) for i, x in enumerate(lines) if house_split(f.name, i) == "statistics"
        }
    assert shipped.counted_houses == keys
    # the key is the line's sha256 prefix that the data's SOURCES.tsv lists
    with (procthor_dir / "SOURCES.tsv").open(encoding="utf-8") as fh:
        listed = {row["sha256_16"] for row in csv.DictReader(fh, delimiter="\t")}
    assert keys <= listed


@pytest.mark.parametrize("houses", [["xyz"], "ab", [12], ["0123456789ABCDEF"]])
def test_bad_house_keys_are_a_format_error(tmp_path: Path, houses: object) -> None:
    from strive.core import FileFormatError

    data = json.loads(
        resources.files("strive.vlm").joinpath("data", "cooccurrence.json").read_text()
    )
    data["split"]["houses"] = houses
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(FileFormatError, match=r"bad\.json: split\.houses"):
        CooccurrenceStats.load(path)


def test_a_bad_counted_split_is_a_format_error(tmp_path: Path) -> None:
    from strive.core import FileFormatError

    data = json.loads(
        resources.files("strive.vlm").joinpath("data", "cooccurrence.json").read_text()
    )
    data["split"]["counted"] = "test"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(FileFormatError, match=r"bad\.json: split\.counted"):
        CooccurrenceStats.load(path)
