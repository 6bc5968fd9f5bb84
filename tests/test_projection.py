"""``project``: the whole suite's wall time and interval widths from a part's measured jobs."""

from __future__ import annotations

import json
import math
import re
import shutil

import pytest
from test_runner_fixtures import reference_run
from typer.testing import CliRunner

from openin_bench.cli import app
from openin_bench.results import load
from openin_bench.runner.leaderboard import leaderboard_rows
from openin_bench.runner.projection import project
from openin_bench.runner.store import ResultStore


def _ok_seconds(run_dir) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for line in ResultStore(run_dir).view().values():
        if line["status"] == "ok":
            out.setdefault(line["agent_label"], []).append(line["timing"]["wall_s"])
    return out


def _half_run(tmp_path):
    """A copy of the reference run keeping the jobs of two of its four episodes."""
    part = tmp_path / "part"
    shutil.copytree(reference_run()[0], part)
    keep = {"scene_1/00", "scene_1/01"}
    lines = [line for line in ResultStore(part).lines() if line["episode_id"] in keep]
    (part / "episodes.jsonl").write_text("".join(json.dumps(line) + "\n" for line in lines))
    return part


def test_a_whole_run_projects_its_own_job_time_and_widths():
    run_dir = reference_run()[0]
    p = project(run_dir, leaderboard_rows(load(run_dir)), (1, 2, 1000))
    seconds = _ok_seconds(run_dir)
    total_h = sum(sum(s) for s in seconds.values()) / 3600
    assert p["episodes"] == 4 and {a["agent"] for a in p["agents"]} == set(seconds)
    longest_h = max(max(s) for s in seconds.values()) / 3600
    assert p["wall_h"][1] == pytest.approx(total_h)
    assert total_h / 2 <= p["wall_h"][2] <= total_h / 2 + longest_h  # greedy: within a job of the even split
    assert p["wall_h"][1000] == pytest.approx(longest_h)  # a worker per job: the longest one
    assert p["bound_h"] == {1: pytest.approx(total_h), 2: pytest.approx(total_h / 2), 1000: pytest.approx(longest_h)}
    assert all(p["wall_h"][w] >= p["bound_h"][w] - 1e-12 for w in (1, 2, 1000))
    for a in p["agents"]:
        assert a["SPL_width_whole"] == pytest.approx(a["SPL_width"])  # the whole suite: nothing to shrink


def test_half_the_episodes_project_twice_the_job_time_and_narrower_intervals(tmp_path):
    part = _half_run(tmp_path)
    p = project(part, leaderboard_rows(load(part)))
    for a in p["agents"]:
        measured = _ok_seconds(part)[a["agent"]]
        assert a["jobs"] == len(measured) == 2
        assert a["suite_job_h"] == pytest.approx(sum(measured) / 2 * 4 / 3600)
        if not math.isnan(a["SPL_width"]):
            assert a["SPL_width_whole"] == pytest.approx(a["SPL_width"] * math.sqrt(2 / 4))


def test_bad_worker_counts_are_one_line():
    res = CliRunner().invoke(app, ["project", str(reference_run()[0]), "--workers", "8,x"])
    assert res.exit_code == 2 and "--workers 8,x" in res.output and len(res.output.strip().splitlines()) == 1


def test_the_figure_draws_the_part_against_a_leaderboard(tmp_path):
    run_dir = str(reference_run()[0])
    csv, png = tmp_path / "lb.csv", tmp_path / "widths.png"
    assert CliRunner().invoke(app, ["leaderboard", run_dir, "--out", str(csv)]).exit_code == 0
    res = CliRunner().invoke(app, ["project", run_dir, "--against", str(csv), "--figure", str(png)])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    alone = CliRunner().invoke(app, ["project", run_dir, "--figure", str(tmp_path / "x.png")])
    assert alone.exit_code == 2 and "--figure needs --against" in alone.output
    assert not (tmp_path / "x.png").exists()


def test_against_its_own_leaderboard_a_run_needs_nine_times_its_sequences_for_a_third_of_the_width(tmp_path):
    run_dir = str(reference_run()[0])
    csv = tmp_path / "lb.csv"
    assert CliRunner().invoke(app, ["leaderboard", run_dir, "--out", str(csv)]).exit_code == 0
    res = CliRunner().invoke(app, ["project", run_dir, "--against", str(csv)])
    assert res.exit_code == 0, res.output
    lines = res.output.split("sequences for a third of the width there):\n")[1].strip().splitlines()
    assert len(lines) == len(_ok_seconds(run_dir))  # one per agent
    cells = [c for line in lines for c in line.split(": ", 1)[1].split("; ") if "width of 0" not in c]
    found = [re.search(r" = ([\d.]+), (\d+) sequences$", c) for c in cells]
    assert cells and all(found), cells
    for ratio, needed in (m.groups() for m in found):  # widths from the CSV's rounded bounds: near 1, near 36
        assert float(ratio) == pytest.approx(1, abs=0.02) and int(needed) == pytest.approx(36, abs=2)  # 4 x 3 ** 2


