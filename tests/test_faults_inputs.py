"""Bad inputs and damaged caches, through the command line and the API: each is one line naming
the file and field, exit code ``USER_ERROR_EXIT`` (2, the CLI's user-error code), and nothing already
written changes."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from test_llm import ChatServer, Reply
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig
from openin_bench.cli import app
from openin_bench.cli.errors import USER_ERROR_EXIT
from openin_bench.env import episodes
from openin_bench.datadirs import shipped_dir
from openin_bench.llm import CacheMissError, LLMReplyError, LLMRequestError, make_language_model
from openin_bench.llm.cache import ReplyCache
from openin_bench.llm.openai_backend import OpenAIModel
from openin_bench.runner.preflight import PreflightError
from openin_bench.runner.run import run_suite

SCENES_DIR, TASKS_DIR = shipped_dir("scenes"), shipped_dir("suites")
SMOKE_YAML = TASKS_DIR / "smoke-v0.yaml"
SMOKE_EPISODES = TASKS_DIR / "smoke-v0.json.gz"


def one_line_error(args: list[str], needle: str, exit_code: int = USER_ERROR_EXIT) -> str:
    """Run the CLI in-process; assert the exit code and a single output line containing ``needle``."""
    res = CliRunner().invoke(app, [str(a) for a in args])
    lines = res.output.strip().splitlines()
    assert res.exit_code == exit_code, res.output
    assert len(lines) == 1 and needle in lines[0], res.output
    return lines[0]


def snapshot(path: Path):
    """What is at ``path`` (a file's bytes, a directory's files with their bytes, or None), compared
    before and after a refused command."""
    if path.is_file():
        return path.read_bytes()
    if path.is_dir():
        return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}
    return None


@pytest.fixture
def run_dir(tmp_path) -> Path:
    """A run directory holding a result a refused run must not touch."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "episodes.jsonl").write_text('{"job_id": "earlier", "status": "ok"}\n')
    (out / "config.json").write_text('{"earlier": true}\n')
    return out


@pytest.fixture
def copied_suite(tmp_path):
    """``my.yaml`` + ``my.json.gz``: smoke-v0 and its committed episodes copied, the YAML edited by ``edit``."""

    def make(edit=lambda text: text, episodes_bytes: bytes | None = None) -> Path:
        path = tmp_path / "suite" / "my.yaml"
        path.parent.mkdir(exist_ok=True)
        path.write_text(edit(SMOKE_YAML.read_text()))
        path.with_name("my.json.gz").write_bytes(
            SMOKE_EPISODES.read_bytes() if episodes_bytes is None else episodes_bytes
        )
        return path

    return make


@pytest.fixture
def scenes_dir(tmp_path, monkeypatch):
    """A copy of the committed scenes first on the scenes search path (``edit(id, change)`` changes one)."""
    root = tmp_path / "scenes"
    shutil.copytree(SCENES_DIR, root)
    monkeypatch.setenv("OPENIN_SCENES_DIR", str(root))
    episodes.scene_by_id.cache_clear()

    def edit(scene_id: str, change) -> Path:
        path = root / f"{scene_id}.json"
        data = json.loads(path.read_text())
        change(data)
        path.write_text(json.dumps(data))
        episodes.scene_by_id.cache_clear()
        return path

    yield edit
    episodes.scene_by_id.cache_clear()


# ---------------------------------------------------------------- materialised episodes: fingerprint


def test_a_copied_suite_naming_a_missing_scene_does_not_run_the_committed_episodes(copied_suite, run_dir):
    suite = copied_suite(lambda t: t.replace("scene: scene_2", "scene: scene_9"))
    before = snapshot(run_dir)
    one_line_error(
        ["run", "suite", suite, "--agents", "oracle", "--out", run_dir],
        f"{suite}: field scenes.1.scene: {SCENES_DIR / 'scene_9.json'}: cannot read",
    )
    assert snapshot(run_dir) == before


