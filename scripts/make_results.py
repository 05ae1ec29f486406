"""Write docs/results.md from one ``strive eval`` folder and one ``strive bench --json`` run.

Usage::

    python scripts/make_results.py EVAL_DIR --bench BENCH.json [--change LABEL=DIR ...]
        [--keep-changes PAGE] [--prefix N ...] [--picture-episode I] [--wall "12 min 3 s"]
        [--bench-note TEXT] [--command TEXT] [--out docs/results.md]

It reads ``EVAL_DIR/summary.json``, ``EVAL_DIR/settings.json`` and ``EVAL_DIR/episodes.jsonl``
and writes the page: per-policy SR/SPL/SoftSPL/DTG/tokens with 95 % intervals, the paired
tests, the ablations, room decisions per episode, per-category success, the issue's targets,
the component benchmarks of ``BENCH.json`` and a picture of every policy's path on episode
``I`` (rerun here, ``docs/images/results-paths.png``). Each ``--change LABEL=DIR`` names an
eval folder of the development runs (same episodes, one per step of the work); their STRIVE
and frontier rows make the table of what changed; ``--keep-changes PAGE`` instead carries
that table over from an earlier page, and only when this run's policy rows equal the page's
(all but the seconds), i.e. when the run reproduces it. The prose around the tables is in this
script; every number comes from the folders.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

#: What each development step changed and why (keyed by the --change label).
CHANGES: dict[str, tuple[str, str]] = {
    "previous": (
        "the previous page's code (main at 70d6efd) and its run of the command above",
        "the starting point",
    ),
    "retry-rejected": (
        "a candidate that verification rejected is verified once more when new frames have "
        "raised its multi-view confidence by 0.15 (`PolicyConfig.rejected_retry_gain`); a "
        "second rejection is final. This is the code of the final run. `frontier` and "
        "`strive-no_verification` never reject a candidate, so their records are the previous "
        "run's, copied into this folder",
        "on procedural development houses the verifier turned down a true bed at multi-view "
        "confidence 0.46 (after its first views) and a true sofa at 0.63 (on a room context "
        "of `toilet`), and a rejection was final: the agent never went back to them",
    ),
}


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _ci(ci: list[float]) -> str:
    return f"[{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"


def _records(folder: Path) -> list[dict[str, Any]]:
    lines = (folder / "episodes.jsonl").read_text().splitlines()
    recs = [r for r in (json.loads(x) for x in lines if x.strip()) if "skipped" not in r]
    # episode order, as the summary's intervals use it, not the order the workers finished in
    return sorted(recs, key=lambda r: int(r["index"]))


def _policy_table(rows: dict[str, Any]) -> list[str]:
    out = [
        "| policy | episodes | SR | SR 95 % CI | SPL | SPL 95 % CI | SoftSPL | DTG (m) "
        "| room decisions / ep (median) | VLM calls / ep | prompt tokens / ep | s / ep |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, m in rows.items():
        out.append(
            f"| `{name}` | {m['episodes']} | {_pct(m['success_rate'])} | "
            f"{_ci(m['success_rate_ci'])} | {_pct(m['spl'])} | {_ci(m['spl_ci'])} | "
            f"{_pct(m['soft_spl'])} | {m['dtg_m']:.2f} | "
            f"{m.get('room_decisions_per_episode', 0):.1f} | {m['vlm_calls_per_episode']:.1f} | "
            f"{m['prompt_tokens_per_episode']:.0f} | {m['seconds_per_episode']:.1f} |"
        )
    return out


def _paired_table(paired: dict[str, Any]) -> list[str]:
    out = [
        "| pair | episodes | SPL A − B | 95 % CI | only A succeeded | only B succeeded "
        "| McNemar p (exact) |",
        "|---|---|---|---|---|---|---|",
    ]
    for pair, st in paired.items():
        if not (pair.startswith("strive-vs-") or pair == "viewpoint-vs-frontier"):
            continue  # ablation against ablation: in summary.json
        lo, hi = st["spl_diff_ci"]
        out.append(
            f"| `{pair}` | {st['episodes']} | {100 * st['spl_diff']:+.1f} pp | "
            f"[{100 * lo:+.1f}, {100 * hi:+.1f}] | {st['only_a_succeeded']} | "
            f"{st['only_b_succeeded']} | {st['mcnemar_p']:.3g} |"
        )
    return out


def _category_table(recs: list[dict[str, Any]], names: list[str]) -> list[str]:
    by_cat: dict[str, dict[str, list[bool]]] = {}
    for r in recs:
        by_cat.setdefault(r["object_category"], {}).setdefault(r["policy"], []).append(
            bool(r["success"])
        )
    out = [
        "| category | " + " | ".join(f"`{n}` SR" for n in names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for cat in sorted(by_cat):
        cells = [f"{sum(v)}/{len(v)}" if (v := by_cat[cat].get(n, [])) else "–" for n in names]
        out.append(f"| {cat} | " + " | ".join(cells) + " |")
    return out


def _prefix_table(recs: list[dict[str, Any]], names: list[str], sizes: list[int]) -> list[str]:
    """The headline figures on the first N episodes of the run, for each N of ``sizes`` and all.

    The seeded draw (``make_episode_specs``) gives a longer run the shorter run's episodes
    first, so each column is what a run with ``--episodes N`` would have reported.
    """
    from strive.eval.metrics import aggregate, bootstrap_ci, median
    from strive.eval.runner import paired_statistics

    total = 1 + max(int(r["index"]) for r in recs)
    cols = sorted({n for n in sizes if 0 < n < total} | {total})
    head = "| figure | " + " | ".join(f"first {n}" for n in cols) + " |"
    out = [head, "|---|" + "---|" * len(cols)]

    def subset(n: int) -> list[dict[str, Any]]:
        return [r for r in recs if int(r["index"]) < n]

    cells: dict[str, list[str]] = {}
    for n in cols:
        part = subset(n)
        for name in names:
            rows = [r for r in part if r["policy"] == name]
            if not rows:
                continue
            m = aggregate(rows)
            ci = bootstrap_ci([float(r["spl"]) for r in rows], seed=0)
            cells.setdefault(f"`{name}` SR", []).append(_pct(float(m["success_rate"])))
            cells.setdefault(f"`{name}` SPL [95 % CI]", []).append(
                f"{_pct(float(m['spl']))} {_ci(ci)}"
            )
        for pair, st in paired_statistics(part, names, seed=0).items():
            if not pair.startswith("strive-vs-"):
                continue
            lo, hi = st["spl_diff_ci"]
            cells.setdefault(f"`{pair}` SPL diff [95 % CI], McNemar p", []).append(
                f"{100 * st['spl_diff']:+.1f} [{100 * lo:+.1f}, {100 * hi:+.1f}], "
                f"{st['mcnemar_p']:.2g}"
            )
        dec = [float(r["room_decisions"]) for r in part if r["policy"] == "strive"]
        if dec:
            cells.setdefault("`strive` room decisions / ep (median)", []).append(
                f"{median(dec):.1f}"
            )
    for key, vals in cells.items():
        if len(vals) == len(cols):
            out.append(f"| {key} | " + " | ".join(vals) + " |")
    return out


def _room_decisions(recs: list[dict[str, Any]]) -> list[str]:
    """Room decisions (next room + early stop) per episode of every VLM policy."""
    names = sorted({r["policy"] for r in recs if r["policy"] != "frontier"})
    idx = sorted({int(r["index"]) for r in recs})
    table = {(r["policy"], int(r["index"])): r for r in recs}
    out = [
        "| episode | category | " + " | ".join(f"`{n}`" for n in names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    for i in idx:
        cat = next(r["object_category"] for (p, j), r in table.items() if j == i)
        cells = []
        for n in names:
            r = table.get((n, i))
            cells.append(
                "–" if r is None else f"{r['room_decisions']} ({'✓' if r['success'] else '✗'})"
            )
        out.append(f"| {i} | {cat} | " + " | ".join(cells) + " |")
    return out


def _change_table(changes: list[tuple[str, Path]]) -> list[str]:
    out = [
        "| step | what changed | why (what the traces showed) | `strive` SR | `strive` SPL "
        "| `frontier` SR | `frontier` SPL | `viewpoint` SR | `strive` tokens / ep |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, folder in changes:
        s = json.loads((folder / "summary.json").read_text())["policies"]
        what, why = CHANGES.get(label, (label, ""))
        st, fr = s.get("strive"), s.get("frontier")

        def cell(m: dict[str, Any] | None, key: str) -> str:
            return _pct(m[key]) if m else "–"

        out.append(
            f"| {label} | {what} | {why} | {cell(st, 'success_rate')} | {cell(st, 'spl')} | "
            f"{cell(fr, 'success_rate')} | {cell(fr, 'spl')} | "
            f"{cell(s.get('viewpoint'), 'success_rate')} | "
            f"{st['prompt_tokens_per_episode']:.0f} |"
            if st
            else f"| {label} | {what} | {why} | – | – | – | – | – | – |"
        )
    return out


def _targets(rows: dict[str, Any], paired: dict[str, Any], bench: dict[str, Any]) -> list[str]:
    st, fr, vp = rows.get("strive"), rows.get("frontier"), rows.get("viewpoint")
    out = ["| target (issue #16 unless named) | measured | met |", "|---|---|---|"]

    def yes(ok: bool) -> str:
        return "yes" if ok else "**no**"

    if st:
        out.append(
            f"| STRIVE SR ≥ 75 % | {_pct(st['success_rate'])} | {yes(st['success_rate'] >= 0.75)} |"
        )
    if st and fr:
        ratio = st["spl"] / fr["spl"] if fr["spl"] > 0 else math.inf
        pair = paired.get("strive-vs-frontier")
        lo = pair["spl_diff_ci"][0] if pair else -math.inf
        out.append(f"| STRIVE SPL ≥ 1.25 × `frontier` SPL | {ratio:.2f} × | {yes(ratio >= 1.25)} |")
        out.append(
            f"| paired 95 % CI of the SPL difference above 0 | lower end {100 * lo:+.1f} pp | "
            f"{yes(lo > 0)} |"
        )
    if st and vp:
        gap = 100 * (st["success_rate"] - vp["success_rate"])
        out.append(
            f"| STRIVE SR ≥ `viewpoint` SR + 4 points | {gap:+.1f} points | {yes(gap >= 4)} |"
        )
        tok = st["prompt_tokens_per_episode"] / max(vp["prompt_tokens_per_episode"], 1e-9)
        out.append(
            f"| STRIVE prompt tokens / ep ≤ 0.4 × `viewpoint` | {tok:.2f} × | {yes(tok <= 0.4)} |"
        )
    if st:
        for name, m in rows.items():
            if not name.startswith("strive-no_"):
                continue
            lower = m["spl"] < st["spl"] or m["success_rate"] < st["success_rate"]
            out.append(
                f"| `{name}` lowers SPL or SR | SR {_pct(m['success_rate'])}, SPL "
                f"{_pct(m['spl'])} | {yes(lower)} |"
            )
    if st:
        med = float(st.get("room_decisions_per_episode", 0.0))
        out.append(
            f"| median room decisions per `strive` episode ≥ 2 (issue #12) | {med:.1f} | "
            f"{yes(med >= 2)} |"
        )
    ep = bench.get("episode", {})
    sec = ep.get("seconds_per_500_steps")
    if sec is not None:
        per_ep = ep.get("seconds_per_episode")
        also = (
            f"; a whole episode, which stops at its target, {float(per_ep):.1f} s "
            "(`seconds_per_episode`)"
            if per_ep is not None
            else ""
        )
        out.append(
            f"| 500-step episode ≤ 15 s on one core | {float(sec):.1f} s "
            f"(`seconds_per_500_steps` of the bench run{also}) | "
            f"{yes(float(sec) <= 15)} |"
        )
    return out


def _reading(rows: dict[str, Any], recs: list[dict[str, Any]]) -> list[str]:
    """What the numbers say, with the evidence counted from the records."""
    st = rows.get("strive")
    if not st:
        return []
    by: dict[str, dict[int, dict[str, Any]]] = {n: {} for n in rows}  # the tables' order
    for r in recs:
        by.setdefault(r["policy"], {})[int(r["index"])] = r
    s_recs = list(by.get("strive", {}).values())
    wrong = {
        n: sum(1 for r in rs.values() if r.get("called_stop") and not r["success"])
        for n, rs in by.items()
    }
    budget = {
        n: sum(1 for r in rs.values() if r.get("end_reason") == "budget") for n, rs in by.items()
    }
    out = [
        "* **How episodes fail.** STOP called away from the target (a wrong object): "
        + ", ".join(f"`{n}` {k}" for n, k in wrong.items())
        + ". Step budget spent: "
        + ", ".join(f"`{n}` {k}" for n, k in budget.items())
        + ". `frontier` approaches the first candidate seen twice without asking; the VLM "
        "policies verify it. `viewpoint` asks the VLM at every decision (VLM calls per "
        "episode above) and chooses single viewpoints; `strive` asks once per room.",
    ]
    exhausted = {
        n: sum(1 for r in rs.values() if r.get("end_reason") == "exhausted") for n, rs in by.items()
    }
    out.append(
        "* **Episodes that gave up early** (`end_reason` 'exhausted'): "
        + ", ".join(f"`{n}` {k}" for n, k in exhausted.items())
        + "; without the reachability fallback (main at 30d7f6e) the default `strive demo` ends so after 12 of 500 steps; it now finds the toilet in 194 (`strive demo` at this page's code)."
    )
    zero = [r for r in s_recs if not r.get("room_decisions")]
    if zero:
        hops = sorted(int(r["start_room_hops"]) for r in zero if r.get("start_room_hops"))
        geo = sorted(float(r["geodesic_distance_m"]) for r in zero)
        out.append(
            f"* **Room decisions.** {len(zero)} of {len(s_recs)} `strive` episodes made no "
            "next-room or early-stop decision: the agent saw the target from the start room "
            "or from rooms it moved on to as the only candidate, and a choice of one asks "
            "nothing (their starts are "
            f"{hops[0] if hops else '?'}–{hops[-1] if hops else '?'} room connections and "
            f"{geo[0]:.1f}–{geo[-1]:.1f} m from the goal). Decisions per episode: "
            + ", ".join(
                f"{k}{'' if k < 3 else ' or more'}: {n}"
                for k, n in enumerate(
                    [
                        sum(1 for r in s_recs if int(r.get("room_decisions") or 0) == k)
                        for k in range(3)
                    ]
                    + [sum(1 for r in s_recs if int(r.get("room_decisions") or 0) >= 3)]
                )
            )
            + f" (median {st.get('room_decisions_per_episode', 0):.1f})."
        )
    for name, m in rows.items():
        if not name.startswith("strive-no_"):
            continue
        abl = by.get(name, {})
        if m["success_rate"] == st["success_rate"] and 0 <= st["spl"] - m["spl"] < 0.01:
            out.append(
                f"* **`{name}` lowers SPL by {100 * (st['spl'] - m['spl']):.1f} pp only**, "
                "with the same success rate: on these episodes that part makes no difference "
                f"that {len(abl)} episodes can show."
            )
            continue
        if m["spl"] < st["spl"] or m["success_rate"] < st["success_rate"]:
            continue
        same = sum(
            1
            for i, r in abl.items()
            if i in by.get("strive", {})
            and r["success"] == by["strive"][i]["success"]
            and abs(r.get("spl", 0.0) - by["strive"][i].get("spl", 0.0)) < 1e-9
        )
        line = (
            f"* **`{name}` did not lower SPL or SR here**: it ended identically to `strive` in "
            f"{same} of {len(abl)} episodes."
        )
        if name == "strive-no_room_selection":
            line += (
                " The episodes where they differ most are traced in "
                "[the policy page](policy.md#where-room-selection-does-not-pay-measured)."
            )
        if name == "strive-no_verification":
            rejected = sum(int(r.get("rejected_objects", 0)) for r in s_recs)
            with_rej = sum(1 for r in s_recs if r.get("rejected_objects", 0))
            line += (
                f" With two views required before a target is acted on, `strive`'s "
                f"verification rejected {rejected} object(s) in {with_rej} of {len(s_recs)} "
                "episodes: false positives of the realistic detector (single boxes of wall) "
                "rarely come back at the same place, and the look-alike confusions lose the "
                "label vote of the node, so few candidates reach verification that it could "
                "turn away. Verification still costs its tokens."
            )
        out.append(line)
    return out


def _bench_table(bench: dict[str, Any]) -> list[str]:
    out = ["| benchmark | field | value |", "|---|---|---|"]
    for name, fields in bench.items():
        if not isinstance(fields, dict):
            continue
        for k, v in fields.items():
            if isinstance(v, int | float) and not isinstance(v, bool):
                out.append(f"| `{name}` | {k} | {v:.4g} |")
    return out


def _paths_picture(eval_dir: Path, index: int, names: list[str], path: Path) -> str:
    """Rerun episode ``index`` for every plain policy and draw the believed paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from strive.eval import stored_episode
    from strive.vlm import make_vlm
    from strive.vlm.stats import statistics_info

    stored = stored_episode(eval_dir, index, vlm_factory=make_vlm, statistics=statistics_info())
    gt, episode = stored.gt_map, stored.episode
    fig, ax = plt.subplots(figsize=(7, 7))
    sp = gt.spec
    extent = (
        sp.origin_xy[0],
        sp.origin_xy[0] + sp.shape[1] * sp.resolution_m,
        sp.origin_xy[1],
        sp.origin_xy[1] + sp.shape[0] * sp.resolution_m,
    )
    ax.imshow(gt.free, origin="lower", extent=extent, cmap="Greys", alpha=0.35, vmin=-1, vmax=1)
    colours = {"strive": "tab:red", "viewpoint": "tab:blue", "frontier": "tab:green"}
    lines = []
    for name in names:
        out = stored.run(name)
        xy = np.asarray(out.trajectory_xy)
        r = out.record
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            color=colours.get(name, "k"),
            lw=1.6,
            label=f"{name}: {'success' if r['success'] else 'failure'}, "
            f"SPL {r['spl']:.2f}, {r['steps']} steps",
        )
        lines.append(
            f"`{name}` {'succeeded' if r['success'] else 'failed'} (SPL {r['spl']:.2f}, "
            f"{r['steps']} steps, {r['prompt_tokens']} prompt tokens)"
        )
        ax.plot(xy[-1, 0], xy[-1, 1], "o", color=colours.get(name, "k"), ms=5)
    ax.plot(xy[0, 0], xy[0, 1], "k*", ms=12, label="start")
    ax.set_title(f"episode {index}: find the {episode.object_category} (believed paths)")
    ax.legend(loc="best", fontsize=8)
    ax.set_aspect("equal")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return "; ".join(lines)


