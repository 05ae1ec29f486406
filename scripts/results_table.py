"""Print the markdown table of a ``strive eval`` summary (for docs/results.md).

Usage: ``python scripts/results_table.py OUT_DIR``
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main() -> None:
    out = Path(sys.argv[1])
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["policies"]
    print(
        "| policy | episodes | SR | SPL | SoftSPL | DTG (m) | VLM calls / ep | prompt tokens / ep | s / ep |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, m in rows.items():
        print(
            f"| `{name}` | {m['episodes']} | {100 * m['success_rate']:.1f} % | {100 * m['spl']:.1f} % | "
            f"{100 * m['soft_spl']:.1f} % | {m['dtg_m']:.2f} | {m['vlm_calls_per_episode']:.1f} | "
            f"{m['prompt_tokens_per_episode']:.0f} | {m['seconds_per_episode']:.1f} |"
        )
    if "strive" in rows and "frontier" in rows and rows["frontier"]["spl"] > 0:
        print(
            f"\nSTRIVE SPL / frontier SPL = {rows['strive']['spl'] / rows['frontier']['spl']:.2f}"
        )
    if (
        "strive" in rows
        and "viewpoint" in rows
        and rows["viewpoint"]["prompt_tokens_per_episode"] > 0
    ):
        r = (
            rows["strive"]["prompt_tokens_per_episode"]
            / rows["viewpoint"]["prompt_tokens_per_episode"]
        )
        print(f"STRIVE prompt tokens / viewpoint prompt tokens = {r:.2f}")
    recs = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines() if x.strip()]
    by_cat: dict[str, dict[str, list[bool]]] = {}
    for r in recs:
        if "skipped" in r:
            continue
        by_cat.setdefault(r["object_category"], {}).setdefault(r["policy"], []).append(
            bool(r["success"])
        )
    names = list(rows)
    print("\n| category | " + " | ".join(f"`{n}` SR" for n in names) + " |")
    print("|---|" + "---|" * len(names))
    for cat in sorted(by_cat):
        cells = []
        for n in names:
            v = by_cat[cat].get(n, [])
            cells.append(f"{sum(v)}/{len(v)}" if v else "–")
        print(f"| {cat} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