def test_episodes_made_from_another_suite_file_are_refused(copied_suite, run_dir):
    suite = copied_suite(lambda t: t.replace("seed: 7", "seed: 8"))
    before = snapshot(run_dir)
    one_line_error(
        ["run", "suite", suite, "--agents", "oracle", "--out", run_dir],
        f"{suite.with_name('my.json.gz')} was made from another my.yaml (one of {', '.join(episodes.EPISODE_FIELDS)} "
        f"differs): run `openin-bench episodes generate {suite}`",
    )
    assert snapshot(run_dir) == before


def test_episodes_made_from_another_scene_file_are_refused(scenes_dir, run_dir):
    scenes_dir(
        "scene_1",
        lambda d: d["furniture"][0].update(
            center=[d["furniture"][0]["center"][0] + 0.1, d["furniture"][0]["center"][1]]
        ),
    )
    before, committed = snapshot(run_dir), SMOKE_EPISODES.read_bytes()
    one_line_error(
        ["run", "suite", "smoke-v0", "--agents", "oracle", "--out", run_dir],
        f"{SMOKE_EPISODES} was made from another scene_1.json: run `openin-bench episodes generate smoke-v0`",
    )
    assert snapshot(run_dir) == before and SMOKE_EPISODES.read_bytes() == committed


def test_run_time_fields_need_no_regeneration_and_a_fresh_file_loads(copied_suite, tmp_path):
    suite = copied_suite(lambda t: t.replace("max_steps_per_goal: 500", "max_steps_per_goal: 400"))
    from openin_bench.env.suite import load_suite

    config = load_suite(str(suite))
    assert episodes.load_episodes(config) == episodes.load_episodes(load_suite("smoke-v0"))
    assert episodes.episodes_path(config) == suite.with_name("my.json.gz") and config.ref == str(suite)