def test_the_report_of_a_part_shows_the_projection_and_a_whole_run_does_not(tmp_path):
    from openin_bench.runner.subset import Subset
    from openin_bench.viz.report import write_report

    part = _half_run(tmp_path)
    config = json.loads((part / "config.json").read_text())
    config["subset"] = Subset(shard=(1, 2)).to_config()
    (part / "config.json").write_text(json.dumps(config))
    page = write_report(part, tmp_path / "part.html", max_episodes=0).read_text()
    assert "The whole suite, projected from this part" in page and "<table id=projection>" in page
    rows = page.split("<table id=projection>")[1].split("</table>")[0]
    assert rows.count("<tr>") == 1 + len(_ok_seconds(part))  # the head and one row per agent
    assert (tmp_path / "part_files" / "projected_intervals.png").read_bytes()[:4] == b"\x89PNG"
    whole = write_report(reference_run()[0], tmp_path / "whole.html", max_episodes=0).read_text()
    assert "projected from this part" not in whole


def test_a_whole_run_reports_its_measured_widths_beside_another_suites(tmp_path):
    from openin_bench.runner.leaderboard import read_csv
    from openin_bench.viz.report import write_report

    run_dir = reference_run()[0]
    csv = tmp_path / "lb.csv"
    assert CliRunner().invoke(app, ["leaderboard", str(run_dir), "--out", str(csv)]).exit_code == 0
    text = CliRunner().invoke(app, ["project", str(run_dir)]).output
    assert "(the whole suite, measured)" in text and " -> " not in text
    page = write_report(run_dir, tmp_path / "whole.html", max_episodes=0, against=read_csv(csv)).read_text()
    table = page.split("<table id=widths>")[1].split("</table>")[0]
    body = table.split("<tbody>")[1]
    assert body.count("<tr>") == len(_ok_seconds(run_dir))  # one row per agent: the reference is this run
    rows = [re.findall(r"<td>([^<]*)</td>", row) for row in body.split("</tr>")[:-1]]
    ratios = [float(row[i]) for row in rows for i in (3, 7) if row[i] != "–"]  # "–": a width of 0 there
    assert ratios and all(r == pytest.approx(1, abs=0.02) for r in ratios)  # this run against its own CSV
    needed = [int(row[i]) for row in rows for i in (4, 8) if row[i] != "–"]  # a third of the width: 4 x 3 ** 2
    assert needed and all(n == pytest.approx(36, abs=2) for n in needed)
    assert (tmp_path / "whole_files" / "intervals_against.png").read_bytes()[:4] == b"\x89PNG"
    part = _half_run(tmp_path)
    assert "(the whole suite, measured)" not in CliRunner().invoke(app, ["project", str(part)]).output


def test_against_a_per_scene_leaderboard_is_one_line_and_writes_no_figure(tmp_path):
    run_dir = str(reference_run()[0])
    csv, png = tmp_path / "by_scene.csv", tmp_path / "widths.png"
    assert CliRunner().invoke(app, ["leaderboard", run_dir, "--by", "scene", "--out", str(csv)]).exit_code == 0
    res = CliRunner().invoke(app, ["project", run_dir, "--against", str(csv), "--figure", str(png)])
    assert res.exit_code == 2 and f"{csv}: per-scene rows only" in res.output
    assert len(res.output.strip().splitlines()) == 1 and not png.exists()


def test_each_agent_gets_its_ms_per_step_from_the_jobs_parts_and_none_from_lines_without_them(tmp_path):
    run_dir = reference_run()[0]
    p = project(run_dir, leaderboard_rows(load(run_dir)))
    lines = [x for x in ResultStore(run_dir).view().values() if x["status"] == "ok"]
    for a in p["agents"]:
        mine = [x for x in lines if x["agent_label"] == a["agent"]]
        steps = sum(g["steps"] for x in mine for g in x["record"]["goals"])
        act_s = sum(x["timing"]["parts"]["act_s"] for x in mine)
        ms = a["ms_per_step"]
        assert ms["rendering"] > 0 and ms["detection"] > 0 and ms["bookkeeping"] > 0
        assert ms["act()"] == pytest.approx(1000 * act_s / steps)
    assert "    ms per step: rendering " in CliRunner().invoke(app, ["project", str(run_dir)]).output
    old = tmp_path / "old"
    shutil.copytree(run_dir, old)
    stripped = [
        {**x, "timing": {k: v for k, v in x["timing"].items() if k != "parts"}} for x in ResultStore(old).lines()
    ]
    (old / "episodes.jsonl").write_text("".join(json.dumps(x) + "\n" for x in stripped))
    assert all(a["ms_per_step"] is None for a in project(old, leaderboard_rows(load(old)))["agents"])
    assert "ms per step" not in CliRunner().invoke(app, ["project", str(old)]).output
