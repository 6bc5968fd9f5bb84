"""``compare``'s whole logic on hand-made leaderboard rows, and its exit codes through the CLI."""

import math

import pytest
from test_runner_fixtures import record, write_run
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig
from openin_bench.cli import app
from openin_bench.runner.compare import compare, load_rows
from openin_bench.runner.leaderboard import COLUMNS, RATES, leaderboard_rows, write_csv
from openin_bench.runner.store import ResultsError
from openin_bench.results import load

ORACLE = AgentConfig("oracle", "oracle", {})


def row(agent="a", version=1, hash_="h1", episodes=4, goals=12, errors=0, **rates):
    """A leaderboard row; every rate NaN unless given as ``name=(value, lo, hi)``."""
    out = {c: math.nan for c in COLUMNS}
    out.update(
        {
            "suite": "smoke-v0",
            "suite_version": version,
            "agent": agent,
            "agent_hash": hash_,
            "scene": "all",
            "privileged": False,
            "episodes": episodes,
            "goals": goals,
            "errors": errors,
        }
    )
    for name, (value, lo, hi) in rates.items():
        out.update({name: value, f"{name}_lo": lo, f"{name}_hi": hi})
    return out


def test_a_drop_beyond_tol_regresses_and_within_tol_does_not():
    old, new = [row(SR=(0.60, 0.5, 0.7))], [row(SR=(0.55, 0.45, 0.65))]
    assert compare(new, old, tol=0.0, metrics=("SR",)).regressed_agents == ("a",)
    ok = compare(new, old, tol=0.05, metrics=("SR",))
    assert not ok.failed and [d.delta for d in ok.deltas if d.metric == "SR"] == [pytest.approx(-0.05)]


def test_a_rise_in_errors_is_a_regression():
    result = compare([row(errors=2, SR=(0.7, 0.6, 0.8))], [row(errors=1, SR=(0.6, 0.5, 0.7))], tol=0.0)
    assert result.failed and result.regressed_agents == ("a",)
    assert [(d.old, d.new, d.regressed) for d in result.deltas if d.metric == "errors"] == [(1, 2, True)]


def test_the_separated_flag_means_disjoint_intervals():
    old = [row(SR=(0.5, 0.4, 0.6), SPL=(0.5, 0.4, 0.6))]
    new = [row(SR=(0.8, 0.7, 0.9), SPL=(0.55, 0.45, 0.65))]
    flags = {d.metric: d.separated for d in compare(new, old, 0.0, ("SR", "SPL")).deltas}
    assert flags == {"SR": True, "SPL": False, "errors": False}


def test_nan_on_either_side_is_skipped():
    result = compare([row(SR=(0.5, 0.4, 0.6))], [row(SR=(0.5, 0.4, 0.6), SPL=(0.4, 0.3, 0.5))], 0.0, ("SR", "SPL"))
    assert [d.metric for d in result.deltas] == ["SR", "errors"] and not result.failed


def test_a_config_change_is_a_note_and_still_compared():
    result = compare([row(hash_="h2", SR=(0.5, 0.4, 0.6))], [row(SR=(0.5, 0.4, 0.6))], 0.0, ("SR",))
    assert result.notes == ("a: config h1 -> h2",) and not result.failed and len(result.deltas) == 2


def test_another_suite_version_is_not_compared_and_fails():
    result = compare([row(version=2, SR=(0.9, 0.8, 1.0))], [row(SR=(0.5, 0.4, 0.6))], 0.0)
    assert result.failed and result.deltas == ()
    assert result.problems == ("a: ran suite smoke-v0 v2, the old side v1: not comparable",)


def test_agents_on_one_side_only():
    result = compare([row("a"), row("c")], [row("a"), row("b")], 0.0)
    assert (result.only_old, result.only_new) == (("b",), ("c",))
    assert result.problems == ("missing in new: b",) and result.failed
    assert not compare([row("a"), row("c")], [row("a")], 0.0).failed  # an agent added is fine


def test_fewer_episodes_another_suite_or_nothing_fails():
    assert compare([row(episodes=3, goals=9)], [row()], 0.0).problems == (
        "a: 3 episodes (9 goals) in new, 4 (12 goals) in old",
    )
    other = dict(row(), suite="paper-v0")
    assert compare([other], [row()], 0.0).problems == ("new ran suite paper-v0, old smoke-v0",)
    assert compare([], [row()], 0.0).problems == ("new has no results",)


def test_a_per_scene_csv_is_rejected(tmp_path):
    run = write_run(tmp_path / "run", [(ORACLE, "scene_1/00", record("scene_1/00", [True]), True)])
    write_csv(leaderboard_rows(load(run), by_scene=True), tmp_path / "scenes.csv")
    with pytest.raises(ResultsError, match="per-scene rows only"):
        load_rows(tmp_path / "scenes.csv")
    assert set(RATES) <= set(load_rows(run)[0])


def test_cli_an_empty_new_run_and_a_missing_agent_exit_1(tmp_path):
    old = write_run(tmp_path / "old", [(ORACLE, "scene_1/00", record("scene_1/00", [True]), True)])
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "episodes.jsonl").write_text("")
    res = CliRunner().invoke(app, ["compare", str(tmp_path / "empty"), "--against", str(old)])
    assert res.exit_code == 1 and "not comparable: new has no results" in res.output
    assert "no regression" not in res.output
    other = write_run(
        tmp_path / "other", [(AgentConfig("random", "random", {}), "scene_1/00", record("scene_1/00", [True]), False)]
    )
    res = CliRunner().invoke(app, ["compare", str(other), "--against", str(old)])
    assert res.exit_code == 1 and "not comparable: missing in new: oracle" in res.output
    assert CliRunner().invoke(app, ["compare", str(old), "--against", str(old)]).exit_code == 0