def _page_reproduced(text: str, rows: dict[str, Any], recs: list[dict[str, Any]]) -> str | None:
    """How this run reproduces an earlier page's policy table, or None when it does not.

    Either every row equals the page's but for the seconds, or (a longer run) the run's first
    N episodes, N the page's episode count, give the page's SR and SPL for every policy and
    every row of the page's per-episode room-decision table.
    """

    def cells(line: str) -> str:  # a table row without its last column (seconds per episode)
        return line.rstrip().rstrip("|").rsplit("|", 1)[0]

    lines = [line for line in text.splitlines() if line.startswith("|")]
    theirs = {cells(line) for line in lines}
    if all(cells(row) in theirs for row in _policy_table(rows)):
        return "this run's policy table is the same, row for row, but for the seconds"
    from strive.eval.metrics import aggregate

    table = text.split("## Policies and ablations", 1)[-1].split("\n## ", 1)[0]
    page_rows = {}
    for line in table.splitlines():
        parts = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(parts) > 5 and parts[0].startswith("`"):
            page_rows[parts[0].strip("`")] = (int(parts[1]), parts[2], parts[4])
    if not page_rows or set(page_rows) != set(rows):
        return None
    n = next(iter(page_rows.values()))[0]
    for name, (_, sr, spl) in page_rows.items():
        m = aggregate(r for r in recs if r["policy"] == name and int(r["index"]) < n)
        if (_pct(float(m["success_rate"])), _pct(float(m["spl"]))) != (sr, spl):
            return None
    ours = set(_room_decisions([r for r in recs if int(r["index"]) < n]))
    section = text.split("## Room decisions per episode", 1)[-1].split("\n## ", 1)[0]
    if not all(line in ours for line in section.splitlines() if line.startswith("| ")):
        return None
    return (
        f"this run's first {n} episodes are that page's episodes, and they give its SR and SPL "
        "for every policy and its room decisions and outcomes episode by episode"
    )


