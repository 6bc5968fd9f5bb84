"""Suites over generated homes: the ``homes:`` field, homes by id and their cache, episodes made on
demand into the cache, the skipped-home rule, determinism across processes, and a run end to end."""

from __future__ import annotations

import gzip
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from openin_bench.cli import app
from openin_bench.cli.errors import USER_ERROR_EXIT
from openin_bench.env import episodes, homes
from openin_bench.env.suite import SuiteError, load_suite
from openin_bench.scenes.config import load_generator_config
from openin_bench.scenes.generate import GeneratorParams, HomeGenerationError, generate_from_seed
from openin_bench.scenes.generators import GENERATORS, home_id, parse_home_id
from openin_bench.scenes.io import scene_to_json

TINY = """name: tiny-homes
version: 0
seed: 3
homes: {HOMES}
goals_per_sequence: [1, 1]
camera: {width: 64, height: 48}
max_steps_per_goal: 200
"""
TWO_HOMES = "{generator: default, seeds: 9001-9002, sequences: 1}"


def tiny_suite(directory: Path, homes_field: str = TWO_HOMES) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "tiny-homes.yaml"
    path.write_text(TINY.replace("{HOMES}", homes_field))
    return path


@pytest.fixture(scope="module")
def shared_cache(tmp_path_factory):
    """One cache for the module: the two tiny homes are generated once."""
    return tmp_path_factory.mktemp("cache")


@pytest.fixture
def cache(shared_cache, monkeypatch):
    monkeypatch.setenv("OPENIN_CACHE", str(shared_cache))
    episodes.scene_by_id.cache_clear()
    yield shared_cache
    episodes.scene_by_id.cache_clear()


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENIN_CACHE", str(tmp_path / "cache"))
    episodes.scene_by_id.cache_clear()
    yield tmp_path / "cache"
    episodes.scene_by_id.cache_clear()


# ---------------------------------------------------------------- the homes field


def test_seeds_as_a_range_or_a_list(tmp_path):
    assert load_suite(str(tiny_suite(tmp_path))).homes.seeds == (9001, 9002)
    listed = load_suite(str(tiny_suite(tmp_path, "{seeds: [9005, 9001], sequences: 2}")))
    assert listed.homes.seeds == (9005, 9001) and listed.homes.generator == "default"
    assert listed.homes.scene_ids() == ("gen-default-9005", "gen-default-9001")


@pytest.mark.parametrize(
    "homes_field, needle",
    [
        (
            "{seeds: 9003-9001, sequences: 1}",
            "field homes.seeds: Value error, '9003-9001' is an empty range (9003 > 9001)",
        ),
        ("{seeds: 9001-, sequences: 1}", "field homes.seeds: Value error, '9001-' is not a range a-b"),
        ("{seeds: a-b, sequences: 1}", "field homes.seeds: Value error, 'a-b' is not a range a-b"),
        ("{seeds: [], sequences: 1}", "field homes.seeds: Value error, no seeds (an empty list)"),
        ("{seeds: [1, 1], sequences: 1}", "field homes.seeds: Value error, seed 1 is listed twice"),
        ("{seeds: [-4], sequences: 1}", "field homes.seeds: Value error, seeds must be non-negative integers"),
        (
            "{generator: fancy, seeds: 1-2, sequences: 1}",
            "field homes.generator: Value error, unknown generator 'fancy'",
        ),
        ("{seeds: 1-2, sequences: 0}", "field homes.sequences: Input should be greater than or equal to 1"),
        ("{seeds: 1-2}", "field homes.sequences: Field required"),
    ],
)
def test_a_bad_homes_field_is_one_line_naming_file_and_field(tmp_path, homes_field, needle):
    path = tiny_suite(tmp_path, homes_field)
    res = CliRunner().invoke(app, ["episodes", "generate", str(path)])
    lines = res.output.strip().splitlines()
    assert res.exit_code == USER_ERROR_EXIT and len(lines) == 1, res.output
    assert lines[0].startswith(f"error: {path}: {needle}"), res.output


@pytest.mark.parametrize("extra", ["", "scenes:\n  - {scene: scene_1, sequences: 1}\n"])
def test_exactly_one_of_scenes_and_homes(tmp_path, extra):
    path = tmp_path / "s.yaml"
    body = TINY.replace("homes: {HOMES}\n", "") if not extra else TINY.replace("{HOMES}", TWO_HOMES) + extra
    path.write_text(body)
    with pytest.raises(SuiteError, match=f"^{path}: field \\(top level\\): Value error, give exactly one of scenes"):
        load_suite(str(path))


# ---------------------------------------------------------------- homes by id and their cache


def test_a_home_id_names_its_generator_and_seed(cache):
    assert home_id("default", 9001) == "gen-default-9001" and parse_home_id("gen-default-9001") == ("default", 9001)
    assert parse_home_id("scene_1") is None and parse_home_id("gen-fancy-1") is None
    assert parse_home_id("gen-default-09") is None  # one id per home
    expected = generate_from_seed(load_generator_config().params, 9001, "gen-default-9001")
    assert episodes.scene_by_id("gen-default-9001") == expected
    episodes.scene_by_id.cache_clear()
    assert episodes.scene_by_id("gen-default-9001") == expected  # read back from the cache file
    (path,) = (cache / "homes").glob("gen-default-9001-*.json")
    digest, _, text = path.read_text().partition("\n")
    assert text == scene_to_json(expected) and len(digest) == 64


