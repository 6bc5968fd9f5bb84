"""The OpenFMNav-like ``ofm`` agent: threshold gating of the semantic grid, memory across goals,
a deterministic success on smoke-v0, fewer mapped cells at higher thresholds, no privileged data."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from openin_bench.agents.base import EpisodeStart
from openin_bench.vocab import ACTIONS
from openin_bench.agents.ofm import OFMAgent
from openin_bench.agents.registry import AgentConfig
from openin_bench.datadirs import shipped_dir
from openin_bench.env.rollout import make_env, run_episode
from openin_bench.llm import make_language_model
from openin_bench.types import CameraConfig

EPISODE = "scene_1/01"  # goal 3 ("Go to a laptop.") succeeds at tau 0.4 with seed 0


def start(camera: CameraConfig, privileged=None) -> EpisodeStart:
    return EpisodeStart(
        episode_token="t",
        num_goals=2,
        camera=camera,
        max_steps_per_goal=500,
        success_distance=1.0,
        rng=np.random.default_rng(0),
        privileged=privileged,
    )


def detection(label: str, confidence: float) -> dict:
    return {
        "caption": f"a red {label}",
        "label": label,
        "confidence": np.array(confidence, np.float32),
        "box": np.zeros(4, np.int32),
    }


def test_detection_below_threshold_never_enters_the_semantic_grid():
    cam = CameraConfig(width=32, height=24)
    depth = np.full((cam.height, cam.width), 2.0, np.float32)
    labels = np.full((cam.height, cam.width), -1, np.int16)
    labels[8:14, 4:10] = 0  # a "mug" at 0.5 (below tau 0.55)
    labels[8:14, 20:26] = 1  # a "cup" at 0.6 (above)
    obs = {
        "depth": depth,
        "pose": np.array([1.0, 2.0, 0.0], np.float32),
        "instruction": "",
        "goal_index": 0,
        "detection_labels": labels,
        "detections": (detection("mug", 0.5), detection("cup", 0.6)),
    }
    agent = OFMAgent(threshold=0.55)
    agent.reset(start(cam))
    agent.act(obs)  # an image-only (empty) instruction: no LLM needed
    assert "mug" not in agent.semantic and not agent.channel("mug").any()
    cup = agent.channel("cup")
    assert cup.any()
    xs, ys = agent.occ.cell_to_world(*np.nonzero(cup))
    assert np.all(np.abs(xs - 3.0) < 0.1)  # 2 m ahead of the robot at x = 1, facing +x
    assert np.all(ys < 2.0)  # right half of the image: the robot's right is -y
    lower = OFMAgent(threshold=0.4)
    lower.reset(start(cam))
    lower.act(obs)
    assert lower.channel("mug").any() and lower.channel("cup").any()


@pytest.fixture(scope="module")
def llm():
    return make_language_model(None)


@pytest.fixture(scope="module")
def env():
    return make_env("smoke-v0")


@pytest.fixture(scope="module")
def run(env, llm):
    """The tau 0.4 agent on one smoke episode, seed 0: record, mapped cells at each goal's first
    step (before it acts) and the observations of the first 40 steps."""
    agent = OFMAgent(threshold=0.4, llm=llm)
    at_goal_start, frames = {}, []
    act = agent.act

    def spy(obs):
        if obs["goal_index"] not in at_goal_start:
            at_goal_start[int(obs["goal_index"])] = agent.mapped_cells()
        if len(frames) < 40:
            frames.append(obs)
        return act(obs)

    agent.act = spy
    record = run_episode(env, agent, env.unwrapped.episodes[EPISODE], seed=0)
    return record, at_goal_start, frames


def test_stops_inside_the_goal_region_for_a_goal(run):
    record, _, _ = run
    assert record.goals[2].success and record.goals[2].stop_called
    assert record.goals[2].steps < 500


def test_semantic_memory_is_kept_across_goals(run):
    record, at_goal_start, _ = run
    assert len(record.goals) == 3
    assert at_goal_start[0] == 0
    assert 0 < at_goal_start[1] <= at_goal_start[2]


def test_higher_threshold_maps_fewer_cells_on_the_same_frames(run, env):
    _, _, frames = run
    cells = {}
    for tau in (0.4, 0.55, 0.7):
        agent = OFMAgent(threshold=tau)
        agent.reset(start(env.unwrapped.camera))
        for obs in frames:
            agent.act({**obs, "instruction": ""})  # the same frames; no LLM
        cells[tau] = agent.mapped_cells()
    assert cells[0.4] > cells[0.7] > 0
    assert cells[0.4] >= cells[0.55] >= cells[0.7]


class Forbidden:
    def __getattr__(self, name):
        raise AssertionError(f"the ofm agent read privileged data ({name})")


def test_never_reads_privileged_data(env, llm):
    agent = OFMAgent(llm=llm)
    assert (agent.name, agent.privileged, agent.uses_survey) == ("ofm", False, False)
    episode = env.unwrapped.episodes["scene_2/00"]
    obs, _ = env.reset(seed=1, options={"episode": episode})
    agent.reset(start(env.unwrapped.camera, privileged=Forbidden()))
    for _ in range(30):
        action = agent.act(obs)
        assert 0 <= action < len(ACTIONS)
        obs, _, terminated, _, _ = env.step(action)
        if terminated:
            break


def test_three_baseline_configs():
    for tau in ("0.4", "0.55", "0.7"):
        data = yaml.safe_load((shipped_dir("baselines") / f"ofm-{tau}.yaml").read_text())
        assert data == {"agent": "ofm", "params": {"threshold": float(tau)}}
        agent = AgentConfig(f"ofm-{tau}", data["agent"], data["params"]).build()
        assert isinstance(agent, OFMAgent) and agent.threshold == float(tau)


# ---------------------------------------------------------------- OpenFMNav's frontier and goal rules

from openin_bench.agents.ofm import AREA_HALF_M, REASK_EVERY, _Channel  # noqa: E402
from openin_bench.llm.protocol import ParsedInstruction  # noqa: E402
from openin_bench.nav.mapping import OccupancyMap  # noqa: E402

ROBOT = (15.0, 15.0, 0.0)  # the map's centre: cell (300, 300), cell (iy, ix) at y = iy * 0.05, x = ix * 0.05


def box_map(rows: tuple[int, int], cols: tuple[int, int]) -> OccupancyMap:
    """An OccupancyMap (600 x 600 cells of 5 cm) whose explored free space is the box of cells
    rows x cols (inclusive), walled all round."""
    occ = OccupancyMap(CameraConfig(32, 24), np.array(ROBOT, np.float32))
    occ.explored[:] = False
    (r0, r1), (c0, c1) = rows, cols
    occ.obstacle[r0 - 1 : r1 + 2, c0 - 1 : c1 + 2] = True
    occ.obstacle[r0 : r1 + 1, c0 : c1 + 1] = False
    occ.explored[r0 - 1 : r1 + 2, c0 - 1 : c1 + 2] = True
    return occ


def open_wall(occ: OccupancyMap, rows, cols) -> None:
    """Wall cells that become unknown (an opening: a frontier along it)."""
    occ.obstacle[rows, cols] = False
    occ.explored[rows, cols] = False


def grid_agent(occ: OccupancyMap, llm, instruction: str = "Find a book.") -> OFMAgent:
    agent = OFMAgent(threshold=0.55, llm=llm)
    agent.reset(start(occ.camera))
    agent.occ = occ
    agent._begin_goal(0, instruction)
    return agent


def put(agent: OFMAgent, label: str, cells, color: str | None = None, times: int = 1) -> None:
    """``times`` detections of ``label`` (caption colour ``color``) hitting the (iy, ix) ``cells``."""
    flat = np.array([iy * agent.occ.shape[1] + ix for iy, ix in cells])
    for _ in range(times):
        agent.semantic.setdefault(label, _Channel()).add(flat, np.ones(len(flat), int), color)


def corridor(agent_llm) -> tuple[OFMAgent, OccupancyMap]:
    """A 6 m corridor (rows 290-309, cols 240-359) open at both ends and through a gap in its
    top wall (cols 294-305): three frontiers, each > 6 m from the others' labels."""
    occ = box_map((290, 309), (240, 359))
    open_wall(occ, slice(290, 310), 239)
    open_wall(occ, slice(290, 310), 360)
    open_wall(occ, 310, slice(294, 306))
    return grid_agent(occ, agent_llm), occ


