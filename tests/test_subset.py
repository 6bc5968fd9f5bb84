"""``run suite --shard i/n --limit N``: parsing, the partition, the limit, and how a run directory
and its leaderboard record the part they ran."""

from __future__ import annotations

import pytest
from test_runner_fixtures import SUITE, record, write_run
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig
from openin_bench.cli import app
from openin_bench.cli.errors import USER_ERROR_EXIT
from openin_bench.env.episodes import load_episodes
from openin_bench.env.suite import load_suite
from openin_bench.runner.compare import compare, load_rows
from openin_bench.runner.store import ResultsError, ResultStore
from openin_bench.runner.subset import Subset, parse_subset

PAPER = load_episodes(load_suite("paper-v0"))  # 23 episodes: shards of unequal size


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--shard", "0/0"], "--shard 0/0: need 1 <= i <= n"),
        (["--shard", "3/2"], "--shard 3/2: need 1 <= i <= n"),
        (["--shard", "0/4"], "--shard 0/4: need 1 <= i <= n"),
        (["--shard", "1/x"], "--shard 1/x: need i/n with whole numbers"),
        (["--shard", "2"], "--shard 2: need i/n with whole numbers"),
        (["--shard", "-1/2"], "--shard -1/2: need i/n with whole numbers"),
        (["--limit", "0"], "--limit 0: need a positive whole number"),
        (["--limit", "ten"], "--limit ten: need a positive whole number"),
        (["--limit", "-3"], "--limit -3: need a positive whole number"),
    ],
)
def test_a_bad_shard_or_limit_is_one_line_before_any_work(tmp_path, args, needle):
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["run", "suite", "smoke-v0", "--agents", "oracle", "--out", str(out), *args])
    lines = res.output.strip().splitlines()
    assert res.exit_code == USER_ERROR_EXIT and len(lines) == 1 and lines[0].startswith(f"error: {needle}"), res.output
    assert not out.exists()


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 23, 30])
def test_the_shards_are_disjoint_and_their_union_is_the_suite(n):
    shards = [parse_subset(f"{i}/{n}", None).select(PAPER) for i in range(1, n + 1)]
    ids = [e.id for part in shards for e in part]
    assert len(ids) == len(set(ids)) and sorted(ids) == sorted(e.id for e in PAPER)
    assert ids == sorted(ids)  # contiguous parts of the sorted order: a home's sequences stay together
    assert max(map(len, shards)) - min(map(len, shards)) <= 1


def test_limit_takes_the_first_episodes_by_id_after_the_shard():
    ordered = sorted(PAPER, key=lambda e: e.id)
    assert parse_subset(None, "4").select(PAPER) == ordered[:4]
    assert parse_subset(None, "100").select(PAPER) == ordered
    assert parse_subset("2/2", "3").select(reversed(PAPER)) == ordered[11:14]  # any input order
    assert Subset().select(PAPER) == ordered


def test_the_label_and_the_config_round_trip():
    for subset, label in [
        (Subset(), ""),
        (Subset((2, 8)), "shard 2/8"),
        (Subset(limit=10), "limit 10"),
        (Subset((1, 4), 3), "shard 1/4, limit 3"),
    ]:
        assert subset.label == label and Subset.from_config(subset.to_config()) == subset
    assert Subset.from_config(None) == Subset()  # a run directory from before subsets: the whole suite


def test_an_empty_shard_is_refused(tmp_path):
    from openin_bench.runner.run import run_suite

    with pytest.raises(ResultsError, match=r"^shard 9/30 of suite smoke-v0 \(4 episodes\) holds no episode$"):
        run_suite("smoke-v0", [AgentConfig("oracle", "oracle", {})], tmp_path / "run", subset=Subset((9, 30)))
    assert not (tmp_path / "run").exists()


def test_compare_refuses_a_subset_against_the_whole_suite(tmp_path):
    oracle = AgentConfig("oracle", "oracle", {})
    whole = write_run(tmp_path / "whole", [(oracle, "scene_1/00", record("scene_1/00", [True, True]), True)])
    part = write_run(tmp_path / "part", [(oracle, "scene_1/00", record("scene_1/00", [True, True]), True)])
    ResultStore(part).write_config(
        {"suite": {"name": SUITE, "version": 0}, "seed": 0, "subset": Subset((1, 2)).to_config()}
    )
    rows = load_rows(part)
    assert rows[0]["subset"] == "shard 1/2" and load_rows(whole)[0]["subset"] == ""
    assert compare(rows, load_rows(whole), 0.0).problems == ("new ran shard 1/2, old the whole suite",)
    assert not compare(load_rows(whole), load_rows(whole), 0.0).problems
