"""scripts/make_results.py writes the results page from an eval folder and a bench run."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "make_results", ROOT / "scripts" / "make_results.py"
    )
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