class CountingLLM:
    """parse_instruction -> "book"; score_frontiers counted, every area 0.5."""

    def __init__(self):
        self.calls = 0

    def parse_instruction(self, text, vocabulary=None):
        return ParsedInstruction("semantic", ("book",))

    def score_frontiers(self, target, areas):
        self.calls += 1
        return [0.5] * len(areas)


def test_offline_frontier_scores_neutral_prior_for_an_empty_area(llm):
    empty, unrelated, likely, has_target = llm.score_frontiers("book", [[], ["toilet"], ["shelf", "toilet"], ["book"]])
    assert empty == pytest.approx(0.5, abs=0.1)
    assert unrelated < empty < likely and has_target == 1.0


def test_empty_area_ranks_between_an_unrelated_label_and_a_likely_carrier(llm):
    agent, occ = corridor(llm)
    pose = np.array([275 * 0.05, 300 * 0.05, 0.0])
    put(agent, "toilet", [(300, 232), (301, 232)])  # beyond the left end: only its +-3 m box
    put(agent, "shelf", [(300, 368), (301, 368)])  # beyond the right end
    candidates = agent.frontier_candidates(pose)
    assert len(candidates) == 3
    by_side = {
        ("left" if f.centroid[0] < 12.5 else "right" if f.centroid[0] > 17.5 else "gap"): k
        for k, (f, _) in enumerate(candidates)
    }
    areas = [agent.labels_in_area(f) for f, _ in candidates]
    assert areas[by_side["left"]] == {"toilet"} and areas[by_side["right"]] == {"shelf"} and not areas[by_side["gap"]]
    scores = agent.score_candidates([f for f, _ in candidates])
    assert scores[by_side["gap"]] == pytest.approx(0.5, abs=0.1)
    assert scores[by_side["left"]] < scores[by_side["gap"]] < scores[by_side["right"]]
    assert agent._frontier_target(pose) == candidates[by_side["right"]][1]
    assert AREA_HALF_M == 3.0


