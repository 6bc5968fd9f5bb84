"""Agents as plug-ins, their typed parameters, ``check_agent``, and every registered agent on a short episode."""

from __future__ import annotations

import json

import pytest
import yaml
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentError, baseline_configs, registered, resolve_agents
from openin_bench.cli import app
from openin_bench.env.check import AgentCheckError, check_agent


@pytest.fixture
def user_dirs(tmp_path, monkeypatch):
    """Empty user suites and baselines directories (the env vars restored afterwards) and a
    short user suite ``tiny-v0``: smoke-v0's homes, one sequence each, 3 steps per goal."""
    for var in ("OPENIN_SUITES_DIR", "OPENIN_SCENES_DIR", "OPENIN_BASELINES_DIR"):
        monkeypatch.setenv(var, "")
    suites, baselines = tmp_path / "suites", tmp_path / "baselines"
    suites.mkdir()
    baselines.mkdir()
    (suites / "tiny-v0.yaml").write_text(
        yaml.safe_dump(
            {
                "name": "tiny-v0",
                "version": 0,
                "seed": 7,
                "goals_per_sequence": [2, 2],
                "max_steps_per_goal": 3,
                "scenes": [{"scene": "scene_1", "sequences": 1}],
                "camera": {"width": 64, "height": 48},
            }
        )
    )
    return suites, baselines


def cli(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    return result.exit_code, result.output


def test_a_plugin_is_listed_and_built(plugin):
    assert registered()["turner"] == "turns left a few times per goal, then stops"
    (config,) = resolve_agents("turner")
    agent = config.build()
    assert type(agent).__name__ == "TurnerAgent" and agent.turns == 1
    code, out = cli("agents")
    assert code == 0 and any(line.startswith("turner ") for line in out.splitlines())


def test_check_agent_runs_a_plugin_for_one_short_episode(plugin):
    record = check_agent(resolve_agents("turner")[0].build())
    assert [(g.steps, g.stop_called) for g in record.goals] == [(2, True)] * len(record.goals)


class _NoAct:
    name, privileged, uses_survey = 3, False, "yes"

    def reset(self, start):
        pass


class _OffTheMap:
    name, privileged, uses_survey = "off", False, False

    def reset(self, start):
        pass

    def act(self, observation):
        return 9


def test_check_agent_names_what_an_agent_breaks(short_env):
    with pytest.raises(
        AgentCheckError,
        match="name must be a str, got 3; uses_survey must be a bool, got 'yes'; "
        r"no act\(\) method",
    ):
        check_agent(_NoAct())
    with pytest.raises(AgentCheckError, match="agent off: action 9 is not in Discrete"):
        check_agent(_OffTheMap(), env=short_env)


@pytest.mark.parametrize(
    "params, message",
    [
        ({"turns": "many"}, "field params.turns: Input should be a valid integer"),
        ({"spins": 2}, "field params.spins: Extra inputs are not permitted"),
    ],
)
def test_agent_parameters_are_checked_when_the_config_is_read(plugin, user_dirs, monkeypatch, params, message):
    _, baselines = user_dirs
    path = baselines / "my-turner.yaml"
    path.write_text(yaml.safe_dump({"agent": "turner", "params": params}))
    monkeypatch.setenv("OPENIN_BASELINES_DIR", str(baselines))
    with pytest.raises(AgentError, match=f"{path}: {message}"):
        baseline_configs()
    path.write_text(yaml.safe_dump({"agent": "turner", "params": {"turns": 2}}))
    assert baseline_configs()["my-turner"].build().turns == 2


def test_a_plugin_with_a_user_config_runs_from_the_cli_and_a_fixed_config_resumes(plugin, user_dirs, tmp_path):
    suites, baselines = user_dirs
    out = tmp_path / "run"
    dirs = ("--suites-dir", suites, "--baselines-dir", baselines)
    assert cli(*dirs, "episodes", "generate", "tiny-v0")[0] == 0
    (baselines / "my-turner.yaml").write_text("agent: turner\nparams: {turns: 1.5}\n")
    code, err = cli(*dirs, "run", "suite", "tiny-v0", "--agents", "my-turner,random", "--out", out)
    assert code == 2 and err.strip() == (
        f"error: {baselines / 'my-turner.yaml'}: field params.turns: "
        "Input should be a valid integer, got a number with a fractional part"
    )
    assert not out.exists()  # nothing started
    (baselines / "my-turner.yaml").write_text("agent: turner\nparams: {turns: 1}\n")
    code, text = cli(*dirs, "run", "suite", "tiny-v0", "--agents", "my-turner", "--out", out, "--pictures", 0)
    assert code == 0, text
    lines = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert [(line["agent_label"], line["status"]) for line in lines] == [("my-turner", "ok")]
    assert [g["steps"] for g in lines[0]["record"]["goals"]] == [2, 2]


def test_an_unknown_user_directory_is_one_line(tmp_path):
    code, out = cli("--suites-dir", tmp_path / "nowhere", "agents")
    assert code == 2 and out.strip() == f"error: --suites-dir {tmp_path / 'nowhere'}: not a directory"


@pytest.mark.parametrize("name", sorted(registered()))
def test_every_registered_agent_runs_one_short_episode(short_env, name):
    record = check_agent(resolve_agents(name)[0].build(), env=short_env, episode="scene_1/00")
    assert len(record.goals) == 3 and all(g.steps <= 3 for g in record.goals)
