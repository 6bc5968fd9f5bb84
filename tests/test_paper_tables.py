"""The paper's Tables II-IV and Fig. 3 / 5 from hand-made runs (viz/paper.py, `openin-bench paper-tables`)."""

import csv
import math
import re
from pathlib import Path

import pytest
from test_runner_fixtures import record, write_run
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig
from openin_bench.cli import app
from openin_bench.runner.results import AgentRun
from openin_bench.viz import paper

TEX = Path(__file__).resolve().parent / "data" / "openin_paper_tables.tex"  # the paper's Tables II-IV, verbatim
T, F = True, False
PNG = b"\x89PNG\r\n\x1a\n"


def run(label: str, *records, privileged: bool = False) -> AgentRun:
    return AgentRun("paper-v0", 1, label, f"hash-{label}", privileged, list(records))


def rec(episode_id: str, outcomes, **kw):
    return record(episode_id, list(outcomes), **kw)


def table_ii_runs() -> list[AgentRun]:
    return [
        run("openin", rec("scene_2/00", [T, T, T]), rec("scene_2/01", [F, T, T, T]), rec("scene_3/00", [T, F])),
        run("oracle", rec("scene_2/00", [T, T, T]), privileged=True),  # not a Table II method
        run("vlfm", rec("scene_2/00", [T, F, T]), rec("scene_2/01", [T, T, F, T]), rec("scene_3/00", [F, F])),
        run("ofm-0.55", rec("scene_2/00", [F, F, F]), rec("scene_2/01", [T, F, F, F])),
    ]


def cells(rows, **where):
    return {r["agent"]: r for r in rows if all(r[k] == v for k, v in where.items())}


# ---------------------------------------------------------------- the paper's numbers


def _tex() -> str:
    return TEX.read_text()


def _table_ii_tex() -> list[list[tuple[float, str | None]]]:
    """Table II's 10 body rows (SR i=1..5, Tasks_SR i=1..5): 20 (value, colour) cells each, scenes 2-5."""
    body = _tex().split(r"\label{exp-2}")[1].split(r"\end{tabular}")[0]
    rows = []
    for chunk in body.split(r"\\"):
        if not re.search(r"\\textbf\{\d\} &", chunk):
            continue
        row = []
        for field in chunk.split("&")[-20:]:
            m = re.search(r"\\cellcolor\{(\w+)\}\{([\d.]+)\}", field)
            row.append((float(m.group(2)), m.group(1)) if m else (float(field.strip()), None))
        rows.append(row)
    assert len(rows) == 10
    return rows


def test_paper_constants_match_the_tex():
    rows = _table_ii_tex()
    for m, metric in enumerate(("SR", "Tasks_SR")):
        for i in range(5):
            printed = [v for v, _ in rows[5 * m + i]]
            ours = [v for scene in (2, 3, 4, 5) for v in paper.PAPER_TABLE_II[metric][scene][i]]
            assert ours == printed, (metric, i + 1)
    text = _tex()
    body = text.split(r"\label{goal-criteria-ablation}")[1].split(r"\bottomrule")[0].split(r"\midrule")[1]
    for line in body.strip().splitlines():
        numbers = [float(x) for x in re.findall(r"\d+(?:\.\d+)?", line.replace(r"\textbf", ""))]
        i, values = int(numbers[0]), numbers[1:]
        expected = [v for a in paper.TABLE_III_AGENTS for v in paper.PAPER_TABLE_III[i][a]]
        assert values == expected, i
    spl = re.search(r"SPL &(.*?)\\\\", text.split(r"\label{nav-strategy-ablation}")[1]).group(1)
    assert [float(x) for x in re.findall(r"\d\.\d+", spl)] == [paper.PAPER_TABLE_IV[a] for a in paper.TABLE_IV_AGENTS]


def test_ranks_reproduce_the_papers_highlighting():
    colour = {"tableone": 1, "tabletwo": 2}
    for row in _table_ii_tex():
        for s in range(4):
            scene = row[5 * s : 5 * s + 5]
            got = paper.ranks({k: v for k, (v, _) in enumerate(scene)})
            assert got == {k: colour[c] for k, (_, c) in enumerate(scene) if c}, scene


