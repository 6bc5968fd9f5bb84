"""The runner's commands: user errors are one line with exit 2; `agents` lists every agent."""

import json

import pytest
from test_runner_fixtures import record, write_run
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig, registered
from openin_bench.cli import app
from openin_bench.env.suite import load_suite


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "suite", "smok-v0"], "unknown suite 'smok-v0'; did you mean smoke-v0?"),
        (["run", "suite", "smoke-v0", "--agents", "oracel"], "unknown agent 'oracel'; did you mean oracle?"),
        (["run", "suite", "smoke-v0", "--executor", "slurm"], "unknown executor 'slurm'"),
        (["run", "suite", "smoke-v0", "--address", "auto"], "--address joins a Ray cluster"),
        (["leaderboard", "{tmp}/nothing"], "no results"),
        (["leaderboard", "{tmp}", "--by", "room"], "only 'scene'"),
        (["compare", "{tmp}/new", "--against", "{tmp}/old.csv"], "neither a run directory nor a leaderboard CSV"),
        (["compare", "{tmp}/new", "--against", "{tmp}/bad.csv"], "not a leaderboard CSV"),
        (["compare", "{tmp}/new", "--against", "{tmp}/new", "--metrics", "SR,speed"], "unknown metric 'speed'"),
    ],
)
def test_user_errors_are_one_line(tmp_path, args, message):
    (tmp_path / "bad.csv").write_text("agent,SR\noracle,1.0\n")
    write_run(
        tmp_path / "new", [(AgentConfig("oracle", "oracle", {}), "scene_1/00", record("scene_1/00", [True]), True)]
    )
    res = CliRunner().invoke(
        app,
        [a.format(tmp=tmp_path) for a in args]
        + (["--out", str(tmp_path / "run")] if args[:2] == ["run", "suite"] else []),
    )
    assert res.exit_code == 2, res.output
    assert message in res.output and len(res.output.strip().splitlines()) == 1


def test_a_run_directory_keeps_its_suite_and_seed(tmp_path):
    version = load_suite("smoke-v0").version
    (tmp_path / "config.json").write_text(
        json.dumps({"suite": {"name": "smoke-v0", "version": version}, "seed": 5, "agents": []})
    )
    res = CliRunner().invoke(app, ["run", "suite", "smoke-v0", "--agents", "oracle", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert f"holds suite smoke-v0 v{version} seed 5, not smoke-v0 v{version} seed 0" in res.output


def test_agents_lists_one_line_per_registered_agent():
    res = CliRunner().invoke(app, ["agents"])
    lines = res.output.strip().splitlines()
    assert res.exit_code == 0 and len(lines) == len(registered()) + 1
    assert [line.split()[0] for line in lines[:-1]] == list(registered())
    assert lines[-1].startswith("baselines (--agents all): ")
