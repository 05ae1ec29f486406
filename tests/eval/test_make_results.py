"""scripts/make_results.py writes the results page from an eval folder and a bench run."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from _script_loader import load_script


def _script() -> ModuleType:
    return load_script("make_results")


def _metrics(sr: float, spl: float, tokens: float) -> dict[str, object]:
    return {
        "episodes": 2,
        "success_rate": sr,
        "success_rate_ci": [0.0, 1.0],
        "spl": spl,
        "spl_ci": [0.0, 1.0],
        "soft_spl": spl,
        "dtg_m": 1.0,
        "room_decisions_per_episode": 1.0,
        "vlm_calls_per_episode": 2.0,
        "prompt_tokens_per_episode": tokens,
        "seconds_per_episode": 3.0,
    }


def test_the_page_has_the_tables_and_judges_the_targets(tmp_path: Path) -> None:
    run = tmp_path / "eval"
    run.mkdir()
    summary = {
        "policies": {
            "strive": _metrics(1.0, 0.5, 1000),
            "viewpoint": _metrics(0.5, 0.3, 5000),
            "frontier": _metrics(0.5, 0.2, 0),
            "strive-no_penalty": _metrics(1.0, 0.5, 900),
        },
        "paired": {
            "strive-vs-frontier": {
                "episodes": 2,
                "spl_diff": 0.3,
                "spl_diff_ci": [0.1, 0.5],
                "mcnemar_p": 1.0,
                "only_a_succeeded": 1,
                "only_b_succeeded": 0,
            }
        },
        "config": {"episodes": 2, "difficulty": "hard", "noise": "realistic", "seed": 0},
    }
    (run / "summary.json").write_text(json.dumps(summary))
    recs = [
        {
            "index": i,
            "policy": p,
            "object_category": "bed",
            "success": p == "strive" or i == 0,
            "room_decisions": 1,
        }
        for i in range(2)
        for p in summary["policies"]
    ]
    (run / "episodes.jsonl").write_text("\n".join(json.dumps(r) for r in recs) + "\n")
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"episode": {"seconds_per_500_steps": 9.5, "median_ms": 19.0}}))
    out = tmp_path / "results.md"
    assert _script().main([str(run), "--bench", str(bench), "--out", str(out)]) == 0
    page = out.read_text()
    assert "| `strive` | 2 | 100.0 % |" in page
    assert "| STRIVE SPL ≥ 1.25 × `frontier` SPL | 2.50 × | yes |" in page
    assert "| STRIVE prompt tokens / ep ≤ 0.4 × `viewpoint` | 0.20 × | yes |" in page
    # equal SR and SPL: the ablation did not lower either, and the page says so
    assert "| `strive-no_penalty` lowers SPL or SR | SR 100.0 %, SPL 50.0 % | **no** |" in page
    assert "| 500-step episode ≤ 15 s on one core | 9.5 s" in page
    assert "| 1 | bed | " in page  # room decisions per episode
    # the table of what changed is carried over only from a page this run reproduces
    earlier = tmp_path / "earlier.md"
    history = "## What changed and why\n\n| step | what |\n|---|---|\n| one | a rule |\n"
    earlier.write_text(
        page.replace("## Room decisions per episode", history + "\n## Room decisions per episode")
    )
    again = tmp_path / "again.md"
    args = [str(run), "--bench", str(bench), "--out", str(again), "--keep-changes", str(earlier)]
    assert _script().main(args) == 0
    kept = again.read_text()
    assert "| one | a rule |" in kept
    assert "Carried over from the page this run reproduces" in kept
    assert kept.index("## What changed and why") < kept.index("## Room decisions per episode")
    summary["policies"]["strive"]["spl"] = 0.4  # type: ignore[index]
    (run / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(SystemExit, match="policy table differs"):
        _script().main(args)


def _record(
    index: int, policy: str, *, success: bool, spl: float, decisions: int
) -> dict[str, Any]:
    return {
        "index": index,
        "policy": policy,
        "object_category": "bed",
        "success": success,
        "spl": spl,
        "room_decisions": decisions,
        "geodesic_distance_m": 9.0,
        "start_room_hops": 2,
    }


def _write_run(folder: Path, recs: list[dict[str, Any]], episodes: int) -> Path:
    """An eval folder of ``recs`` whose summary holds each policy's success rate."""
    folder.mkdir()
    policies = {}
    for name in dict.fromkeys(r["policy"] for r in recs):
        mine = [r for r in recs if r["policy"] == name]
        m = _metrics(sum(r["success"] for r in mine) / len(mine), 0.25, 10)
        m["episodes"] = episodes
        policies[name] = m
    summary = {
        "policies": policies,
        "paired": {},
        "config": {"episodes": episodes, "difficulty": "hard", "noise": "realistic", "seed": 0},
    }
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    return folder