def test_ranks_rules():
    assert paper.ranks({"a": 0.5, "b": 0.5, "c": 0.2, "d": 0.1, "e": 0.0}) == {"a": 1, "b": 1, "c": 2}
    assert paper.ranks({"a": 0.0, "b": 0.0, "c": math.nan}) == {}
    assert paper.ranks({"a": 66.66, "b": 66.74}) == {"a": 1, "b": 1}  # compared as printed (66.7)


# ---------------------------------------------------------------- Table II


def test_table_ii_values_by_hand():
    rows = paper.table_ii(table_ii_runs())
    assert list(dict.fromkeys(r["agent"] for r in rows)) == ["vlfm", "ofm-0.55", "openin"]  # paper order
    assert list(dict.fromkeys(r["scene"] for r in rows)) == ["scene_2", "scene_3", "all"]
    expected = {  # scene_2, per agent: SR(1..4), Tasks_SR(1..4) in percent
        "vlfm": ([100, 50, 50, 100], [100, 50, 0, 0]),
        "ofm-0.55": ([50, 0, 0, 0], [50, 0, 0, 0]),
        "openin": ([50, 100, 100, 100], [50, 50, 50, 0]),
    }
    for agent, (sr, tasks) in expected.items():
        for i in range(1, 5):
            assert cells(rows, scene="scene_2", metric="SR", index=i)[agent]["ours_pct"] == pytest.approx(sr[i - 1])
            assert cells(rows, scene="scene_2", metric="Tasks_SR", index=i)[agent]["ours_pct"] == pytest.approx(
                tasks[i - 1]
            )
    s3 = cells(rows, scene="scene_3", metric="SR", index=2)
    assert set(s3) == {"vlfm", "openin"} and s3["openin"]["ours_pct"] == 0.0  # ofm-0.55 never ran scene_3
    pooled = cells(rows, scene="all", metric="Tasks_SR", index=1)
    assert pooled["openin"]["ours_pct"] == pytest.approx(200 / 3) and pooled["vlfm"]["ours_pct"] == pytest.approx(
        200 / 3
    )
    four = cells(rows, scene="scene_2", metric="SR", index=4)
    assert {a: r["sequences"] for a, r in four.items()} == {"vlfm": 1, "ofm-0.55": 1, "openin": 1}
    first = cells(rows, scene="scene_2", metric="SR", index=1)
    assert first["openin"]["paper_pct"] == 85.7 and first["vlfm"]["paper_pct"] == 40.0
    assert cells(rows, scene="scene_2", metric="Tasks_SR", index=2)["openin"]["paper_pct"] == 71.4
    assert all(r["paper_pct"] is None for r in rows if r["scene"] == "all")


def test_table_ii_highlighting_picks_the_right_cells():
    rows = paper.table_ii(table_ii_runs())

    def rank(metric, i):
        return {a: r["rank"] for a, r in cells(rows, scene="scene_2", metric=metric, index=i).items()}

    assert rank("SR", 1) == {"vlfm": 1, "ofm-0.55": 2, "openin": 2}
    assert rank("SR", 2) == {"vlfm": 2, "ofm-0.55": None, "openin": 1}
    assert rank("Tasks_SR", 2) == {"vlfm": 1, "ofm-0.55": None, "openin": 1}
    assert rank("Tasks_SR", 3) == {"vlfm": None, "ofm-0.55": None, "openin": 1}
    assert rank("Tasks_SR", 4) == {"vlfm": None, "ofm-0.55": None, "openin": None}
    page = paper.table_ii_html(rows)
    sr1 = re.search(r"<td class=metric rowspan=4>SR \(%\)</td><td>1</td>(.*?)</tr>", page).group(1)
    classes = re.findall(r"<td class='([^']*)'>", sr1)
    assert classes[:3] == ["first best", "second", "second"]  # scene_2: vlfm, ofm-0.55, openin
    assert "100.0<span class=pv>(40.0)</span>" in sr1 and "<th class=group colspan=3>scene_2 (paper scene 2)" in page
    assert page.count("class='first best'") + page.count("class='best'") == sum(r["rank"] == 1 for r in rows)


