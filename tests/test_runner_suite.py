"""The runner end to end on smoke-v0: real workers, real SAPIEN, the real CLI killed with SIGKILL."""

import json
import re
import shutil
import sys
from collections import Counter
from pathlib import Path

import pytest
from test_runner_fixtures import BROKEN, finished_records, reference_run

from openin_bench.agents.registry import resolve_agents
from openin_bench.runner.run import FloorTally, run_suite
from openin_bench.runner.store import ResultStore

CLI = str(Path(sys.executable).with_name("openin-bench"))
SMOKE_JOBS = 8  # 4 episodes x (oracle, random)


def test_a_job_that_raises_is_recorded_and_the_others_go_on():
    out, code, output = reference_run()
    assert code == 1, output
    assert "12 jobs, 0 already finished, 12 ran, 4 failed" in output
    view = ResultStore(out).view().values()
    errors = [x for x in view if x["status"] == "error"]
    assert {x["agent_label"] for x in errors} == {BROKEN.label} and len(errors) == 4
    assert all("TypeError" in x["error"] and "Traceback" in x["error"] for x in errors)
    assert len(finished_records(out)) == SMOKE_JOBS
    oracle = [x for x in view if x["agent_label"] == "oracle"]
    assert all(x["privileged"] and all(g["success"] for g in x["record"]["goals"]) for x in oracle)
    config = json.loads((out / "config.json").read_text())
    assert config["suite"]["name"] == "smoke-v0" and {a["label"] for a in config["agents"]} == {
        "oracle",
        "random",
        "broken",
    }


def test_the_run_prints_its_ratio_to_the_render_floor_over_every_frame_it_rendered():
    out, _, output = reference_run()
    records = finished_records(out).values()
    frames = sum(1 + sum(g.steps for g in r.goals) for r in records)  # a reset and every step
    line = next(x for x in output.splitlines() if x.startswith("render floor:"))
    floor = re.match(
        r"render floor: (\d+) frames x ([\d.]+) ms / (\d+) workers = ([\d.]+) s; wall ([\d.]+) s = ([\d.]+)x", line
    )
    assert floor and int(floor[1]) == frames and int(floor[3]) == 1, line
    bare_ms, floor_s, wall_s, ratio = (float(floor[i]) for i in (2, 4, 5, 6))
    assert 0 < bare_ms < 1000 and abs(floor_s - frames * bare_ms / 1000) <= 0.05 + 0.01 * floor_s
    assert abs(ratio - wall_s / floor_s) < 0.02 * ratio
    spent = next(x for x in output.splitlines() if x.startswith("the workers' time"))
    shares = dict((name, float(v)) for name, v in re.findall(r"(?:: |, )([^,:]+?) ([\d.]+) %", spent))
    assert set(shares) == {"rendering", "detection", "bookkeeping", "act()", "the rest of the jobs", "outside jobs"}
    assert sum(shares.values()) == pytest.approx(100, abs=0.5) and shares["rendering"] > 10, spent
    for line in (x for x in ResultStore(out).lines() if x["status"] == "ok"):  # parts nested inside the wall time
        timing = line["timing"]
        parts = timing["parts"]
        assert 0 < parts["render_s"] < parts["step_s"] and 0 < parts["act_s"]
        assert parts["step_s"] + parts["act_s"] <= timing["wall_s"]
    assert not any("bare_frame_s" in x for x in ResultStore(out).lines())  # measured, never written


def test_a_rerun_retries_failed_jobs_only(tmp_path):
    out = tmp_path / "run"
    shutil.copytree(reference_run()[0], out)
    summary = run_suite("smoke-v0", resolve_agents("oracle,random") + [BROKEN], out, workers=1)
    assert (summary.total, summary.skipped, summary.ran, summary.failed) == (12, 8, 4, 4)
    lines = ResultStore(out).lines()
    assert Counter(x["status"] for x in lines) == {"ok": SMOKE_JOBS, "error": 8}
    assert len(ResultStore(out).view()) == 12


def test_the_render_floor_prices_each_job_at_the_bare_frame_time_measured_after_it():
    tally = FloorTally()
    assert tally.floor(10.0) is None
    job = {"wall_s": 5.0, "parts": {"render_s": 2.0, "detect_s": 0.5, "step_s": 3.0, "act_s": 1.0}}
    tally.add(100, 0.010, "host:1", job)  # a cheap home
    tally.add(300, 0.030, "host:2", job)  # a dear one, or a minute when the machine was loaded
    tally.add(100, 0.020, "host:1", job)
    floor = tally.floor(20.0)
    assert floor.frames == 500 and floor.workers == 2
    assert abs(floor.bare_frame_s - (1.0 + 9.0 + 2.0) / 500) < 1e-12  # frame-weighted, not 0.02 per job
    assert abs(floor.floor_s - 6.0) < 1e-9 and abs(floor.ratio - 20.0 / 6.0) < 1e-9
    shares = floor.shares()  # of 2 workers x 20 s: three jobs of 5 s, each 2 + 0.5 + 0.5 in steps, 1 in act
    expected = {"rendering": 6, "detection": 1.5, "bookkeeping": 1.5, "act()": 3, "the rest of the jobs": 3}
    assert shares == pytest.approx({**{k: v / 40 for k, v in expected.items()}, "outside jobs": 25 / 40})


def test_run_episode_reproduces_the_suite_runs_record_of_that_agent_and_episode():
    from typer.testing import CliRunner

    from openin_bench.cli import app

    out, _, _ = reference_run()  # smoke-v0, run seed 0
    line = next(x for x in ResultStore(out).view().values() if x["agent_label"] == "random")
    res = CliRunner().invoke(app, ["run", "episode", "smoke-v0", line["episode_id"], "--agent", "random"])
    assert res.exit_code == 0, res.output
    steps = [int(s) for s in re.findall(r", steps (\d+), ", res.output)]
    assert steps == [g["steps"] for g in line["record"]["goals"]]  # random's moves come from the episode seed