def _bench(tmp_path: Path) -> Path:
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"episode": {"seconds_per_500_steps": 9.5}}))
    return bench


def test_prefix_columns_read_the_run_on_its_first_episodes(tmp_path: Path) -> None:
    # strive succeeds on episodes 0 and 1 only, frontier on 2 and 3 only
    recs = [
        _record(
            i,
            p,
            success=(i < 2) == (p == "strive"),
            spl=0.5 if (i < 2) == (p == "strive") else 0.0,
            decisions=i if p == "strive" else 0,
        )
        for i in range(4)
        for p in ("strive", "frontier")
    ]
    run = _write_run(tmp_path / "eval", recs, 4)
    out = tmp_path / "results.md"
    args = [str(run), "--bench", str(_bench(tmp_path)), "--out", str(out), "--prefix", "2"]
    assert _script().main(args) == 0
    page = out.read_text()
    assert "| figure | first 2 | first 4 |" in page
    assert "| `strive` SR | 100.0 % | 50.0 % |" in page
    assert "| `frontier` SR | 0.0 % | 50.0 % |" in page
    # on the first two episodes strive is ahead by 50 points; over all four it is even
    pair = "| `strive-vs-frontier` SPL diff [95 % CI], McNemar p |"
    assert f"{pair} +50.0 [+50.0, +50.0], 0.5 | +0.0" in page
    assert "| `strive` room decisions / ep (median) | 0.5 | 1.5 |" in page


def test_a_longer_run_carries_the_history_of_the_page_its_first_episodes_reproduce(
    tmp_path: Path,
) -> None:
    def recs(n: int, *, flip: bool = False) -> list[dict[str, Any]]:
        return [
            _record(
                i,
                p,
                success=(i % 2 == 0) != (flip and i == 1 and p == "strive"),
                spl=0.5 if i % 2 == 0 else 0.0,
                decisions=i,
            )
            for i in range(n)
            for p in ("strive", "frontier")
        ]

    bench = str(_bench(tmp_path))
    short = _write_run(tmp_path / "short", recs(2), 2)
    page = tmp_path / "page.md"
    assert _script().main([str(short), "--bench", bench, "--out", str(page)]) == 0
    history = "## What changed and why\n\n| step | what |\n|---|---|\n| one | a rule |\n"
    text = page.read_text()
    page.write_text(text.replace("## Room decisions", history + "\n## Room decisions", 1))
    long = _write_run(tmp_path / "long", recs(4), 4)
    out = tmp_path / "long.md"
    args = [str(long), "--bench", bench, "--out", str(out)]
    assert _script().main([*args, "--keep-changes", str(page)]) == 0
    assert "| one | a rule |" in out.read_text()
    assert "this run's first 2 episodes are that page's episodes" in out.read_text()
    # an episode of the first two that turned out otherwise: the history is not carried
    args[0] = str(_write_run(tmp_path / "other", recs(4, flip=True), 4))
    with pytest.raises(SystemExit, match="policy table differs"):
        _script().main([*args, "--keep-changes", str(page)])