def test_missing_agents_are_skipped(tmp_path):
    only_openin = [run("openin", rec("scene_4/00", [T, F])), run("random", rec("scene_4/00", [F, F]))]
    assert {r["agent"] for r in paper.table_ii(only_openin)} == {"openin"}
    assert paper.table_iii(only_openin) == [] and paper.table_iv(only_openin) == []  # nothing to ablate against
    assert paper.fig5(only_openin, tmp_path / "f5.png") is None and not (tmp_path / "f5.png").exists()
    none = [run("random", rec("scene_4/00", [F]))]
    assert paper.table_ii(none) == [] and paper.fig3(none, tmp_path / "f3.png") is None
    empty = [run("vlfm"), run("openin-no-update")]  # labels present but no finished episode
    assert paper.table_ii(empty) == [] and paper.fig5(empty, tmp_path / "f5.png") is None
    res = paper.write_paper_outputs(none, tmp_path / "out")
    assert res.files == {} and set(res.skipped) == {"table_ii", "fig3", "table_iii", "table_iv", "fig5"}
    assert paper.section_html(res) == ""


# ---------------------------------------------------------------- Tables III, IV


def test_table_iii_values_scene_filter_and_intervals():
    runs = [
        run("openin", rec("scene_4/00", [T, T]), rec("scene_4/01", [T, F]), rec("scene_2/00", [F, F])),
        run("openin-no-rgb", rec("scene_4/00", [F, T]), rec("scene_4/01", [T, T]), rec("scene_2/00", [T, T])),
    ]
    everywhere = paper.table_iii(runs)
    assert cells(everywhere, index=1)["openin"]["SR_pct"] == pytest.approx(200 / 3)
    four = paper.table_iii(runs, scenes=["scene_4"])
    assert list(dict.fromkeys(r["agent"] for r in four)) == ["openin-no-rgb", "openin"]
    ours, rgb = cells(four, index=2)["openin"], cells(four, index=2)["openin-no-rgb"]
    assert (ours["SR_pct"], ours["Tasks_SR_pct"], rgb["SR_pct"], rgb["Tasks_SR_pct"]) == (50.0, 50.0, 100.0, 50.0)
    assert (ours["SR_paper_pct"], ours["Tasks_SR_paper_pct"]) == (83.3, 83.3) and rgb["SR_paper_pct"] == 50.0
    overall = cells(four, index="overall")
    assert overall["openin"]["SR_pct"] == 75.0 and overall["openin-no-rgb"]["SR_pct"] == 75.0
    for r in four:
        assert r["SR_lo_pct"] <= r["SR_pct"] <= r["SR_hi_pct"]
    assert overall["openin"]["SR_lo_pct"] < 75.0 < overall["openin"]["SR_hi_pct"]  # a real spread
    assert four[0]["scenes"] == "scene_4" and everywhere[0]["scenes"] == "all"
    assert "scene 4 only" in paper.table_iii_caption(None) and "all scenes" in paper.table_iii_caption(None)
    page = paper.table_iii_html(four)
    assert "<b>100.0</b> / <b>50.0</b>" in page and "overall SR (95 % CI)" in page


def test_table_iv_mean_spl():
    runs = [
        run("openin-strategy-random", rec("scene_2/00", [T, F], path=2.0), rec("scene_2/01", [T, T], path=4.0)),
        run("openin", rec("scene_2/00", [T, T], path=1.0), rec("scene_2/01", [F, T], path=1.0)),
    ]
    rows = paper.table_iv(runs)
    assert [r["agent"] for r in rows] == ["openin-strategy-random", "openin"]
    rnd, ours = rows
    assert rnd["SPL"] == pytest.approx((0.5 + 0 + 0.25 + 0.25) / 4) and rnd["SPL(1)"] == pytest.approx(0.375)
    assert ours["SPL"] == pytest.approx(0.75) and ours["SPL(1)"] == pytest.approx(0.5)
    assert (rnd["SPL_paper"], ours["SPL_paper"]) == (0.205, 0.342)
    for r in rows:
        assert r["SPL_lo"] <= r["SPL"] <= r["SPL_hi"] and r["SPL(1)_lo"] <= r["SPL(1)"] <= r["SPL(1)_hi"]
    assert "<b>0.750</b>" in paper.table_iv_html(rows)


# ---------------------------------------------------------------- figures and the command