def test_top_four_frontiers_by_size_within_half_to_five_metres():
    occ = box_map((240, 370), (240, 360))  # walls 3-3.5 m from the robot at (300, 300)
    for c0, width in ((245, 6), (262, 10), (282, 14), (306, 18), (334, 22)):  # gaps in the top wall
        open_wall(occ, 371, slice(c0, c0 + width))
    # a 2 m wide corridor off the right wall, open 5.75 m away: the largest frontier, out of range
    occ.obstacle[279:322, 361:421] = True
    occ.obstacle[280:321, 361:421] = False
    occ.explored[279:322, 361:422] = True
    occ.explored[280:321, 421] = False  # its end faces unknown space
    # an unexplored 6 x 6 patch 0.3 m from the robot: 24 frontier cells, too near
    occ.explored[305:311, 300:306] = False
    occ.obstacle[305:311, 300:306] = False
    agent = grid_agent(occ, CountingLLM())
    sizes = [f.size for f, _ in agent.frontier_candidates(np.array([15.0, 15.0, 0.0]))]
    assert sizes == [22, 18, 14, 10]
    from openin_bench.nav.frontiers import find_frontiers

    all_sizes = sorted((f.size for f in find_frontiers(occ)), reverse=True)
    assert all_sizes[0] > 30 and 24 in all_sizes and 6 in all_sizes  # present: out of range, too small


