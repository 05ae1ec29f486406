"""``strive demo`` and ``strive eval`` end to end, and their bad-input contract."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def _strive(*args: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "strive.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def _one_episode_eval(out: Path, *options: str) -> subprocess.CompletedProcess[str]:
    """``strive eval --episodes 1 OPTIONS... --out OUT`` (options as space-separated words)."""
    words = [w for o in options for w in o.split()]
    return _strive("eval", "--episodes", "1", *words, "--out", str(out))


def test_demo_on_a_procedural_house_writes_the_three_files(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    r = _strive("demo", "--seed", "1", "--max-steps", "200", "--out", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "episode.json").read_text())
    m = doc["metrics"]
    for key in ("success", "spl", "soft_spl", "dtg_m", "steps", "vlm_calls", "prompt_tokens"):
        assert key in m
    assert len(doc["log"]) == m["steps"]
    assert doc["config"]["vlm"] == "offline"
    prompts = [json.loads(x) for x in (out / "prompts.jsonl").read_text().splitlines()]
    assert len(prompts) == len(doc["decisions"])
    for p in prompts:
        assert p["requests"]
        assert p["responses"]
        assert p["purpose"] in {"next_room", "early_stop", "verify", "reverify", "viewpoint"}
    png = (out / "map.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".demo.")]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--target", "unicorn"), "--target must name one of the categories"),
        (("--house-index", "2"), "--house-index needs --houses"),
        (("--houses", "/nonexistent/houses.jsonl"), "no such file"),
        (("--max-steps", "0"), "--max-steps must be >= 1"),
        (("--detector", "psychic"), "invalid choice"),
    ],
)
def test_demo_bad_input_exits_2_with_one_line(
    tmp_path: Path, args: tuple[str, ...], needle: str
) -> None:
    out = tmp_path / "out"
    r = _strive("demo", *args, "--out", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert needle in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_eval_bad_houses_exit_2_and_write_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad.jsonl"
    bad.write_text("{not json\n")
    out = tmp_path / "eval"
    r = _strive("eval", "--houses", str(bad), "--episodes", "1", "--out", str(out))
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1
    assert str(bad) in r.stderr or "bad.jsonl" in r.stderr
    assert not (out / "episodes.jsonl").exists()


def test_eval_small_run_prints_a_table_and_writes_the_summary(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    r = _one_episode_eval(
        out,
        "--policy frontier --policy strive --detector perfect --max-steps 60",
        "--procedural-houses 2",
    )
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["policies"]) == ["frontier", "strive"]
    assert "frontier" in r.stdout
    assert (out / "summary.png").exists()


def test_eval_uses_and_records_the_statistics_file_given(tmp_path: Path) -> None:
    import hashlib
    from importlib import resources

    data = json.loads(
        resources.files("strive.vlm").joinpath("data", "cooccurrence.json").read_text()
    )
    data["source"] = "a copy for this test"
    stats = tmp_path / "stats.json"
    stats.write_text(json.dumps(data))
    out = tmp_path / "eval"
    r = _one_episode_eval(
        out,
        f"--policy strive --detector perfect --max-steps 30 --statistics {stats}",
        "--procedural-houses 1 --difficulty any",
    )
    assert r.returncode == 0, r.stderr
    settings = json.loads((out / "settings.json").read_text())
    assert settings["stats_sha256"] == hashlib.sha256(stats.read_bytes()).hexdigest()


def test_eval_bad_statistics_file_exits_2_with_one_line(tmp_path: Path) -> None:
    stats = tmp_path / "stats.json"
    stats.write_text('{"format": "something else"}')
    out = tmp_path / "eval"
    r = _one_episode_eval(out, f"--policy strive --statistics {stats}")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "stats.json" in lines[0]
    assert not (out / "episodes.jsonl").exists()


def test_eval_records_the_reasoner_options_given(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    r = _one_episode_eval(
        out,
        "--policy strive --detector perfect --max-steps 30 --reasoner-option room_cost_m=1.5 "
        "--reasoner-option evidence=confidence",
        "--procedural-houses 1 --difficulty any",
    )
    assert r.returncode == 0, r.stderr
    settings = json.loads((out / "settings.json").read_text())
    assert settings["reasoner_options"] == {"room_cost_m": 1.5, "evidence": "confidence"}


@pytest.mark.parametrize(
    ("option", "named"),
    [
        ("--reasoner-option rng=1", "'rng'"),
        ("--reasoner-option room_cost_m=-1", "room_cost_m"),
        ("--reasoner-option room_cost_m=1 --vlm gemini", "--reasoner-option"),
    ],
)
def test_eval_bad_reasoner_option_exits_2_with_one_line(
    tmp_path: Path, option: str, named: str
) -> None:
    out = tmp_path / "eval"
    r = _one_episode_eval(out, f"--policy strive {option}")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert named in lines[0]
    assert not out.exists()


@pytest.mark.parametrize("bad", ["3-2", "1-4", "12-30", "big", "4-x"])
def test_eval_bad_procedural_rooms_exit_2_with_one_line(tmp_path: Path, bad: str) -> None:
    out = tmp_path / "eval"
    r = _strive("eval", "--episodes", "1", "--procedural-rooms", bad, "--out", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "--procedural-rooms" in lines[0]
    assert repr(bad) in lines[0]
    assert not out.exists()


def test_room_range_reads_min_max_and_a_single_count() -> None:
    from strive.cli.eval import room_range

    assert room_range("12-25", "--procedural-rooms") == (12, 25)
    assert room_range("8", "--procedural-rooms") == (8, 8)


def test_eval_large_procedural_buildings_are_drawn_in_the_range(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    r = _one_episode_eval(
        out, "--policy frontier --max-steps 5", "--procedural-houses 1 --procedural-rooms 14-14"
    )
    assert r.returncode == 0, r.stderr
    settings = json.loads((out / "settings.json").read_text())
    assert settings["procedural_rooms"] == [14, 14]
    from strive.eval import HouseSource

    house = HouseSource(procedural_houses=1, procedural_rooms=(14, 14)).load(0)
    assert sum(1 for r in house.rooms if r.room_type != "Corridor") == 14
