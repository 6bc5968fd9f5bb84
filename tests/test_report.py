"""The HTML report opened in real headless Chromium; the plot command's files."""

import re
import subprocess

from test_runner_fixtures import reference_run
from typer.testing import CliRunner

from openin_bench.cli import app

CHROMIUM = [
    "/usr/bin/chromium",
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def test_report_loads_in_chromium_with_one_row_per_agent(tmp_path):
    run_dir = reference_run()[0]
    out = tmp_path / "site" / "report.html"
    res = CliRunner().invoke(app, ["report", str(run_dir), "--out", str(out)])
    assert res.exit_code == 0, res.output
    dom = subprocess.run(
        [*CHROMIUM, f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom", out.as_uri()],
        capture_output=True,
        text=True,
        timeout=180,
    ).stdout
    table = re.search(r'<table id="leaderboard">.*?<tbody>(.*?)</tbody>', dom, re.S).group(1)
    agents = re.findall(r"<tr><td>([\w-]+)", table)
    assert sorted(agents) == ["broken", "oracle", "random"]
    images = int(re.search(r'data-images="(\d+)"', dom).group(1))
    assert images == 3 + 4 * 3  # three plots, a map per episode for each agent (broken's errored episodes count)
    assert 'data-broken-images="0"' in dom
    assert len(re.findall(r"<div class=\"episode\"", dom)) == 4


def test_plot_command_writes_the_pngs(tmp_path):
    res = CliRunner().invoke(app, ["plot", str(reference_run()[0]), "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    for name in ("spl_by_goal.png", "sr_by_goal.png", "tasks_sr.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