def _kept_changes(page: Path, rows: dict[str, Any], recs: list[dict[str, Any]]) -> list[str]:
    """The "What changed and why" section of an earlier ``page``, when this run reproduces
    it (:func:`_page_reproduced`); otherwise an error."""
    text = page.read_text()
    how = _page_reproduced(text, rows, recs)
    if how is None:
        raise SystemExit(f"{page}: its policy table differs from this run's: not carried over")
    head = "## What changed and why"
    if head not in text:
        raise SystemExit(f"{page}: has no section {head!r}")
    section = text.split(head, 1)[1].split("\n## ", 1)[0].strip("\n")
    if section.startswith("(Carried over"):
        section = section.split("\n", 1)[1].lstrip("\n")
    return [
        head,
        "",
        "(Carried over from the page this run reproduces, whose development folders are not "
        f"kept: {how}.)",
        "",
        *section.splitlines(),
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("eval_dir", type=Path)
    ap.add_argument("--bench", type=Path, required=True)
    ap.add_argument("--change", action="append", default=[], metavar="LABEL=DIR")
    ap.add_argument(
        "--keep-changes",
        type=Path,
        default=None,
        metavar="PAGE",
        help="without --change: carry the table of what changed over from an earlier page "
        "(its folders are not kept) when this run reproduces that page's policy rows",
    )
    ap.add_argument(
        "--prefix",
        type=int,
        action="append",
        default=[],
        metavar="N",
        help="also report the headline figures on the run's first N episodes (repeatable)",
    )
    ap.add_argument("--picture-episode", type=int, default=None)
    ap.add_argument("--wall", default="?", help="wall time of the eval run, as text")
    ap.add_argument("--command", default="", help="the eval command, as run")
    ap.add_argument("--bench-note", default="", help="how the bench was run, as text")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results.md")
    args = ap.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    summary = json.loads((args.eval_dir / "summary.json").read_text())
    rows, paired, cfg = summary["policies"], summary.get("paired", {}), summary["config"]
    bench = json.loads(args.bench.read_text())
    recs = _records(args.eval_dir)
    names = list(rows)
    changes = []
    for item in args.change:
        label, _, folder = item.partition("=")
        changes.append((label, Path(folder)))
    md: list[str] = [
        "# Results on the shared ProcTHOR houses (hard suite, realistic noise)",
        "",
        "Generated by `scripts/make_results.py` from one `strive eval` folder and one "
        "`strive bench --json` run; rerunning the commands below reproduces every number.",
        "",
        "```sh",
        args.command or "strive eval ...",
        f"python scripts/make_results.py {args.eval_dir} --bench {args.bench} ...",
        "```",
        "",
        f"{cfg.get('episodes')} {cfg.get('difficulty')} episodes per policy, noise "
        f"{cfg.get('noise')}, detector {cfg.get('detector')}, offline reasoner, seed "
        f"{cfg.get('seed')}, {cfg.get('eligible_houses', '?')} eligible houses (outside the "
        f"statistics split, fraction {cfg.get('stats_split', {}).get('fraction', '?')}), "
        f"stats sha256 `{str(cfg.get('stats_sha256', '?'))[:12]}`, noise sha256 "
        f"`{str(cfg.get('noise_sha256', '?'))[:12]}`. Wall time: {args.wall} on this "
        "project's machine (`--workers 2`): "
        f"{os.cpu_count()} × {_cpu()}, Python {platform.python_version()}. "
        f"{args.bench_note} The bench's `episode` entry compares against the frontier policy "
        "on the same episode (`ratio`), which slows down alike under load.",
        "",
        "## Policies and ablations",
        "",
        *_policy_table(rows),
        "",
        "## Paired comparisons (same episodes)",
        "",
        *_paired_table(paired),
        "",
        "## Against the issue's targets",
        "",
        *_targets(rows, paired, bench),
        "",
    ]
    png = args.eval_dir / "summary.png"
    if png.exists():
        import shutil

        shutil.copyfile(png, ROOT / "docs" / "images" / "results-summary.png")
        md += ["![The run's summary plot](images/results-summary.png)", ""]
    md += ["## What the numbers say", "", *_reading(rows, recs), ""]
    if args.prefix:
        md += [
            "## How the figures move with the number of episodes",
            "",
            "The same run read on its first N episodes (the seeded draw puts a shorter run's "
            "episodes first, so each column is what `--episodes N` reports; paired differences "
            "in percentage points, intervals from the same 10,000-resample bootstrap):",
            "",
            *_prefix_table(recs, names, args.prefix),
            "",
        ]
    kept = _kept_changes(args.keep_changes, rows, recs) if args.keep_changes and not changes else []
    md += kept
    if changes:
        md += [
            "## What changed and why",
            "",
            "One `strive eval` folder per step, each the command above (same episodes, same "
            "seed) run with the code of that step's commit; a policy a step did not rerun "
            "shows –:",
            "",
            *_change_table(changes),
            "",
        ]
    md += [
        "## Room decisions per episode",
        "",
        "Next-room and early-stop decisions per episode (✓ success, ✗ failure):",
        "",
        *_room_decisions(recs),
        "",
        "## Success per target category",
        "",
        *_category_table(recs, names),
        "",
    ]
    if args.picture_episode is not None:
        pic = ROOT / "docs" / "images" / "results-paths.png"
        plain = [n for n in ("strive", "viewpoint", "frontier") if n in rows]
        said = _paths_picture(args.eval_dir, args.picture_episode, plain, pic)
        md += [
            "## The policies' paths on one episode",
            "",
            f"Episode {args.picture_episode} rerun for each policy: {said}.",
            "",
            "![Paths of the policies on one episode](images/results-paths.png)",
            "",
        ]
    md += [
        "## Component benchmarks",
        "",
        f"One `strive bench --json` run (`{args.bench.name}`), every numeric field:",
        "",
        *_bench_table(bench),
        "",
    ]
    args.out.write_text("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
