"""The evaluation harness: same episodes per policy, resume after kill -9, fallbacks, Ray."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from strive.eval import EvalConfig, HouseSource, load_records, make_episode_specs, run_evaluation
from strive.eval.runner import _run_shard
from strive.vlm import make_vlm

SOURCE = HouseSource(procedural_houses=3, procedural_rooms=(3, 4))


def test_episode_draw_is_seeded_and_shared_by_policies() -> None:
    a = make_episode_specs(10, episodes=6, seed=4)
    b = make_episode_specs(10, episodes=6, seed=4)
    c = make_episode_specs(10, episodes=6, seed=5)
    assert a == b
    assert a != c
    assert len({s.house_index for s in a}) == 6  # spread over houses


def test_config_errors_name_the_option() -> None:
    with pytest.raises(ValueError, match="backend must be one of 'local', 'ray'"):
        EvalConfig(backend="gpu").validate()  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        EvalConfig(episodes=0).validate()
    with pytest.raises(ValueError, match="policies must not repeat"):
        EvalConfig(policies=("strive", "strive")).validate()


def test_torn_last_line_is_dropped(tmp_path: Path) -> None:
    p = tmp_path / "episodes.jsonl"
    p.write_text('{"policy": "strive", "index": 0}\n{"policy": "str')
    assert load_records(p) == [{"policy": "strive", "index": 0}]
    assert p.read_text() == '{"policy": "strive", "index": 0}\n'


def test_corrupt_middle_line_is_an_error(tmp_path: Path) -> None:
    p = tmp_path / "episodes.jsonl"
    p.write_text('{"a": 1}\nnot json\n{"b": 2}\n')
    with pytest.raises(ValueError, match="line 2 is not JSON"):
        load_records(p)


def _small(policies: tuple[str, ...] = ("frontier",), **kw: object) -> EvalConfig:
    kw.setdefault("vlm_factory", make_vlm)
    return EvalConfig(episodes=2, policies=policies, detector="perfect", seed=1, max_steps=40, **kw)  # type: ignore[arg-type]


def test_summary_contract_and_rerun_is_a_no_op(tmp_path: Path) -> None:
    summary = run_evaluation(SOURCE, _small(("frontier", "strive")), tmp_path)
    assert set(summary) == {"policies", "paired", "config"}
    for name in ("frontier", "strive"):
        m = summary["policies"][name]
        for key in (
            "episodes",
            "success_rate",
            "spl",
            "soft_spl",
            "dtg_m",
            "vlm_calls_per_episode",
            "prompt_tokens_per_episode",
            "seconds_per_episode",
        ):
            assert key in m
        assert 0.0 <= m["success_rate"] <= 1.0
    cfg = summary["config"]
    assert cfg["seed"] == 1
    assert cfg["detector"] == "perfect"
    assert "version" in cfg
    assert "model" in cfg
    lines = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == 4
    # identical episodes for both policies
    recs = [json.loads(x) for x in lines]
    by_policy = {
        p: sorted(r["episode_id"] for r in recs if r["policy"] == p) for p in ("frontier", "strive")
    }
    assert by_policy["frontier"] == by_policy["strive"]
    before = (tmp_path / "episodes.jsonl").read_bytes()
    run_evaluation(SOURCE, _small(("frontier", "strive")), tmp_path)
    assert (tmp_path / "episodes.jsonl").read_bytes() == before
    assert (
        json.loads((tmp_path / "summary.json").read_text())["policies"]["strive"]["episodes"] == 2
    )


@pytest.mark.slow
def test_resume_after_kill_loses_and_duplicates_nothing(tmp_path: Path) -> None:
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "strive.cli",
        "eval",
        "--episodes",
        "4",
        "--policy",
        "strive",
        "--detector",
        "realistic",
        "--seed",
        "2",
        "--max-steps",
        "40",
        "--procedural-houses",
        "3",
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    records = out / "episodes.jsonl"
    deadline = time.time() + 240
    while time.time() < deadline:
        if records.exists() and records.read_text().count("\n") >= 1:
            break
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = records.read_text().count("\n")
    assert 1 <= done_before < 4
    subprocess.run(
        cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=600
    )
    recs = load_records(records)
    keys = [(r["policy"], r["index"]) for r in recs]
    assert sorted(keys) == [("strive", i) for i in range(4)]
    # the same seed without a kill gives the same records
    fresh = tmp_path / "fresh"
    subprocess.run(
        [*cmd[:-1], str(fresh)],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        timeout=600,
    )

    def strip(rs):
        return sorted(
            json.dumps({k: v for k, v in r.items() if k != "seconds"}, sort_keys=True) for r in rs
        )

    assert strip(recs) == strip(load_records(fresh / "episodes.jsonl"))


def test_episode_completes_when_the_vlm_fails_every_other_call() -> None:
    from flaky_server import flaky_server

    from strive.eval import run_episode
    from strive.policy import PolicyConfig
    from strive.vlm import OpenAICompatibleVLM

    with flaky_server() as server:
        vlm = OpenAICompatibleVLM(
            model="flaky-1",
            base_url=server.base_url,
            api_key_env="STRIVE_TEST_NO_KEY",
            max_retries=0,
            timeout_s=10,
        )
        house = SOURCE.load(0)
        import numpy as np

        from strive.sim.episodes import generate_episodes
        from strive.sim.world import ground_truth_map

        gt = ground_truth_map(house)
        episode = generate_episodes(house, rng=np.random.default_rng(0), gt_map=gt)[0]
        out = run_episode(
            house,
            episode,
            policy="viewpoint",
            vlm=vlm,
            detector="perfect",
            seed=0,
            config=PolicyConfig(max_steps=120),
            gt_map=gt,
        )
    decisions = out.result.decisions
    assert server.calls >= 2
    assert server.failures >= 1
    assert any(d["fallback_used"] for d in decisions)
    assert out.record["steps"] > 0
    assert out.record["fallbacks"] == sum(1 for d in decisions if d["fallback_used"])


@pytest.mark.slow
def test_ray_backend_on_local_ray(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    cfg = _small(("frontier",), backend="ray", workers=2)
    summary = run_evaluation(SOURCE, cfg, tmp_path / "ray")
    local = run_evaluation(SOURCE, _small(("frontier",)), tmp_path / "local")

    def strip(p):
        return sorted(
            json.dumps({k: v for k, v in r.items() if k != "seconds"}, sort_keys=True)
            for r in load_records(p / "episodes.jsonl")
        )

    assert strip(tmp_path / "ray") == strip(tmp_path / "local")
    assert summary["config"]["backend"] == "ray"
    assert local["policies"]["frontier"]["episodes"] == 2


def test_shard_skips_what_is_done() -> None:
    specs = make_episode_specs(SOURCE.count(), episodes=2, seed=1)
    s0 = specs[0]
    recs = list(
        _run_shard(
            SOURCE,
            s0.house_index,
            [s0],
            ("frontier",),
            _small(),
            frozenset({("frontier", s0.index)}),
        )
    )
    assert recs == []


def test_policies_that_ask_a_vlm_need_the_injected_factory() -> None:
    from strive.core import ConfigurationError

    with pytest.raises(ConfigurationError, match="vlm_factory is needed by every policy but"):
        EvalConfig(policies=("frontier", "strive")).validate()
    EvalConfig(policies=("frontier",)).validate()  # the baseline needs no VLM


def test_a_stored_episode_reruns_as_it_was_run(tmp_path: Path) -> None:
    from strive.core import ConfigurationError, FileFormatError, InputError
    from strive.core.split import StatisticsInfo
    from strive.eval import stored_episode

    run_evaluation(SOURCE, _small(("frontier", "strive")), tmp_path)
    records = [r for r in load_records(tmp_path / "episodes.jsonl") if "skipped" not in r]
    assert records
    for r in records:
        stored = stored_episode(tmp_path, r["index"], vlm_factory=make_vlm)
        assert stored.records[r["policy"]] == r
        again = stored.run(r["policy"]).record
        for key in ("success", "spl", "steps", "end_reason", "path_length_m", "vlm_calls"):
            assert again[key] == r[key], key
    with pytest.raises(InputError, match="index: episode 7 has no record"):
        stored_episode(tmp_path, 7, vlm_factory=make_vlm)
    with pytest.raises(InputError, match="policy must be one of"):
        stored_episode(tmp_path, records[0]["index"]).run("strive-no_such")
    with pytest.raises(ConfigurationError, match="vlm_factory is needed"):
        stored_episode(tmp_path, records[0]["index"]).run("strive")
    with pytest.raises(FileFormatError, match=r"settings\.json: cannot read"):
        stored_episode(tmp_path / "nowhere", 0)
    settings = json.loads((tmp_path / "settings.json").read_text())
    settings["stats_sha256"] = "ab" * 32
    (tmp_path / "settings.json").write_text(json.dumps(settings))
    with pytest.raises(ConfigurationError, match="statistics: the run used statistics abab"):
        stored_episode(tmp_path, records[0]["index"], statistics=StatisticsInfo(sha256="cd" * 32))


_FACTORY_CALLS: list[dict[str, object]] = []


def _recording_factory(
    name: str, *, model: str | None = None, base_url: str | None = None, **kw: object
) -> object:
    _FACTORY_CALLS.append(kw)
    return make_vlm(name, model=model, base_url=base_url, **kw)  # type: ignore[arg-type]


def test_reasoner_options_are_recorded_checked_on_resume_and_rerun(tmp_path: Path) -> None:
    from functools import partial

    from strive.core import ConfigurationError, InputError
    from strive.eval import stored_episode

    options = {"continue_threshold": 0.9, "room_cost_m": 1.0}
    cfg = _small(
        ("strive",),
        vlm_factory=partial(make_vlm, reasoner_options=options),
        reasoner_options=tuple(options.items()),
    )
    run_evaluation(SOURCE, cfg, tmp_path)
    settings = json.loads((tmp_path / "settings.json").read_text())
    assert settings["reasoner_options"] == options
    with pytest.raises(ConfigurationError, match=r"settings differ .*reasoner_options"):
        run_evaluation(SOURCE, _small(("strive",)), tmp_path)
    # a run without options keeps the settings' form (no key), so older folders resume
    plain = tmp_path / "plain"
    run_evaluation(SOURCE, _small(("frontier",)), plain)
    assert "reasoner_options" not in json.loads((plain / "settings.json").read_text())
    record = next(r for r in load_records(tmp_path / "episodes.jsonl") if "skipped" not in r)
    _FACTORY_CALLS.clear()
    stored = stored_episode(tmp_path, record["index"], vlm_factory=_recording_factory)
    again = stored.run("strive").record
    assert _FACTORY_CALLS
    assert _FACTORY_CALLS[-1] == {"reasoner_options": options}
    for key in ("success", "spl", "steps", "end_reason", "vlm_calls"):
        assert again[key] == record[key], key
    with pytest.raises(ConfigurationError, match="reasoner_options: only the offline reasoner"):
        EvalConfig(vlm="openai", reasoner_options=(("room_cost_m", 1.0),)).validate()
    with pytest.raises(InputError, match="reasoner_options must not repeat"):
        EvalConfig(
            policies=("frontier",), reasoner_options=(("room_cost_m", 1.0), ("room_cost_m", 2.0))
        ).validate()
