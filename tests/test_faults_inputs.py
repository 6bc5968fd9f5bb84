"""Bad inputs and damaged caches, through the command line and the API: each is one line naming
the file and field, exit code 2 (the CLI's user-error code), and nothing already written changes."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from openin_bench.cli import app
from openin_bench.env import episodes
from openin_bench.env.suite import SCENES_DIR, TASKS_DIR

SMOKE_YAML = TASKS_DIR / "smoke-v0.yaml"
SMOKE_EPISODES = TASKS_DIR / "smoke-v0.json.gz"


def one_line_error(args: list[str], needle: str, exit_code: int = 2) -> str:
    """Run the CLI in-process; assert the exit code and a single output line containing ``needle``."""
    res = CliRunner().invoke(app, [str(a) for a in args])
    lines = res.output.strip().splitlines()
    assert res.exit_code == exit_code, res.output
    assert len(lines) == 1 and needle in lines[0], res.output
    return lines[0]


def snapshot(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` with its bytes: compared before and after a refused command."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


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
        path.with_name("my.json.gz").write_bytes(SMOKE_EPISODES.read_bytes() if episodes_bytes is None
                                                 else episodes_bytes)
        return path
    return make


@pytest.fixture
def scenes_dir(tmp_path, monkeypatch):
    """A copy of the committed scenes that the episode code reads instead (``edit(id, data)`` changes one)."""
    root = tmp_path / "scenes"
    shutil.copytree(SCENES_DIR, root)
    monkeypatch.setattr(episodes, "SCENES_DIR", root)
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
    one_line_error(["run", "suite", suite, "--agents", "oracle", "--out", run_dir],
                   f"{suite}: field scenes.1.scene: {SCENES_DIR / 'scene_9.json'}: cannot read")
    assert snapshot(run_dir) == before


def test_episodes_made_from_another_suite_file_are_refused(copied_suite, run_dir):
    suite = copied_suite(lambda t: t.replace("seed: 7", "seed: 8"))
    before = snapshot(run_dir)
    one_line_error(["run", "suite", suite, "--agents", "oracle", "--out", run_dir],
                   f"{suite.with_name('my.json.gz')} was made from another my.yaml (seed, scenes, mixes, "
                   f"relocation or goal fields differ): run `openin-bench episodes generate {suite}`")
    assert snapshot(run_dir) == before


def test_episodes_made_from_another_scene_file_are_refused(scenes_dir, run_dir):
    scenes_dir("scene_1", lambda d: d["furniture"][0].update(center=[d["furniture"][0]["center"][0] + 0.1,
                                                                     d["furniture"][0]["center"][1]]))
    before, committed = snapshot(run_dir), SMOKE_EPISODES.read_bytes()
    one_line_error(["run", "suite", "smoke-v0", "--agents", "oracle", "--out", run_dir],
                   f"{SMOKE_EPISODES} was made from another scene_1.json: run `openin-bench episodes generate smoke-v0`")
    assert snapshot(run_dir) == before and SMOKE_EPISODES.read_bytes() == committed


def test_run_time_fields_need_no_regeneration_and_a_fresh_file_loads(copied_suite, tmp_path):
    suite = copied_suite(lambda t: t.replace("max_steps_per_goal: 500", "max_steps_per_goal: 400"))
    from openin_bench.env.suite import load_suite

    config = load_suite(str(suite))
    assert episodes.load_episodes(config) == episodes.load_episodes(load_suite("smoke-v0"))
    assert episodes.episodes_path(config) == suite.with_name("my.json.gz") and config.ref == str(suite)


@pytest.mark.parametrize("damage, needle", [
    (lambda b: b[: len(b) // 2], "unreadable (truncated at"),
    (lambda b: b[:10] + bytes(len(b) - 10), "unreadable (corrupt:"),
    (lambda b: b"not gzip at all", "unreadable (corrupt: Not a gzipped file"),
])
def test_a_damaged_episodes_file_is_one_line_naming_it(copied_suite, run_dir, damage, needle):
    suite = copied_suite(episodes_bytes=damage(SMOKE_EPISODES.read_bytes()))
    before = snapshot(run_dir)
    line = one_line_error(["run", "suite", suite, "--agents", "oracle", "--out", run_dir], needle)
    assert line.startswith(f"error: {suite.with_name('my.json.gz')}: ") and "episodes generate" in line
    assert snapshot(run_dir) == before


# ---------------------------------------------------------------- suites and scenes that cannot be


@pytest.mark.parametrize("extra, needle", [
    ("instruction_mix: {semantic: 0.5, instance: 0.6, demand: 0.3}", "instruction_mix: weights sum to 1.4, not 1"),
    ("modality_mix: {text: 0.6, image: 0.2}", "modality_mix: weights sum to 0.8, not 1"),
    ("modality_mix: {text: 1.2, image: -0.2}", "modality_mix.image: weight -0.2 is negative"),
])
def test_a_mix_that_is_not_a_distribution_is_one_line(copied_suite, extra, needle):
    suite = copied_suite(lambda t: t + extra + "\n")
    before = snapshot(suite.parent)
    one_line_error(["episodes", "generate", suite], f"{suite}: field (top level): Value error, {needle}")
    assert snapshot(suite.parent) == before


def _first_room_bounds(d, bounds):
    d["rooms"][0]["bounds"] = bounds


@pytest.mark.parametrize("change, needle", [
    (lambda d: d["furniture"][1].update(size=[0.5, -0.4, 0.8]), "field furniture[1].size: [0.5, -0.4, 0.8] must be positive"),
    (lambda d: d["objects"][2].update(size=[0.1, 0.0, 0.1]), "field objects[2].size: [0.1, 0.0, 0.1] must be positive"),
    (lambda d: _first_room_bounds(d, [4.0, 0.0, 1.0, 3.0]), "field rooms[0].bounds: [4.0, 0.0, 1.0, 3.0] is inverted"),
    (lambda d: _first_room_bounds(d, [0.0, 0.0, 99.0, 3.0]), "field rooms[0].bounds: [0.0, 0.0, 99.0, 3.0] lies outside"),
    (lambda d: d.update(wall_height=-2.5), "field wall_height: -2.5 must be positive"),
    (lambda d: d.update(extent=[0, 9.0]), "field extent: [0.0, 9.0] must be positive"),
    (lambda d: d.update(rooms=[]), "field rooms: a scene needs at least one room"),
    (lambda d: d["doors"][0].update(width=0), "field doors[0].width: 0.0 must be positive"),
])
def test_a_scene_that_cannot_be_is_one_line_naming_file_and_field(tmp_path, change, needle):
    data = json.loads((SCENES_DIR / "scene_1.json").read_text())
    change(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    line = one_line_error(["scenes", "show", path, "--out", tmp_path / "x.png"], needle)
    assert line.startswith(f"error: {path}: ") and not (tmp_path / "x.png").exists()


def test_a_scene_without_a_navigable_cell_is_refused_when_episodes_are_made(scenes_dir, copied_suite):
    def shrink(d):  # one 0.3 m room: the 0.18 m robot footprint fits nowhere
        d.update(extent=[0.3, 0.3], doors=[], walls=[], furniture=[], objects=[],
                 rooms=[{**d["rooms"][0], "bounds": [0.0, 0.0, 0.3, 0.3]}])
    scenes_dir("scene_2", shrink)
    suite = copied_suite()
    before = snapshot(suite.parent)
    one_line_error(["episodes", "generate", suite], "scene_2.json: no navigable cell")
    assert snapshot(suite.parent) == before