def test_figures_are_written(tmp_path):
    runs = table_ii_runs() + [run("openin-no-update", rec("scene_2/00", [T, F, T]), rec("scene_3/00", [F, T]))]
    assert paper.fig3(runs, tmp_path / "fig3.png") == tmp_path / "fig3.png"
    assert (tmp_path / "fig3.png").read_bytes()[:8] == PNG and (tmp_path / "fig3.png").stat().st_size > 10_000
    caption = paper.fig5(runs, tmp_path / "fig5.png")
    assert "min-max" in caption and "2 scenes" in caption
    assert (tmp_path / "fig5.png").read_bytes()[:8] == PNG
    one_scene = [run("openin", rec("scene_2/00", [T, T])), run("openin-no-update", rec("scene_2/00", [F, T]))]
    caption = paper.fig5(one_scene, tmp_path / "fig5b.png")
    assert "bootstrap" in caption and "one scene" in caption and (tmp_path / "fig5b.png").stat().st_size > 0
    assert "bootstrap" in paper.fig5(runs, tmp_path / "fig5c.png", band="bootstrap")


def _run_dir(path: Path) -> Path:
    def cfg(label):
        return AgentConfig(label, "random", {"label": label})  # distinct params: distinct agent hashes

    entries = []
    outcomes = {
        "openin": [T, T, F],
        "vlfm": [F, T, F],
        "openin-no-vlm": [T, F, F],
        "openin-strategy-llm": [T, T, T],
        "openin-no-update": [T, F, T],
        "oracle": [T, T, T],
    }
    for label, out in outcomes.items():
        for eid in ("scene_1/00", "scene_2/00"):
            entries.append((cfg(label), eid, record(eid, out), label == "oracle"))
    return write_run(path, entries)


def test_paper_tables_command_writes_the_files(tmp_path):
    run_dir = _run_dir(tmp_path / "run")
    res = CliRunner().invoke(app, ["paper-tables", str(run_dir), "--out", str(tmp_path / "out"), "--scene", "scene_2"])
    assert res.exit_code == 0, res.output
    out = tmp_path / "out"
    for name in paper.FILES.values():
        assert (out / name).stat().st_size > 0, name
    for name in ("paper_fig3_spl.png", "paper_fig5_update.png"):
        assert (out / name).read_bytes()[:8] == PNG
    with open(out / "paper_table_ii.csv") as f:
        rows = list(csv.DictReader(f))
    assert {r["agent"] for r in rows} == {"vlfm", "openin"}
    sr1 = [r for r in rows if (r["scene"], r["metric"], r["index"], r["agent"]) == ("scene_2", "SR", "1", "openin")]
    assert len(sr1) == 1 and float(sr1[0]["ours_pct"]) == 100.0 and float(sr1[0]["paper_pct"]) == 85.7
    assert sr1[0]["rank"] == "1"
    with open(out / "paper_table_iii.csv") as f:
        assert {r["scenes"] for r in csv.DictReader(f)} == {"scene_2"}
    page = (out / "paper_tables.html").read_text()
    assert "id=paper-table-ii" in page and "src='paper_fig3_spl.png'" in page and "scenes scene_2" in page
    # default: into the run directory
    res = CliRunner().invoke(app, ["paper-tables", str(run_dir)])
    assert res.exit_code == 0, res.output
    assert (run_dir / "paper_table_iv.csv").exists()


def test_command_reports_what_it_skips(tmp_path):
    run_dir = write_run(
        tmp_path / "run", [(AgentConfig("openin", "random", {}), "scene_1/00", record("scene_1/00", [T, F]), False)]
    )
    res = CliRunner().invoke(app, ["paper-tables", str(run_dir), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    assert "skipped table_iv: no finished episodes of openin-strategy-random, openin-strategy-llm" in res.output
    assert (tmp_path / "out" / "paper_table_ii.csv").exists() and not (tmp_path / "out" / "paper_table_iv.csv").exists()
    assert CliRunner().invoke(app, ["paper-tables", str(run_dir), "--band", "wide"]).exit_code == 2


def test_report_has_a_paper_tables_section_only_with_the_agents(tmp_path):
    from openin_bench.viz.report import write_report

    out = write_report(_run_dir(tmp_path / "run"), tmp_path / "site" / "report.html", max_episodes=0)
    page = out.read_text()
    assert "<h2>Paper tables</h2>" in page and "id=paper-table-ii" in page and "id=paper-table-iv" in page
    for src in re.findall(r"src='(report_files/paper/[^']+)'", page):
        assert (out.parent / src).stat().st_size > 0
    assert len(re.findall(r"src='report_files/paper/", page)) == 2
    plain = write_run(
        tmp_path / "plain", [(AgentConfig("oracle", "oracle", {}), "scene_1/00", record("scene_1/00", [T]), True)]
    )
    assert "Paper tables" not in write_report(plain, tmp_path / "p" / "report.html", max_episodes=0).read_text()