@pytest.mark.parametrize(
    "damage, needle",
    [
        (lambda b: b[: len(b) // 2], "unreadable (truncated at"),
        (lambda b: b[:10] + bytes(len(b) - 10), "unreadable (corrupt:"),
        (lambda b: b"not gzip at all", "unreadable (corrupt: Not a gzipped file"),
    ],
)
def test_a_damaged_episodes_file_is_one_line_naming_it(copied_suite, run_dir, damage, needle):
    suite = copied_suite(episodes_bytes=damage(SMOKE_EPISODES.read_bytes()))
    before = snapshot(run_dir)
    line = one_line_error(["run", "suite", suite, "--agents", "oracle", "--out", run_dir], needle)
    assert line.startswith(f"error: {suite.with_name('my.json.gz')}: ") and "episodes generate" in line
    assert snapshot(run_dir) == before


# ---------------------------------------------------------------- suites and scenes that cannot be


@pytest.mark.parametrize(
    "extra, needle",
    [
        ("instruction_mix: {semantic: 0.5, instance: 0.6, demand: 0.3}", "instruction_mix: weights sum to 1.4, not 1"),
        ("modality_mix: {text: 0.6, image: 0.2}", "modality_mix: weights sum to 0.8, not 1"),
        ("modality_mix: {text: 1.2, image: -0.2}", "modality_mix.image: weight -0.2 is negative"),
    ],
)
def test_a_mix_that_is_not_a_distribution_is_one_line(copied_suite, extra, needle):
    suite = copied_suite(lambda t: t + extra + "\n")
    before = snapshot(suite.parent)
    one_line_error(["episodes", "generate", suite], f"{suite}: field (top level): Value error, {needle}")
    assert snapshot(suite.parent) == before


def _first_room_bounds(d, bounds):
    d["rooms"][0]["bounds"] = bounds


@pytest.mark.parametrize(
    "change, needle",
    [
        (
            lambda d: d["furniture"][1].update(size=[0.5, -0.4, 0.8]),
            "field furniture[1].size: [0.5, -0.4, 0.8] must be positive",
        ),
        (
            lambda d: d["objects"][2].update(size=[0.1, 0.0, 0.1]),
            "field objects[2].size: [0.1, 0.0, 0.1] must be positive",
        ),
        (
            lambda d: _first_room_bounds(d, [4.0, 0.0, 1.0, 3.0]),
            "field rooms[0].bounds: [4.0, 0.0, 1.0, 3.0] is inverted",
        ),
        (
            lambda d: _first_room_bounds(d, [0.0, 0.0, 99.0, 3.0]),
            "field rooms[0].bounds: [0.0, 0.0, 99.0, 3.0] lies outside",
        ),
        (lambda d: d.update(wall_height=-2.5), "field wall_height: -2.5 must be positive"),
        (lambda d: d.update(extent=[0, 9.0]), "field extent: [0.0, 9.0] must be positive"),
        (lambda d: d.update(rooms=[]), "field rooms: a scene needs at least one room"),
        (lambda d: d["doors"][0].update(width=0), "field doors[0].width: 0.0 must be positive"),
    ],
)
def test_a_scene_that_cannot_be_is_one_line_naming_file_and_field(tmp_path, change, needle):
    data = json.loads((SCENES_DIR / "scene_1.json").read_text())
    change(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    line = one_line_error(["scenes", "show", path, "--out", tmp_path / "x.png"], needle)
    assert line.startswith(f"error: {path}: ") and not (tmp_path / "x.png").exists()


def test_a_scene_without_a_navigable_cell_is_refused_when_episodes_are_made(scenes_dir, copied_suite):
    def shrink(d):  # one 0.3 m room: the 0.18 m robot footprint fits nowhere
        d.update(
            extent=[0.3, 0.3],
            doors=[],
            walls=[],
            furniture=[],
            objects=[],
            rooms=[{**d["rooms"][0], "bounds": [0.0, 0.0, 0.3, 0.3]}],
        )

    scenes_dir("scene_2", shrink)
    suite = copied_suite()
    before = snapshot(suite.parent)
    one_line_error(["episodes", "generate", suite], "scene_2.json: no navigable cell")
    assert snapshot(suite.parent) == before


# ---------------------------------------------------------------- caches: checked before a run, healed when damaged


def _vlfm_with(llm: dict) -> AgentConfig:
    return AgentConfig("vlfm-llm", "vlfm", {"llm": llm})


def test_openin_cache_naming_a_file_is_one_line_before_the_run(tmp_path, run_dir):
    cache = tmp_path / "cache-file"
    cache.write_text("not a directory")
    before = snapshot(run_dir)
    res = CliRunner().invoke(
        app, ["run", "suite", "smoke-v0", "--agents", "oracle", "--out", str(run_dir)], env={"OPENIN_CACHE": str(cache)}
    )
    assert res.exit_code == USER_ERROR_EXIT
    assert res.output.strip() == f"error: OPENIN_CACHE: {cache} is a file, not a directory"
    assert snapshot(run_dir) == before and cache.read_text() == "not a directory"


@pytest.mark.parametrize(
    "make, llm, needle",
    [
        (
            lambda p: p.mkdir(),
            {"backend": "openai", "model": "m", "api_key_env": None},
            "llm config: cache: {p} is a directory, not a file",
        ),
        (
            lambda p: p.write_text("my notes, not a database"),
            {"backend": "openai", "model": "m", "api_key_env": None},
            "llm config: cache: {p} is not an SQLite database",
        ),
        (lambda p: None, {"backend": "replay", "model": "m"}, "llm config: cache: LLM reply cache not found: {p}"),
        (
            lambda p: None,
            {"backend": "openai", "model": "m", "api_key_env": "OPENIN_TEST_UNSET_KEY"},
            "llm config: api_key_env: $OPENIN_TEST_UNSET_KEY is not set",
        ),
    ],
)
def test_a_language_model_that_would_fail_is_one_line_before_the_run(tmp_path, run_dir, monkeypatch, make, llm, needle):
    monkeypatch.delenv("OPENIN_TEST_UNSET_KEY", raising=False)
    path = tmp_path / "replies.sqlite"
    make(path)
    before = snapshot(run_dir), snapshot(path)
    with pytest.raises(PreflightError) as error:
        run_suite("smoke-v0", [AgentConfig("oracle", "oracle", {}), _vlfm_with({**llm, "cache": str(path)})], run_dir)
    assert str(error.value) == f"agent vlfm-llm: {needle.format(p=path)}" + (
        " (set it, or api_key_env: null for a server that needs no key)" if "api_key_env" in needle else ""
    )
    assert (snapshot(run_dir), snapshot(path)) == before


def test_run_episode_makes_the_same_checks_before_any_work(tmp_path, monkeypatch):
    """``run episode`` refuses what ``run suite`` refuses, before the env is built (one line, exit 2)."""
    cache = tmp_path / "cache-file"
    cache.write_text("not a directory")
    monkeypatch.setenv("OPENIN_CACHE", str(cache))
    one_line_error(
        ["run", "episode", "smoke-v0", "scene_1/00", "--agent", "oracle"],
        f"error: OPENIN_CACHE: {cache} is a file, not a directory",
    )
    monkeypatch.delenv("OPENIN_CACHE")
    monkeypatch.delenv("OPENIN_TEST_UNSET_KEY", raising=False)
    mine = tmp_path / "baselines"
    mine.mkdir()
    (mine / "vlfm-keyed.yaml").write_text(
        "agent: vlfm\nparams:\n  llm: {backend: openai, model: m, api_key_env: OPENIN_TEST_UNSET_KEY}\n"
    )
    monkeypatch.setenv("OPENIN_BASELINES_DIR", str(mine))
    one_line_error(
        ["run", "episode", "smoke-v0", "scene_1/00", "--agent", "vlfm-keyed"],
        "error: agent vlfm-keyed: llm config: api_key_env: $OPENIN_TEST_UNSET_KEY is not set",
    )


def test_a_damaged_survey_cache_entry_is_rebuilt_atomically(tmp_path, monkeypatch):
    from openin_bench.env.survey import cached_survey, load_survey
    from openin_bench.env.world import World
    from openin_bench.perception.detector import DetectorNoise
    from openin_bench.types import CameraConfig

    monkeypatch.setenv("OPENIN_CACHE", str(tmp_path))
    scene, camera, noise = episodes.scene_by_id("scene_1"), CameraConfig(width=64, height=48), DetectorNoise()
    world = World.build(scene, camera)
    first = cached_survey(scene, camera, noise, world=world)
    (path,) = (tmp_path / "survey").glob("*.npz")
    good = path.read_bytes()
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0xFF
    for damaged in (good[: len(good) // 3], bytes(flipped)):  # truncated, one byte flipped
        path.write_bytes(damaged)
        with pytest.warns(RuntimeWarning, match=f"{path}: damaged survey cache"):
            again = cached_survey(scene, camera, noise, world=world)
        assert path.read_bytes() == good  # rebuilt whole: the same frames give the same file
        assert all(
            np.array_equal(a.rgb, b.rgb) and a.detections.items == b.detections.items
            for a, b in zip(first.frames, again.frames)
        ) and len(first.frames) == len(again.frames)
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]  # no temporary file left
    assert len(load_survey(path).frames) == len(first.frames)


def test_a_cached_reply_that_no_longer_parses_is_asked_again_or_reported(tmp_path):
    import sqlite3

    server = ChatServer()
    try:
        cache = ReplyCache(tmp_path / "replies.sqlite")
        model = OpenAIModel("m", cache, base_url=server.url, api_key_env=None, max_attempts=2, sleep=lambda s: None)
        assert model.is_carrier("shelf") == 0.9
        with sqlite3.connect(cache.path) as con:
            con.execute("UPDATE replies SET reply = 'truncated {\"probab'")
        replay = make_language_model({"backend": "replay", "model": "m", "cache": str(cache.path)})
        with pytest.raises(CacheMissError, match="does not parse"):
            replay.is_carrier("shelf")
        server.default = '{"probability": 0.3}'
        assert model.is_carrier("shelf") == 0.3 and len(server.requests) == 2
        assert replay.is_carrier("shelf") == 0.3 and len(cache) == 1  # the row was replaced
    finally:
        server.close()


# ---------------------------------------------------------------- the language-model backend under faults


@pytest.fixture
def chat(tmp_path):
    server = ChatServer()
    sleeps: list[float] = []
    model = OpenAIModel(
        "m",
        ReplyCache(tmp_path / "replies.sqlite"),
        base_url=server.url,
        api_key_env=None,
        timeout_s=20.0,
        max_attempts=3,
        backoff_s=0.25,
        max_backoff_s=0.4,
        sleep=sleeps.append,
    )
    yield server, model, sleeps
    server.close()


def test_a_500_is_retried_with_bounded_backoff(chat):
    server, model, sleeps = chat
    server.queue.extend([Reply(500, "boom"), Reply(502, "bad gateway")])
    assert model.is_carrier("shelf") == 0.9
    assert len(server.requests) == 3 and sleeps == [0.25, 0.4]  # 0.25 * 2 capped at max_backoff_s


def test_a_timeout_is_retried_then_one_error(chat):
    server, model, sleeps = chat
    model.timeout_s, server.default = 0.5, Reply(delay_s=3.0)
    with pytest.raises(LLMRequestError) as error:
        model.is_carrier("shelf")
    assert len(server.requests) == 3 and len(sleeps) == 2
    assert "failed 3 times" in str(error.value) and "timed out" in str(error.value) and "\n" not in str(error.value)


def test_a_slow_reply_within_the_timeout_is_taken_once(chat):
    server, model, sleeps = chat
    server.queue.append(Reply(content='{"probability": 0.7}', delay_s=1.5))  # slow, within timeout_s
    assert model.is_carrier("shelf") == 0.7 and len(server.requests) == 1 and sleeps == []


def test_malformed_json_is_retried_then_one_error(chat):
    server, model, sleeps = chat
    server.queue.extend([Reply(content='{"choices": [', raw=True), Reply(content="<html>busy</html>", raw=True)])
    assert model.is_carrier("shelf") == 0.9 and len(server.requests) == 3
    server.default = Reply(content="{not json at all", raw=True)
    with pytest.raises(LLMReplyError, match="not a chat-completions response.*after 3 attempts"):
        model.is_carrier("table")
    assert len(model.cache) == 1  # only the good reply was stored


def test_a_failing_language_model_ends_its_job_as_an_error_and_the_run_goes_on(tmp_path, copied_suite):
    suite = copied_suite(
        lambda t: t.replace("  - {scene: scene_2, sequences: 2}\n", "").replace(
            "{scene: scene_1, sequences: 2}", "{scene: scene_1, sequences: 1}"
        ),
        episodes_bytes=b"",
    )
    res = CliRunner().invoke(app, ["episodes", "generate", str(suite)])
    assert res.exit_code == 0, res.output
    server = ChatServer()
    server.default = Reply(500, "the model is down")
    try:
        llm = {
            "backend": "openai",
            "model": "m",
            "base_url": server.url,
            "api_key_env": None,
            "cache": str(tmp_path / "replies.sqlite"),
            "max_attempts": 2,
            "backoff_s": 0.0,
        }
        summary = run_suite(str(suite), [_vlfm_with(llm), AgentConfig("oracle", "oracle", {})], tmp_path / "out")
    finally:
        server.close()
    lines = [json.loads(line) for line in (tmp_path / "out" / "episodes.jsonl").read_text().splitlines()]
    by_agent = {line["agent_label"]: line for line in lines}
    errors = [line.get("error", "")[-400:] for line in lines]  # shown if this fails
    assert (summary.total, summary.failed) == (2, 1) and len(lines) == 2, errors
    assert by_agent["oracle"]["status"] == "ok"
    assert by_agent["vlfm-llm"]["status"] == "error"
    assert "LLMRequestError" in by_agent["vlfm-llm"]["error"] and "failed 2 times" in by_agent["vlfm-llm"]["error"]
    assert len(server.requests) % 2 == 0 and server.requests  # every question asked exactly max_attempts times
