"""Leaderboard columns and values, and compare, on hand-made run directories."""

import csv
import math

import pytest
from test_runner_fixtures import record, write_run
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig
from openin_bench.cli import app
from openin_bench.runner.leaderboard import COLUMNS, leaderboard_rows, read_csv, write_csv
from openin_bench.results import FRAME_COLUMNS, load

ORACLE, RANDOM = AgentConfig("oracle", "oracle", {}), AgentConfig("random", "random", {"stop_prob": 0.01})
BOOT = ("", "_lo", "_hi")
EXPECTED_COLUMNS = (
    ["suite", "suite_version", "agent", "agent_hash", "scene", "privileged", "episodes", "goals"]
    + [
        m + b
        for m in ["SR", "SPL"]
        + [f"{k}({i})" for k in ("SR", "Tasks_SR", "SPL") for i in range(1, 6)]
        + [f"SR[{g}]" for g in ("semantic", "instance", "demand", "text", "image", "both")]
        + ["mean_steps"]
        for b in BOOT
    ]
    + ["errors", "package_version", "git_sha", "subset"]
)


def oracle_entries(first=(True, True, True, True)):
    return [
        (ORACLE, "scene_1/00", record("scene_1/00", list(first)), True),
        (ORACLE, "scene_1/01", record("scene_1/01", [True, False, True, True]), True),
        (ORACLE, "scene_2/00", record("scene_2/00", [False, True, True, True, True]), True),
    ]


RANDOM_ENTRIES = [
    (RANDOM, "scene_1/00", record("scene_1/00", [False] * 4), False),
    (RANDOM, "scene_1/01", "Traceback (most recent call last):\nRuntimeError: boom", False),
]


@pytest.fixture
def run_dir(tmp_path):
    return write_run(tmp_path / "old", oracle_entries() + RANDOM_ENTRIES)


def test_columns_are_fixed():
    assert list(COLUMNS) == EXPECTED_COLUMNS


def test_values_by_hand(run_dir):
    oracle, rand = leaderboard_rows(load(run_dir))
    assert (oracle["agent"], oracle["privileged"], oracle["episodes"], oracle["goals"]) == ("oracle", True, 3, 13)
    expected = {
        "SR": 11 / 13,
        "SPL": 0.5 * 11 / 13,
        "SR(1)": 2 / 3,
        "SR(2)": 2 / 3,
        "SR(3)": 1.0,
        "SR(5)": 1.0,
        "Tasks_SR(1)": 2 / 3,
        "Tasks_SR(2)": 1 / 3,
        "Tasks_SR(4)": 1 / 3,
        "Tasks_SR(5)": 0.0,
        "SPL(4)": 0.5,
        "SR[semantic]": 3 / 4,
        "SR[instance]": 5 / 6,
        "SR[demand]": 1.0,
        "SR[text]": 6 / 7,
        "SR[image]": 2 / 3,
        "SR[both]": 1.0,
        "mean_steps": 10.0,
    }
    assert {k: oracle[k] for k in expected} == pytest.approx(expected)
    for m in expected:
        assert oracle[f"{m}_lo"] <= oracle[m] <= oracle[f"{m}_hi"]
    assert (oracle["SR_lo"], oracle["SR_hi"]) < (11 / 13, 1.0)  # a real spread over three sequences
    # the errored job counts: its 4 goals failed (SR and SPL 0), one error
    assert (
        rand["agent"],
        rand["episodes"],
        rand["goals"],
        rand["errors"],
        rand["SR"],
        rand["SR_lo"],
        rand["SR_hi"],
        rand["SPL"],
    ) == ("random", 2, 8, 1, 0.0, 0.0, 0.0, 0.0)
    assert math.isnan(rand["Tasks_SR(5)"]) and oracle["errors"] == 0 and oracle["git_sha"] == rand["git_sha"]


def test_by_scene_rows(run_dir):
    rows = leaderboard_rows(load(run_dir), by_scene=True)
    assert [(r["scene"], r["agent"], r["episodes"], r["errors"]) for r in rows] == [
        ("scene_1", "oracle", 2, 0),
        ("scene_1", "random", 2, 1),
        ("scene_2", "oracle", 1, 0),
    ]
    assert rows[0]["SR"] == pytest.approx(7 / 8)