def test_a_damaged_home_cache_entry_is_generated_again_atomically(cache):
    scene = homes.generated_home("gen-default-9002")
    path = homes.home_path("gen-default-9002")
    good = path.read_bytes()
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0x01
    for damaged in (good[: len(good) // 3], bytes(flipped), b""):
        path.write_bytes(damaged)
        with pytest.warns(RuntimeWarning, match=f"{path}: damaged home cache"):
            assert homes.generated_home("gen-default-9002") == scene
        assert path.read_bytes() == good
    assert not [p for p in path.parent.iterdir() if ".tmp" in p.name]  # no temporary file left


def test_the_generator_params_and_version_key_the_caches(cache, tmp_path, monkeypatch):
    suite = load_suite(str(tiny_suite(tmp_path)))
    home, eps = homes.home_path("gen-default-9001"), episodes.episodes_path(suite)
    assert eps.parent == cache / "episodes" and eps.name.startswith("tiny-homes-v0-")
    monkeypatch.setattr(homes, "GENERATOR_VERSION", homes.GENERATOR_VERSION + 1)
    assert homes.home_path("gen-default-9001") != home and episodes.episodes_path(suite) != eps
    monkeypatch.undo()
    looser = load_generator_config().params.model_copy(update={"min_carriers": 7})
    monkeypatch.setitem(GENERATORS, "default", lambda: looser)
    assert homes.home_path("gen-default-9001") != home and episodes.episodes_path(suite) != eps


# ---------------------------------------------------------------- episodes on demand


def test_episodes_are_made_on_first_use_into_the_cache_and_read_after(fresh_cache, tmp_path, capsys):
    path = tiny_suite(tmp_path / "suite")
    suite = load_suite(str(path))
    first = episodes.load_episodes(suite)
    said = capsys.readouterr().err
    assert "suite tiny-homes: generating 2 homes x 1 sequences" in said and "2 episodes (2 goals) in 2 homes" in said
    assert [e.id for e in first] == ["gen-default-9001/00", "gen-default-9002/00"]
    assert sorted(p.name for p in path.parent.iterdir()) == ["tiny-homes.yaml"]  # nothing beside the YAML
    assert episodes.episodes_path(suite).is_file()
    assert episodes.load_episodes(suite) == first and capsys.readouterr().err == ""  # read, not made again
    assert first == episodes.generate_episodes(suite)


def test_a_damaged_episode_cache_is_made_again(cache, tmp_path):
    suite = load_suite(str(tiny_suite(tmp_path)))
    good = episodes.load_episodes(suite)
    path = episodes.episodes_path(suite)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.warns(RuntimeWarning, match="damaged episode cache: .*truncated"):
        assert episodes.load_episodes(suite) == good
    assert path.read_bytes() == data


# ---------------------------------------------------------------- the skipped-home rule


def test_a_home_the_generator_cannot_make_is_skipped_and_not_replaced(cache, tmp_path, monkeypatch):
    both = load_suite(str(tiny_suite(tmp_path / "a")))
    alone = load_suite(str(tiny_suite(tmp_path / "b", "{seeds: [9001], sequences: 1}")))
    real = homes.generate_from_seed

    def failing_9002(params, seed, scene_id):
        if seed == 9002:
            raise HomeGenerationError("no valid home after 30 attempts")
        return real(params, seed, scene_id)

    monkeypatch.setattr(homes, "generate_from_seed", failing_9002)
    homes.home_path("gen-default-9002").unlink(missing_ok=True)
    episodes.scene_by_id.cache_clear()
    made = episodes.generate_suite(both)
    assert [e.scene_id for e in made.episodes] == ["gen-default-9001"]  # no seed beyond the range stands in
    assert made.episodes == episodes.generate_episodes(alone)  # a home's episodes depend on its seed only
    assert made.skipped == (
        (
            9002,
            "gen-default-9002: generator 'default' makes no valid home from seed 9002 "
            "(no valid home after 30 attempts)",
        ),
    )
    assert "1 generated homes skipped (seeds 9002" in episodes.describe(made)
    path = episodes.save_episodes(both, made.episodes, skipped=made.skipped)
    assert json.loads(gzip.decompress(path.read_bytes()))["skipped"] == [list(made.skipped[0])]
    assert episodes.load_suite_episodes(both).skipped == made.skipped


def test_params_no_home_can_satisfy_are_a_skip_then_one_line_when_nothing_is_left(fresh_cache, tmp_path, monkeypatch):
    cramped = GeneratorParams(extent_x=(5.0, 5.5), extent_y=(5.0, 5.5), rooms=(8, 8))  # 8 rooms never fit
    monkeypatch.setitem(GENERATORS, "cramped", lambda: cramped)
    with pytest.raises(homes.HomeUnavailable, match="gen-cramped-4: generator 'cramped' makes no valid home"):
        episodes.scene_by_id("gen-cramped-4")
    suite = load_suite(str(tiny_suite(tmp_path, "{generator: cramped, seeds: 4-5, sequences: 1}")))
    with pytest.raises(SuiteError, match=r"field homes.seeds: none of the 2 homes is usable \(gen-cramped-4: "):
        episodes.load_episodes(suite)


# ---------------------------------------------------------------- determinism across processes


LOAD = "from openin_bench.env.suite import load_suite; from openin_bench.env.episodes import load_episodes; "


def test_the_same_seeds_give_byte_equal_homes_and_episodes_in_fresh_processes_made_once_per_cache(tmp_path):
    """Three fresh processes: one with a cache of its own, two starting at once on another cache
    (they must make it once, without corrupting it). Every cache ends with the same bytes."""
    suite = tiny_suite(tmp_path / "suite")
    caches = [tmp_path / "one", tmp_path / "two", tmp_path / "two"]
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", LOAD + f"print([e.id for e in load_episodes(load_suite({str(suite)!r}))])"],
            env={**os.environ, "OPENIN_CACHE": str(c)},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for c in caches
    ]
    outputs = [p.communicate(timeout=180) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], outputs
    assert {out for out, _ in outputs} == {"['gen-default-9001/00', 'gen-default-9002/00']\n"}
    assert sum(err.count("generating 2 homes") for _, err in outputs[1:]) == 1  # the second waited for the first
    files = [
        {p.relative_to(c): p.read_bytes() for p in sorted(c.rglob("*")) if p.is_file() and not p.name.startswith(".")}
        for c in caches[:2]
    ]
    assert files[0] == files[1]
    assert sorted(str(p.parent) for p in files[0]) == ["episodes", "homes", "homes"]


# ---------------------------------------------------------------- a run end to end


def test_a_tiny_homes_suite_runs_end_to_end_with_a_subset(cache, tmp_path):
    suite, out = tiny_suite(tmp_path / "suite"), tmp_path / "run"
    res = CliRunner().invoke(
        app, ["run", "suite", str(suite), "--agents", "oracle", "--limit", "1", "--pictures", "0", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    assert f"{out}: 1 jobs (limit 1 of the suite's episodes), 0 already finished, 1 ran, 0 failed" in res.output
    lines = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    assert [(x["episode_id"], x["status"]) for x in lines] == [("gen-default-9001/00", "ok")]
    assert all(g["success"] for g in lines[0]["record"]["goals"])  # the oracle finds generated homes' goals
    assert json.loads((out / "config.json").read_text())["subset"] == {"shard": None, "limit": 1}
    refused = CliRunner().invoke(app, ["run", "suite", str(suite), "--agents", "oracle", "--out", str(out)])
    assert refused.exit_code == USER_ERROR_EXIT
    assert (
        refused.output.strip() == f"error: {out}: holds limit 1 of tiny-homes, not the whole suite; use another --out"
    )
    board = CliRunner().invoke(app, ["leaderboard", str(out), "--out", str(tmp_path / "lb.csv")])
    assert "note: these rows are a subset of the suite (limit 1), not the whole suite" in board.output
    assert (tmp_path / "lb.csv").read_text().splitlines()[1].endswith(",limit 1")


def test_scenes_show_takes_a_generated_home_id(cache, tmp_path):
    res = CliRunner().invoke(app, ["scenes", "show", "gen-default-9001", "--out", str(tmp_path / "home.png")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "home.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_cache_that_cannot_be_written_is_one_line(tmp_path, monkeypatch):
    """The cache root passes the preflight (a directory); its episodes entry is a file."""
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / "episodes").write_text("not a directory")
    monkeypatch.setenv("OPENIN_CACHE", str(tmp_path / "cache"))
    res = CliRunner().invoke(app, ["run", "episode", str(tiny_suite(tmp_path)), "gen-default-9001/00"])
    lines = res.output.strip().splitlines()
    assert res.exit_code == USER_ERROR_EXIT and len(lines) == 1, res.output
    assert lines[0].startswith(f"error: {tmp_path / 'cache' / 'episodes'}: cannot hold the episode cache")


def test_every_goal_of_a_generated_home_can_be_reached(cache):
    """homes100-v0's homes 9061 and 9087 each hold a book on a bed whose far side is a pocket: before
    the reachability rule their third sequence ended on it, a goal no agent (the oracle neither)
    could start. Now every goal has a region cell in the largest component, where the start is."""
    from openin_bench.env.goal_state import goal_regions
    from openin_bench.nav.navgrid import NavGrid

    suite = load_suite("homes100-v0")
    suite = suite.model_copy(update={"homes": suite.homes.model_copy(update={"seeds": (9061, 9087)})})
    made = episodes.generate_suite(suite)
    assert len(made.episodes) == 6
    for episode in made.episodes:
        grid = NavGrid.from_scene(episodes.scene_by_id(episode.scene_id))
        main = grid.largest_component()
        for goal in episode.goals:
            assert (goal_regions(goal, episode.objects, grid, suite.success_distance).region & main).any(), goal
