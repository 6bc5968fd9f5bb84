"""Suite files, materialised episodes, instructions, and the episode CLI."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from openin_bench.env.episodes import episodes_path, generate_episodes, load_episodes, save_episodes
from openin_bench.env.instructions import DEMANDS
from openin_bench.env.suite import SuiteError, load_suite

CLI = [sys.executable, "-m", "openin_bench.cli"]


@pytest.mark.parametrize("suite", ["smoke-v0", "paper-v0"])
def test_committed_episodes_are_what_the_suite_generates(suite, tmp_path):
    config = load_suite(suite)
    fresh = generate_episodes(config)
    assert fresh == load_episodes(config)
    path = save_episodes(config, fresh, tmp_path / "again.json.gz")
    assert path.read_bytes() == episodes_path(config).read_bytes()  # byte-identical, mtime 0


def test_paper_suite_mirrors_table_ii():
    config = load_suite("paper-v0")
    assert [(s.scene, s.sequences) for s in config.scenes] == [
        ("scene_2", 7),
        ("scene_3", 5),
        ("scene_4", 6),
        ("scene_5", 5),
    ]
    episodes = load_episodes(config)
    assert all(4 <= len(e.goals) <= 5 for e in episodes)
    kinds = {g.kind for e in episodes for g in e.goals}
    modalities = {g.modality for e in episodes for g in e.goals}
    assert kinds == {"semantic", "instance", "demand"} and modalities == {"text", "image", "both"}


def test_goal_targets_follow_their_instruction():
    for episode in load_episodes(load_suite("paper-v0")):
        objects = {o.id: o for o in episode.objects}
        for goal in episode.goals:
            targets = [objects[t] for t in goal.target_ids]
            assert targets, goal
            if goal.kind == "semantic":
                assert {o.category for o in targets} == {
                    o.category for o in episode.objects if o.category == targets[0].category
                }
                assert targets[0].category in goal.instruction
            elif goal.kind == "demand":
                assert {o.category for o in targets} <= set(DEMANDS[goal.instruction])
            else:
                assert len({(o.category, o.color) for o in targets}) == 1
                if goal.modality != "image":
                    assert f"{targets[0].color} {targets[0].category}" in goal.instruction
                else:
                    assert goal.instruction == "" and goal.image_target_id in goal.target_ids


def test_sequences_have_same_category_distractors():
    episodes = load_episodes(load_suite("paper-v0"))
    contested = 0
    for episode in episodes:
        for goal in episode.goals:
            if goal.kind == "instance":
                target = next(o for o in episode.objects if o.id == goal.target_ids[0])
                contested += any(o.category == target.category and o.color != target.color for o in episode.objects)
    assert contested >= 20


@pytest.mark.parametrize(
    "text, field",
    [
        ("name: x\nversion: 0\nscenes: [{scene: scene_1, sequences: 1}]\nbogus: 1\n", "field bogus"),
        ("name: x\nversion: 0\nscenes: [{scene: scene_1, sequences: 0}]\n", "field scenes.0.sequences"),
        (
            "name: x\nversion: 0\nscenes: []\ninstruction_mix: {semantic: 1, chat: 1}\n",
            "instruction_mix: unknown key 'chat'",
        ),
        ("name: x\nscenes: []\n", "field version"),
    ],
)
def test_bad_suite_files_give_one_line(tmp_path, text, field):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SuiteError) as err:
        load_suite(str(path))
    assert str(err.value).startswith(str(path)) and field in str(err.value) and "\n" not in str(err.value)


def test_unknown_suite_suggests_close_names():
    with pytest.raises(SuiteError, match="did you mean smoke-v0"):
        load_suite("smoke-v1")


def test_cli_run_episode_prints_goals_and_writes_a_video(tmp_path):
    video = tmp_path / "ep.mp4"
    out = subprocess.run(
        CLI + ["run", "episode", "smoke-v0", "scene_2/00", "--agent", "oracle", "--video", str(video)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr
    lines = [l for l in out.stdout.splitlines() if l.startswith("goal ")]
    assert len(lines) == 3 and all("success" in l for l in lines)
    assert video.stat().st_size > 10_000 and video.read_bytes()[4:8] == b"ftyp"


def test_cli_user_errors_are_one_line_exit_2(tmp_path):
    bad = tmp_path / "scene.json"
    bad.write_text("[]")
    for args, needle in (
        (["run", "episode", "smoke-v1", "x"], "did you mean smoke-v0"),
        (["run", "episode", "smoke-v0", "scene_9/00"], "unknown episode"),
        (["scenes", "show", str(bad), "--out", str(tmp_path / "x.png")], "expected a JSON object"),
        (["run", "episode", "smoke-v0", "scene_1/00", "--agent", "orcale"], "did you mean oracle"),
    ):
        out = subprocess.run(CLI + args, capture_output=True, text=True, timeout=300)
        assert out.returncode == 2, (args, out.stderr)
        assert needle in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_consecutive_goals_are_apart_so_no_goal_is_trivial():
    config = load_suite("paper-v0")
    pairs = apart = 0
    for episode in load_episodes(config):
        pos = {o.id: o.position[:2] for o in episode.objects}
        first = min(math.dist((episode.start.x, episode.start.y), pos[t]) for t in episode.goals[0].target_ids)
        assert first >= config.min_goal_separation
        for a, b in zip(episode.goals, episode.goals[1:]):
            gap = min(math.dist(pos[s], pos[t]) for s in a.target_ids for t in b.target_ids)
            pairs += 1
            apart += gap >= config.min_goal_separation
            assert not set(a.target_ids) & set(b.target_ids)
    assert apart / pairs >= 0.9


def test_semantic_instructions_agree_with_their_noun():
    from openin_bench.env.instructions import indefinite, semantic_goal

    assert indefinite("cup") == ("a cup", "is") and indefinite("apple") == ("an apple", "is")
    assert indefinite("keys") == ("some keys", "are") and indefinite("keys", grammar=1) == ("a keys", "is")
    rng = np.random.default_rng(0)
    texts = {semantic_goal(0, "keys", (), rng).instruction for _ in range(30)}
    assert texts == {"Find some keys.", "Go to some keys.", "Where are some keys?"}
    old = {semantic_goal(0, "keys", (), rng, grammar=1).instruction for _ in range(30)}
    assert old == {"Find a keys.", "Go to a keys.", "Where is a keys?"}


def test_grammar_2_changes_only_the_wording_of_plural_goals():
    """The committed suites pin grammar 1; grammar 2 would reword their plural-noun goals and nothing else."""
    config = load_suite("paper-v0")
    assert config.instruction_grammar == 1 and load_suite("smoke-v0").instruction_grammar == 1
    old, new = generate_episodes(config), generate_episodes(config.model_copy(update={"instruction_grammar": 2}))
    reworded = 0
    for a, b in zip(old, new):
        assert (a.id, a.start, a.objects) == (b.id, b.start, b.objects)
        for g, h in zip(a.goals, b.goals, strict=True):
            assert replace(g, instruction=h.instruction) == h
            if g.instruction != h.instruction:
                reworded += 1
                assert "a keys" in g.instruction and "some keys" in h.instruction
    assert reworded >= 1


def _kind_shares(episodes) -> dict[str, float]:
    goals = [g for e in episodes for g in e.goals]
    return {k: sum(g.kind == k for g in goals) / len(goals) for k in ("semantic", "instance", "demand")}


def test_goal_sampling_2_gives_the_suites_instruction_mix():
    """Sampling 1 (pinned by the committed suites) drew a kind per candidate and kept the best
    separated, which favours single-target instance goals; sampling 2 draws the kind per slot."""
    config = load_suite("paper-v0")
    assert config.goal_sampling == 1 and load_suite("smoke-v0").goal_sampling == 1
    many = config.model_copy(update={"scenes": tuple(s.model_copy(update={"sequences": 15}) for s in config.scenes)})
    biased = _kind_shares(generate_episodes(many))
    fair = _kind_shares(generate_episodes(many.model_copy(update={"goal_sampling": 2})))
    assert biased["instance"] > config.instruction_mix["instance"] + 0.1  # 60 sequences, ~270 goals
    for kind, share in config.instruction_mix.items():
        assert abs(fair[kind] - share) < 0.07, (kind, fair)
