"""Harness integrity: settings.json and resume checks, fast VLM failure, paired statistics,
ablations, success distance, and worker processes that die with the run (issue #17)."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from strive.core.errors import ConfigurationError
from strive.eval import EvalConfig, HouseSource, load_records, run_evaluation
from strive.eval.metrics import bootstrap_ci, mcnemar_exact, median, success
from strive.eval.runner import ablation_config, eligible_houses, paired_statistics
from strive.policy import PolicyConfig

SOURCE = HouseSource(procedural_houses=3, procedural_rooms=(4, 5))


def _tiny(**kw: object) -> EvalConfig:
    base: dict[str, object] = {
        "episodes": 1,
        "policies": ("frontier",),
        "detector": "perfect",
        "seed": 1,
        "max_steps": 5,
    }
    base.update(kw)
    return EvalConfig(**base)  # type: ignore[arg-type]


def test_summary_intervals_do_not_depend_on_record_order(tmp_path: Path) -> None:
    # With --workers > 1 records are written in the order episodes finish; the intervals
    # must come out the same for any order.
    from strive.eval.runner import summarize

    cfg = _tiny(episodes=6)
    run_evaluation(SOURCE, cfg, tmp_path)
    records = load_records(tmp_path / "episodes.jsonl")
    assert len(records) == 6
    for k, r in enumerate(sorted(records, key=lambda r: int(r["index"]))):
        r["spl"] = [0.05, 0.93, 0.21, 0.0, 0.68, 0.37][k]
        r["success"] = r["spl"] > 0
    spls = [float(r["spl"]) for r in sorted(records, key=lambda r: int(r["index"]))]
    # the bootstrap resamples by position: the same values in another order give another
    # interval, which is what the summary has to avoid
    assert bootstrap_ci(spls, seed=cfg.seed) != bootstrap_ci(spls[::-1], seed=cfg.seed)
    n = SOURCE.count()
    forward = summarize(records, cfg, SOURCE, n_houses=n)["policies"]["frontier"]
    backward = summarize(records[::-1], cfg, SOURCE, n_houses=n)["policies"]["frontier"]
    assert forward["spl_ci"] == backward["spl_ci"]
    assert forward["success_rate_ci"] == backward["success_rate_ci"]


def test_rerun_with_other_settings_names_the_keys(tmp_path: Path) -> None:
    run_evaluation(SOURCE, _tiny(), tmp_path)
    stored = json.loads((tmp_path / "settings.json").read_text())
    assert stored["seed"] == 1
    assert stored["noise"] == "realistic"
    assert len(stored["noise_sha256"]) == 64
    with pytest.raises(ConfigurationError, match=r"seed \(stored 1, now 2\), max_steps"):
        run_evaluation(SOURCE, _tiny(seed=2, max_steps=6), tmp_path)
    # keys that do not change results may differ: more episodes, other policies, workers
    notes: list[str] = []
    run_evaluation(SOURCE, _tiny(episodes=2), tmp_path, log=notes.append)
    assert any("1 of 2 episodes already done" in n for n in notes)
    assert len(load_records(tmp_path / "episodes.jsonl")) == 2
    # --overwrite starts again with the new settings
    run_evaluation(SOURCE, _tiny(seed=2), tmp_path, overwrite=True)
    assert json.loads((tmp_path / "settings.json").read_text())["seed"] == 2
    assert len(load_records(tmp_path / "episodes.jsonl")) == 1


def test_results_without_settings_need_overwrite(tmp_path: Path) -> None:
    (tmp_path / "episodes.jsonl").write_text('{"policy": "frontier", "index": 0}\n')
    with pytest.raises(ConfigurationError, match=r"no settings\.json.*--overwrite"):
        run_evaluation(SOURCE, _tiny(), tmp_path)


def _refused_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])  # closed again: connections are refused


def test_unreachable_vlm_fails_within_seconds() -> None:
    from strive.vlm import OpenAICompatibleVLM
    from strive.vlm.clients import VLMUnreachableError, check_reachable

    port = _refused_port()
    t0 = time.perf_counter()
    with pytest.raises(VLMUnreachableError, match=f"127.0.0.1:{port}.*cannot be reached"):
        check_reachable(f"http://127.0.0.1:{port}/v1")
    # the client itself stops after 3 consecutive connection failures, retries or not
    vlm = OpenAICompatibleVLM(
        model="m", base_url=f"http://127.0.0.1:{port}/v1", api_key_env="STRIVE_NO_KEY"
    )
    vlm.backoff_base_s = 0.05
    from strive.protocols import VLMRequest

    with pytest.raises(VLMUnreachableError, match="3 consecutive connection failures"):
        vlm.complete(VLMRequest(system="s", user="u"))
    assert time.perf_counter() - t0 < 10


def test_unreachable_vlm_fails_the_cli_run_with_one_line(tmp_path: Path) -> None:
    port = _refused_port()
    t0 = time.perf_counter()
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "strive.cli",
            "eval",
            "--vlm",
            "openai",
            "--base-url",
            f"http://127.0.0.1:{port}/v1",
            "--episodes",
            "1",
            "--procedural-houses",
            "2",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "cannot be reached" in r.stderr
    assert time.perf_counter() - t0 < 30
    assert not (tmp_path / "o" / "episodes.jsonl").exists()


def test_statistics() -> None:
    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(3, 3) == 1.0
    assert mcnemar_exact(1, 9) == pytest.approx(2 * 11 / 1024)
    assert median([3, 1, 2]) == 2
    assert median([1, 2, 3, 4]) == 2.5
    vals = [0.0, 1.0] * 20
    a = bootstrap_ci(vals, seed=3)
    assert a == bootstrap_ci(vals, seed=3)
    assert a[0] < 0.5 < a[1]
    assert a[1] - a[0] == pytest.approx(2 * 1.96 * 0.5 / math.sqrt(40), rel=0.15)
    cont = list(np.random.default_rng(0).uniform(size=30))
    assert bootstrap_ci(cont, seed=3) != bootstrap_ci(cont, seed=4)  # seeded by --seed
    # success allows half a map cell
    assert success(called_stop=True, distance_to_goal_m=0.02, tolerance_m=0.025)
    assert not success(called_stop=True, distance_to_goal_m=0.03, tolerance_m=0.025)


def test_paired_section_order_and_values() -> None:
    recs = []
    for i in range(6):
        recs.append({"index": i, "policy": "strive", "spl": 0.5, "success": True})
        recs.append({"index": i, "policy": "frontier", "spl": 0.2 if i else 0.5, "success": i == 0})
        recs.append({"index": i, "policy": "strive-no_penalty", "spl": 0.4, "success": True})
    recs.append({"index": 9, "policy": "strive", "spl": 1.0, "success": True})  # unpaired
    out = paired_statistics(recs, ["frontier", "strive-no_penalty", "strive"], seed=0)
    assert list(out) == [
        "strive-vs-strive-no_penalty",
        "strive-vs-frontier",
        "strive-no_penalty-vs-frontier",
    ]
    sf = out["strive-vs-frontier"]
    assert sf["episodes"] == 6
    assert sf["spl_diff"] == pytest.approx(0.25)
    assert sf["mcnemar_p"] == pytest.approx(2 / 32)
    assert sf["spl_diff_ci"][0] <= 0.25 <= sf["spl_diff_ci"][1]
    assert out["strive-vs-strive-no_penalty"]["mcnemar_p"] == 1.0


def test_ablation_switches() -> None:
    base = PolicyConfig()
    assert ablation_config(base, "early_stop").early_stop is False
    assert ablation_config(base, "penalty").time_penalty is False
    v = ablation_config(base, "verification")
    assert (v.verify, v.reverify) == (False, False)
    assert ablation_config(base, "room_selection").room_selection is False
    with pytest.raises(ValueError, match="ablate must be one of"):
        ablation_config(base, "vlm")  # type: ignore[arg-type]


def test_summary_has_cis_room_decisions_paired_and_config(tmp_path: Path) -> None:
    from strive.vlm import make_vlm

    cfg = _tiny(
        episodes=2,
        policies=("strive", "frontier"),
        ablate=("early_stop",),
        max_steps=30,
        vlm_factory=make_vlm,
    )
    summary = run_evaluation(SOURCE, cfg, tmp_path)
    assert list(summary["policies"]) == ["strive", "frontier", "strive-no_early_stop"]
    for m in summary["policies"].values():
        lo, hi = m["spl_ci"]
        assert 0.0 <= lo <= m["spl"] <= hi <= 1.0
        assert len(m["success_rate_ci"]) == 2
        assert "room_decisions_per_episode" in m
    assert set(summary["paired"]) == {
        "strive-vs-strive-no_early_stop",
        "strive-vs-frontier",
        "strive-no_early_stop-vs-frontier",
    }
    c = summary["config"]
    for key in (
        "difficulty",
        "noise",
        "noise_sha256",
        "ablate",
        "stats_sha256",
        "stats_split",
        "success_distance_m",
    ):
        assert key in c
    recs = load_records(tmp_path / "episodes.jsonl")
    for r in recs:
        for key in ("geodesic_distance_m", "start_room_hops", "house_file", "house_index"):
            assert key in r
        assert r["start_room_hops"] >= 2 or r["geodesic_distance_m"] >= 8


def test_statistics_split_houses_are_not_evaluated(procthor_dir: Path) -> None:
    from strive.core.split import house_split
    from strive.vlm.stats import statistics_info

    f = procthor_dir / "houses" / "procthor-multiroom.jsonl.gz"
    src = HouseSource(paths=(str(f),))
    stats = statistics_info()
    assert eligible_houses(src, _tiny(difficulty="any")) == list(range(src.count()))
    got = eligible_houses(src, _tiny(difficulty="any", statistics=stats))
    assert got
    assert all(house_split(f.name, i) == "evaluation" for i in got)
    assert len(got) < src.count()
    hard = eligible_houses(src, _tiny(statistics=stats))
    rooms = src.room_counts()
    assert set(hard) <= set(got)
    assert all(rooms[i] >= 4 for i in hard)


def test_statistics_counted_on_the_evaluation_split_leave_only_the_other_part(
    procthor_dir: Path,
) -> None:
    from dataclasses import replace

    from strive.core.split import house_split
    from strive.eval.runner import settings_for
    from strive.vlm.stats import statistics_info

    f = procthor_dir / "houses" / "procthor-multiroom.jsonl.gz"
    src = HouseSource(paths=(str(f),))
    shipped = statistics_info()
    # the rule by file name and line (a statistics file that does not list its houses)
    dev = replace(shipped, counted_split="evaluation", counted_houses=frozenset())
    got = eligible_houses(src, _tiny(difficulty="any", statistics=dev))
    assert got == [i for i in range(src.count()) if house_split(f.name, i) == "statistics"]
    assert settings_for(_tiny(statistics=dev), src)["stats_split"]["counted"] == "evaluation"
    # runs with the shipped file keep the form of their settings
    assert "counted" not in settings_for(_tiny(statistics=shipped), src)["stats_split"]


def test_a_counted_house_is_known_in_any_file_and_other_houses_are_evaluated(
    procthor_dir: Path, tmp_path: Path
) -> None:
    import gzip
    from dataclasses import replace

    from strive.core.split import house_split
    from strive.eval.runner import settings_for
    from strive.vlm.stats import statistics_info

    f = procthor_dir / "houses" / "procthor-multiroom.jsonl.gz"
    with gzip.open(f, "rt", encoding="utf-8") as fh:
        lines = [line.rstrip("\n") for line in fh if line.strip()]
    counted = [i for i in range(len(lines)) if house_split(f.name, i) == "statistics"]
    others = [i for i in range(len(lines)) if house_split(f.name, i) == "evaluation"]
    assert counted
    assert others
    # another copy under the same base name: the houses in another order, one counted house last
    copy = tmp_path / f.name
    with gzip.open(copy, "wt", encoding="utf-8") as fh:
        fh.write("\n".join(lines[i] for i in [*others[::-1], counted[0]]) + "\n")
    src = HouseSource(paths=(str(copy),))
    stats = statistics_info()
    assert len(stats.counted_houses) > len(counted)  # the other shared files' houses too
    got = eligible_houses(src, _tiny(difficulty="any", statistics=stats))
    assert got == list(range(len(others)))  # every uncounted house, not the counted copy
    # by file name and line alone the run would drop other houses and keep the counted one
    by_name = eligible_houses(
        src, _tiny(difficulty="any", statistics=replace(stats, counted_houses=frozenset()))
    )
    assert by_name != got
    assert settings_for(_tiny(statistics=stats), src)["stats_split"]["houses"] == len(
        stats.counted_houses
    )


def test_a_json_house_file_is_evaluated_and_its_counted_houses_are_known(
    procthor_dir: Path, tmp_path: Path
) -> None:
    from strive.core.split import house_split
    from strive.sim.procthor import house_texts
    from strive.vlm.stats import statistics_info

    f = procthor_dir / "houses" / "procthor-multiroom.jsonl.gz"
    texts = list(house_texts(f))
    counted = next(i for i in range(len(texts)) if house_split(f.name, i) == "statistics")
    other = next(i for i in range(len(texts)) if house_split(f.name, i) == "evaluation")
    (tmp_path / "asset-database.json").write_text(
        (procthor_dir / "asset-database.json").read_text()
    )
    mine = tmp_path / "my-houses.json"
    mine.write_text(json.dumps([json.loads(texts[other]), json.loads(texts[counted])], indent=2))
    src = HouseSource(paths=(str(mine),))
    assert src.count() == 2
    assert src.room_counts() == [len(json.loads(texts[i])["rooms"]) for i in (other, counted)]
    got = eligible_houses(src, _tiny(difficulty="any", statistics=statistics_info()))
    assert got == [0]  # the pretty-printed copy of a counted house is still known
    assert src.load(0).house_id == "my-houses.json#0"


def test_success_distance_sets_the_shortest_path_of_spl() -> None:
    from strive.eval import run_episode
    from strive.sim.episodes import GoalOracle, generate_episodes
    from strive.sim.world import ground_truth_map

    house = SOURCE.load(0)
    gt = ground_truth_map(house)
    ep = generate_episodes(house, rng=np.random.default_rng(0), gt_map=gt)[0]
    out = run_episode(
        house,
        ep,
        policy="frontier",
        vlm=None,
        detector="perfect",
        config=PolicyConfig(max_steps=3, success_distance_m=0.5),
        gt_map=gt,
    )
    x, y, _ = ep.start_xy_yaw
    half = GoalOracle(house, gt, category=ep.object_category, success_distance_m=0.5)
    assert out.record["geodesic_distance_m"] == pytest.approx(
        half.distance_to_goal_m((x, y)), abs=1e-3
    )
    assert out.record["geodesic_distance_m"] > ep.geodesic_distance_m
    assert out.record["success_distance_m"] == 0.5


# --- issue #17: worker processes die with the run ------------------------------------------


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _eval_cmd(out: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "strive.cli",
        "eval",
        "--episodes",
        "6",
        "--policy",
        "frontier",
        "--workers",
        "2",
        "--detector",
        "perfect",
        "--max-steps",
        "80",
        "--procedural-houses",
        "3",
        "--seed",
        "3",
        "--out",
        str(out),
    ]


def _start_and_wait_for_workers(out: Path) -> tuple[subprocess.Popen[bytes], list[int]]:
    proc = subprocess.Popen(_eval_cmd(out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    workers: list[int] = []
    while time.time() < deadline:
        workers = [c for c in _children(proc.pid) if _alive(c)]
        if len(workers) >= 2 and (out / "settings.json").exists():
            break
        time.sleep(0.2)
    time.sleep(2.0)  # let them start working
    workers = sorted(set(workers) | {c for c in _children(proc.pid) if _alive(c)})
    assert len(workers) >= 2
    return proc, workers


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_leaves_no_worker_alive(tmp_path: Path) -> None:
    proc, workers = _start_and_wait_for_workers(tmp_path / "run")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(10)
    assert [w for w in workers if _alive(w)] == []


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_stops_workers_keeps_records_and_a_rerun_completes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc, workers = _start_and_wait_for_workers(out)
    records = out / "episodes.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (records.exists() and records.read_text().count("\n")):
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGTERM)
    proc.wait(timeout=30)
    assert proc.returncode != 0
    time.sleep(10)
    assert [w for w in workers if _alive(w)] == []
    before = load_records(records)
    assert 1 <= len(before) <= 6
    text = records.read_text()
    assert text.endswith("\n")
    subprocess.run(_eval_cmd(out), check=True, capture_output=True, timeout=600)
    after = load_records(records)
    assert sorted(r["index"] for r in after) == list(range(6))
    assert after[: len(before)] == before


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        for c in _children(todo.pop()):
            out.append(c)
            todo.append(c)
    return out


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killed_ray_driver_leaves_no_process_of_its_local_cluster(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    cmd = [*_eval_cmd(tmp_path / "ray"), "--backend", "ray"]
    cmd[cmd.index("--max-steps") + 1] = "300"
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 180
    tasks: list[int] = []
    while time.time() < deadline:
        procs = [p for p in _descendants(proc.pid) if _alive(p)]
        names = {p: Path(f"/proc/{p}/cmdline").read_bytes() for p in procs if _alive(p)}
        tasks = [p for p, n in names.items() if b"ray::_shard_list" in n]
        if len(tasks) >= 2:
            break
        time.sleep(0.5)
    assert len(tasks) >= 2, "no Ray task started"
    time.sleep(1.0)
    cluster = [p for p in _descendants(proc.pid) if _alive(p)]
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(10)
    assert [p for p in cluster if _alive(p)] == []


def test_cli_resume_mismatch_exits_2_naming_the_key(tmp_path: Path) -> None:
    out = tmp_path / "o"
    base = [
        sys.executable,
        "-m",
        "strive.cli",
        "eval",
        "--episodes",
        "1",
        "--policy",
        "frontier",
        "--detector",
        "perfect",
        "--max-steps",
        "5",
        "--procedural-houses",
        "2",
        "--out",
        str(out),
    ]
    first = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    assert '{"out"' not in first.stdout
    assert first.stdout.splitlines()[0].startswith("policy")
    again = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0
    assert "1 of 1 episodes already done" in again.stderr
    assert again.stdout == first.stdout
    other = subprocess.run(
        [*base, "--seed", "5", "--noise", "ideal"], capture_output=True, text=True, timeout=300
    )
    assert other.returncode == 2
    lines = other.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "seed (stored 0, now 5)" in lines[0]
    assert "noise (stored 'realistic', now 'ideal')" in lines[0]
    assert "--overwrite" in lines[0]
    forced = subprocess.run(
        [*base, "--seed", "5", "--overwrite"], capture_output=True, text=True, timeout=300
    )
    assert forced.returncode == 0, forced.stderr