def test_llm_is_asked_again_every_25_steps():
    counting = CountingLLM()
    agent, _ = corridor(counting)
    pose = np.array([275 * 0.05, 300 * 0.05, 0.0])
    points = set()
    for step in range(1, 76):  # the robot stays put: the chosen frontier is never reached
        agent.steps = step
        points.add(agent._frontier_target(pose))
        assert counting.calls == 1 + (step - 1) // REASK_EVERY
    assert counting.calls == 3 and REASK_EVERY == 25 and None not in points


def test_goal_is_the_largest_target_component_not_the_first_mapped(llm):
    occ = box_map((250, 350), (250, 350))
    agent = grid_agent(occ, CountingLLM(), "Find a book.")
    put(agent, "book", [(260 + i, 260 + j) for i in range(3) for j in range(3)])  # 9 cells, first
    put(agent, "book", [(320 + i, 330 + j) for i in range(6) for j in range(6)])  # 36 cells, later
    first, second = agent.goal_clusters()
    assert first == pytest.approx(occ.cell_to_world(322.5, 332.5), abs=0.01)
    assert second == pytest.approx(occ.cell_to_world(261, 261), abs=0.01)


def test_goal_colour_is_the_majority_of_the_clusters_captions():
    class RedCup(CountingLLM):
        def parse_instruction(self, text, vocabulary=None):
            return ParsedInstruction("instance", ("cup",), "red")

    occ = box_map((250, 350), (250, 350))
    agent = grid_agent(occ, RedCup(), "Find the red cup.")
    distractor = [(260 + i, 260 + j) for i in range(6) for j in range(6)]
    put(agent, "cup", distractor, color="blue", times=5)
    put(agent, "cup", distractor[:10], color="red")  # one confused caption
    assert agent.goal_clusters() == []  # a blue cup, though once called red
    target = [(320 + i, 330 + j) for i in range(3) for j in range(3)]
    put(agent, "cup", target, color="red", times=2)
    put(agent, "cup", target, color="orange")
    assert agent.goal_clusters() == [pytest.approx(occ.cell_to_world(321, 331), abs=0.01)]


def test_goal_clusters_are_kept_until_a_target_gains_a_detection():
    """The cached answer equals a fresh one after every kind of change: a target's detection, another label's,
    a new target channel, a colour, an episode reset."""
    occ = box_map((250, 350), (250, 350))
    agent = grid_agent(occ, CountingLLM(), "Find a book.")

    def fresh():
        return agent._clusters_of([agent.semantic[t] for t in agent.targets if t in agent.semantic])

    assert agent.goal_clusters() == [] == fresh()
    put(agent, "book", [(260 + i, 260 + j) for i in range(3) for j in range(3)])
    first = agent.goal_clusters()
    assert first == fresh() and len(first) == 1
    put(agent, "cup", [(300, 300)])  # not a target: the answer stays
    assert agent.goal_clusters() == first == fresh()
    put(agent, "book", [(320 + i, 330 + j) for i in range(6) for j in range(6)])
    assert agent.goal_clusters() == fresh() and len(agent.goal_clusters()) == 2
    agent.targets = ("book", "magazine")
    put(agent, "magazine", [(280, 280)])
    assert agent.goal_clusters() == fresh() and len(agent.goal_clusters()) == 3
    agent.color = "red"  # no caption colour: no cluster qualifies
    assert agent.goal_clusters() == [] == fresh()
    agent = grid_agent(occ, CountingLLM(), "Find a book.")
    put(agent, "book", [(260, 260)])
    first = agent.goal_clusters()
    agent.reset(start(occ.camera))  # a new episode: the same target and number of detections, another cell
    agent.occ = occ
    agent._begin_goal(0, "Find a book.")
    put(agent, "book", [(300, 300)])
    assert agent.goal_clusters() == fresh() != first