def test_csv_round_trip(run_dir, tmp_path):
    rows = leaderboard_rows(load(run_dir))
    write_csv(rows, tmp_path / "lb.csv")
    with open(tmp_path / "lb.csv") as f:
        assert next(csv.reader(f)) == EXPECTED_COLUMNS
    back = read_csv(tmp_path / "lb.csv")
    for old, new in zip(rows, back):
        for c in COLUMNS:
            if isinstance(old[c], float):
                assert (math.isnan(old[c]) and math.isnan(new[c])) or new[c] == pytest.approx(old[c], abs=5e-5)
            else:
                assert new[c] == old[c]


def test_leaderboard_command(run_dir, tmp_path):
    out = tmp_path / "lb.csv"
    res = CliRunner().invoke(app, ["leaderboard", str(run_dir), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert [r["agent"] for r in read_csv(out)] == ["oracle", "random"]
    res = CliRunner().invoke(app, ["leaderboard", str(tmp_path / "nowhere")])
    assert res.exit_code == 2 and "no results" in res.output


def test_compare_exits_1_on_a_regression_and_0_within_tol(run_dir, tmp_path):
    new = write_run(tmp_path / "new", oracle_entries(first=(True, True, True, False)) + RANDOM_ENTRIES)
    cli = CliRunner()
    res = cli.invoke(app, ["compare", str(new), "--against", str(run_dir)])
    assert res.exit_code == 1 and "regressed beyond tol 0.0: oracle" in res.output
    assert cli.invoke(app, ["compare", str(new), "--against", str(run_dir), "--tol", "0.34"]).exit_code == 0
    assert cli.invoke(app, ["compare", str(run_dir), "--against", str(new)]).exit_code == 0  # an improvement
    csv_path = tmp_path / "old.csv"
    assert cli.invoke(app, ["leaderboard", str(run_dir), "--out", str(csv_path)]).exit_code == 0
    assert cli.invoke(app, ["compare", str(new), "--against", str(csv_path), "--metrics", "SR"]).exit_code == 1
    assert (
        cli.invoke(
            app, ["compare", str(new), "--against", str(csv_path), "--metrics", "SR,SPL", "--tol", "0.08"]
        ).exit_code
        == 0
    )


def test_results_load_is_one_row_per_goal(run_dir):
    frame = load(run_dir)
    assert list(frame.columns) == list(FRAME_COLUMNS)
    assert len(frame) == 4 + 4 + 5 + 4 + 4  # oracle 13 goals, random 4 run + 4 of the errored job
    oracle = frame[frame["agent"] == "oracle"]
    assert oracle["privileged"].all() and list(oracle["goal"])[:4] == [1, 2, 3, 4]
    assert oracle["success"].sum() == 11 and oracle["spl"].sum() == pytest.approx(11 * 0.5)
    errored = frame[(frame["agent"] == "random") & (frame["episode"] == "scene_1/01")]
    assert list(errored["failure"]) == ["error"] * 4 and not errored["success"].any()
    assert (errored["spl"] == 0).all() and errored["steps"].isna().all()
    assert list(errored["kind"]) == ["semantic", "instance", "demand", "instance"]


def test_errored_goals_leave_mean_steps_alone(run_dir):
    _, rand = leaderboard_rows(load(run_dir))
    assert rand["mean_steps"] == 10.0  # the 4 goals that ran, not the errored ones


def test_per_scene_pivot_as_in_the_readme(run_dir):
    frame = load(run_dir)
    pivot = frame.pivot_table(index="agent", columns="scene", values="success", aggfunc="mean")
    assert pivot.loc["oracle", "scene_1"] == pytest.approx(7 / 8) and pivot.loc["oracle", "scene_2"] == 0.8
    assert pivot.loc["random", "scene_1"] == 0.0 and math.isnan(pivot.loc["random", "scene_2"])
