"""The OpenIN agent's pure parts (issue 8): f(d~) and P_R, the policy pi and its transitions,
the agent's CT_new threshold, the heading half-plane, target determination with a fake
language model and encoder, and CRSG adaptation (LiveCRSG) on hand-made instances with
frames from the synthetic box renderer. No SAPIEN, no SBERT, no LLM."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from openin_bench.agents.openin.agent import OpenINAgent
from openin_bench.agents.openin.determination import DeterminationParams, Determiner, Target
from openin_bench.agents.openin.policy import (
    STOP,
    Action,
    Candidate,
    PriorityParams,
    State,
    after_explore,
    after_goto,
    ct_star,
    f,
    observe,
    pi,
    priority_rating,
)
from openin_bench.maps.adaptation import AdaptParams, FrameEvidence, LiveCRSG, in_heading_half_plane
from openin_bench.maps.crsg import CRSG, h
from openin_bench.maps.instances import Instance, Observation, frame_observations
from openin_bench.perception.sbert import DIM
from openin_bench.types import Pose2D
from synthetic_frames import CAMERA, Box, PlanRoom, render
from synthetic_frames import box_instance, box_points

# ============================================================================ f(d~) and P_R


def test_f_below_at_and_above_d_tilde_1():
    assert f(0.1) == pytest.approx(math.exp(10 * (0.1 - 0.3)), rel=1e-12)
    assert f(0.1) == pytest.approx(math.exp(-2.0), rel=1e-12)
    assert f(0.3) == 1.0
    assert f(2.3) == pytest.approx(math.exp(-0.1 * 2.0), rel=1e-12)
    assert f(0.0) == pytest.approx(math.exp(-3.0), rel=1e-12)  # too close: steep penalty
    assert f(0.2999999) == pytest.approx(1.0, abs=1e-5)  # continuous at d~_1
    assert f(0.2) < f(0.3) > f(0.4)  # the peak is d~_1
    p = PriorityParams(d_tilde_1=0.5, alpha=4.0, beta=1.0)
    assert f(0.25, p) == pytest.approx(math.exp(4.0 * -0.25), rel=1e-12)
    assert f(1.5, p) == pytest.approx(math.exp(-1.0), rel=1e-12)


def test_priority_rating_same_and_other_room():
    # omega_r * omega_1 * ss * f(d~) / (1 + omega_2 * d), worked out by hand
    assert priority_rating(0.9, 2.0, 2.3, True) == pytest.approx(1.0 * 5 * 0.9 * math.exp(-0.2) / 3.0, rel=1e-12)
    assert priority_rating(0.9, 2.0, 2.3, False) == pytest.approx(0.8 * 5 * 0.9 * math.exp(-0.2) / 3.0, rel=1e-12)
    assert priority_rating(0.5, 0.0, 0.1, True) == pytest.approx(1.0 * 5 * 0.5 * math.exp(-2.0) / 1.0, rel=1e-12)
    assert priority_rating(0.6, 1.5, 0.3, False) == pytest.approx(0.8 * 5 * 0.6 * 1.0 / 2.5, rel=1e-12)
    p = PriorityParams(omega_1=2.0, omega_2=2.0, omega_r_other_room=0.5)
    assert priority_rating(0.9, 2.0, 2.3, False, p) == pytest.approx(0.5 * 2 * 0.9 * math.exp(-0.2) / 5.0, rel=1e-12)


# ============================================================================ the policy pi


def cand(i: int, carrier: int, ss: float = 0.8, d_tilde: float = 1.0, xy=(0.0, 0.0)) -> Candidate:
    return Candidate(i, carrier, ss, d_tilde, xy)


def never(*_):
    raise AssertionError("must not be called")


def test_pi_stops_when_found_even_with_carriers_and_candidates():
    state = State(CR=frozenset({1, 2}), CT={10: cand(10, 1)}, F=True)
    assert pi(state, never, never) == STOP == Action("stop")


def test_pi_stops_when_no_carrier_is_left_even_with_candidates():
    state = State(CR=frozenset(), CT={10: cand(10, 1), 11: cand(11, 2)})
    assert pi(state, never, never) == Action("stop", None)


def test_pi_goes_to_the_candidate_with_the_largest_priority_rating():
    CT = {
        10: cand(10, 1, ss=0.9, d_tilde=0.5),
        11: cand(11, 2, ss=0.8, d_tilde=0.5),
        12: cand(12, 3, ss=0.95, d_tilde=0.1),
    }
    d = {10: 2.0, 11: 1.0, 12: 1.0}
    same_room = {10: False, 11: True, 12: True}
    # by hand: 10: 0.8*5*0.9*exp(-0.02)/3 = 1.176; 11: 5*0.8*exp(-0.02)/2 = 1.960; 12: 5*0.95*exp(-2)/2 = 0.321
    assert 5 * 0.8 * math.exp(-0.02) / 2 > 0.8 * 5 * 0.9 * math.exp(-0.02) / 3 > 5 * 0.95 * math.exp(-2.0) / 2
    rating = lambda ct: priority_rating(ct.ss, d[ct.id], ct.d_tilde, same_room[ct.id])  # noqa: E731
    state = State(CR=frozenset({1, 2, 3}), CT=CT)
    assert pi(state, rating, never) == Action("goto", 11)  # not the highest ss: nearer, same room
    assert pi(state, lambda ct: ct.ss, never) == Action("goto", 12)
    # ties: the lower id
    assert pi(state, lambda ct: 1.0, never) == Action("goto", 10)


def test_pi_explores_the_carrier_the_choose_function_returns():
    asked = []

    def choose(CR):
        asked.append(CR)
        return 7

    state = State(CR=frozenset({3, 7, 9}), CT={})
    assert pi(state, never, choose) == Action("explore", 7)
    assert asked == [frozenset({3, 7, 9})]


# ============================================================================ transitions


def start_state() -> State:
    return State(CR=frozenset({1, 2, 3, 4}), CT={10: cand(10, 1), 11: cand(11, 1), 12: cand(12, 2), 13: cand(13, 3)})


def test_ct_star_drops_candidates_of_observed_carriers():
    assert set(ct_star(start_state().CT, {1})) == {12, 13}
    assert set(ct_star(start_state().CT, {2, 3})) == {10, 11}
    assert set(ct_star(start_state().CT, ())) == {10, 11, 12, 13}


def test_observe_admits_new_candidates_only_on_carriers_still_unexplored():
    state = start_state()
    CT_new = {20: cand(20, 4), 21: cand(21, 3), 22: cand(22, 9), 23: cand(23, 2)}
    new = observe(state, {3}, CT_new)
    assert new.CR == frozenset({1, 2, 4})
    assert set(new.CT) == {10, 11, 12, 20, 23}  # 13 and 21 on observed carrier 3, 22 on no carrier of CR
    assert new.F is False
    assert state.CR == frozenset({1, 2, 3, 4}) and set(state.CT) == {10, 11, 12, 13}  # not mutated


def test_after_goto_removes_ct_its_carrier_and_the_observed_carriers():
    state = start_state()
    CT_new = {20: cand(20, 4), 21: cand(21, 3), 22: cand(22, 1)}
    new = after_goto(state, 10, CR_observed={3}, CT_new=CT_new)
    assert new.CR == frozenset({2, 4})  # cr_1 = 1 (carrier of 10) and CR_observed {3}
    assert set(new.CT) == {12, 20}  # 10 itself; 11 and 22 on cr_1; 13 and 21 on observed 3
    assert set(state.CT) == {10, 11, 12, 13}
    # ct not in CT (left it during the look): only CR_observed goes
    other = after_goto(state, 99, CR_observed={2})
    assert other.CR == frozenset({1, 3, 4}) and set(other.CT) == {10, 11, 13}


def test_after_explore_removes_cr_and_the_observed_carriers():
    state = start_state()
    CT_new = {20: cand(20, 4), 21: cand(21, 3), 22: cand(22, 2)}
    new = after_explore(state, 2, CR_observed={3}, CT_new=CT_new)
    assert new.CR == frozenset({1, 4})
    assert set(new.CT) == {10, 11, 20}  # 12, 22 on the explored 2; 13, 21 on observed 3
    assert after_explore(state, 4).CR == frozenset({1, 2, 3}) and set(after_explore(state, 4).CT) == {10, 11, 12, 13}


# ============================================================================ the agent's CT_new threshold


class FakeGraph:
    """What ``OpenINAgent._observe`` reads of a LiveCRSG: adapt, objects, carried_by."""

    def __init__(self, objects: dict, evidence: FrameEvidence):
        self.objects = objects
        self.evidence = evidence

    def adapt(self, frame, observations, features, camera, update=True):
        assert observations == [] and features == {}
        return self.evidence

    def carried_by(self, carrier):
        return [o.id for o in self.objects.values() if o.carrier == carrier]


def unit(*xy: float) -> np.ndarray:
    v = np.zeros(DIM)
    v[: len(xy)] = xy
    return v / np.linalg.norm(v)


def graph_object(i: int, carrier: int, ss: float, depth: float = 1.2, center=(1.0, 2.0, 0.8)):
    """A carried object whose T_F has cosine ``ss`` (float64: exact) to the target feature (1, 0, ...)."""
    return SimpleNamespace(
        id=i,
        carrier=carrier,
        depth=depth,
        center=center,
        text_feature=unit(ss, math.sqrt(1 - ss * ss)),
        last_caption="",
    )


def observe_with(agent: OpenINAgent, objects: dict, carriers: dict, seen: set, CR: set, CT: dict | None = None):
    evidence = FrameEvidence(
        carriers={c: SimpleNamespace(distance=d, coverage=1.0) for c, d in carriers.items()},
        seen={o: (None, None) for o in seen},
    )
    agent.graph = FakeGraph(objects, evidence)
    # no captions in this frame: only the objects' latest captions ("": similar to nothing) are encoded
    agent.encoder = SimpleNamespace(encode=lambda texts: np.zeros((len(texts), DIM)) if set(texts) == {""} else never())
    agent.camera = CAMERA
    agent.occ = SimpleNamespace(update=lambda depth, pose: None)  # the occupancy map is not under test
    agent.steps = 0
    agent._evidence = None
    agent._target_feats = unit(1.0)[None, :]
    agent.state = State(CR=frozenset(CR), CT=dict(CT or {}))
    observation = {
        "pose": (0.0, 0.0, 0.0),
        "rgb": np.zeros((120, 160, 3), np.uint8),
        "depth": np.zeros((120, 160), np.float32),
        "detection_labels": np.full((120, 160), -1, np.int16),
        "detections": [],
    }
    assert agent._observe(observation) is evidence
    return agent.state


def test_agent_ct_new_enters_above_sigma_1_only():
    agent = OpenINAgent(sigma_1=0.6, r=1.5)
    objects = {
        10: graph_object(10, 1, 0.7),
        11: graph_object(11, 1, 0.6),
        12: graph_object(12, 2, 0.5),
        13: graph_object(13, 5, 0.9),
        14: graph_object(14, 4, 0.61),
    }
    state = observe_with(agent, objects, carriers={1: 1.0, 2: 1.0, 4: 2.0}, seen={10, 11, 12, 13, 14}, CR={1, 2, 4})
    # 10 (0.7) and 14 (0.61) are above sigma_1; 11 sits exactly at it; 12 below; 13 on a carrier not in CR_t
    assert agent.ss(11) == 0.6 and agent.ss(14) > 0.6  # exactly at the threshold: not above it
    assert set(state.CT) == {10, 14}
    ct = state.CT[10]
    assert (ct.carrier, ct.d_tilde, ct.xy) == (1, 1.2, (1.0, 2.0)) and ct.ss == pytest.approx(0.7, abs=1e-12)
    # CR_observed: carrier 2 within r carrying nothing above sigma_1; 1 carries 10; 4 is beyond r
    assert state.CR == frozenset({1, 4})


def test_agent_ct_new_uses_the_agents_sigma_1_and_drops_candidates_gone_from_the_graph():
    agent = OpenINAgent(sigma_1=0.75, r=1.5)
    objects = {10: graph_object(10, 1, 0.7), 11: graph_object(11, 1, 0.8)}
    old = {99: cand(99, 1)}  # a candidate the graph has removed meanwhile
    state = observe_with(agent, objects, carriers={1: 3.0}, seen={10, 11}, CR={1, 2}, CT=old)
    assert set(state.CT) == {11}
    assert state.CR == frozenset({1, 2})


# ============================================================================ heading half-plane


def test_heading_half_plane_yaw_0():
    points = np.array([[1.0, 0.0], [2.0, 5.0], [0.0, 1.0], [0.0, -1.0], [-0.01, 3.0], [-1.0, 0.0], [-2.0, -2.0]])
    assert in_heading_half_plane(Pose2D(0.0, 0.0, 0.0), points).tolist() == [
        True,
        True,
        True,
        True,
        False,
        False,
        False,
    ]
    # the robot's own position counts relative to the pose
    shifted = in_heading_half_plane(Pose2D(1.0, 0.0, 0.0), points)
    assert shifted.tolist() == [True, True, False, False, False, False, False]


def test_heading_half_plane_yaw_pi_over_2():
    pose = Pose2D(0.0, 0.0, math.pi / 2)
    points = np.array([[0.0, 1.0], [3.0, 0.5], [1.0, 0.0], [-1.0, 1e-9], [0.0, -1.0], [5.0, -0.1], [-1.0, -1e-9]])
    assert in_heading_half_plane(pose, points).tolist() == [True, True, True, True, False, False, False]
    # (-1, 0) lies exactly at -90 deg of the ideal heading, but float pi/2 is 6e-17 rad short of it:
    # cos(yaw) = 6.1e-17 > 0 puts it a hair behind (correct for the float heading; see the report)
    assert in_heading_half_plane(Pose2D(2.0, -1.0, math.pi / 2), np.array([[2.0, -1.0], [2.5, -0.5]])).tolist() == [
        True,
        True,
    ]


# ============================================================================ target determination


class FakeLLM:
    """same_object only, returning a fixed probability and recording its arguments."""

    def __init__(self, p: float):
        self.p = p
        self.calls = []

    def same_object(self, a, b, hist_a=None, hist_b=None):
        self.calls.append((a, b, hist_a, hist_b))
        return self.p


class FakeEncoder:
    """encode(texts) -> the unit vectors chosen per text; similarity = their dot product."""

    def __init__(self, vectors: dict[str, np.ndarray]):
        self.vectors = vectors
        self.encoded: list[str] = []

    def encode(self, texts):
        self.encoded.extend(texts)
        return np.stack([self.vectors[t] for t in texts]).astype(np.float32)

    def similarity(self, a, b):
        self.encoded.extend([a, b])
        return float(self.vectors[a] @ self.vectors[b])


TEXT_VECTORS = {
    "a red cup": unit(1.0),
    "a blue cup": unit(0.8, 0.6),  # cos 0.8 to "a red cup": below sbert_min 0.85
    "a cup": unit(0.9, 0.0, math.sqrt(1 - 0.81)),  # cos 0.9
    "sofa": unit(0.0, 0.0, 0.0, 1.0),
    "armchair": unit(0.0, 0.0, 0.0, 0.5, math.sqrt(0.75)),  # cos 0.5 to "sofa"
}
HIST = np.array([0.5, 0.5, 0.0, 0.0], np.float32)
HIST_OTHER = np.array([0.0, 0.1, 0.9, 0.0], np.float32)  # cosine 0.05 / sqrt(0.5 * 0.82) = 0.078 to HIST


def determiner(p_same: float, **params) -> Determiner:
    return Determiner(FakeLLM(p_same), FakeEncoder(TEXT_VECTORS), DeterminationParams(**params))


def test_combined_criterion_holds_when_every_component_passes():
    d = determiner(0.9)
    target = Target(("a red cup",), color="red", histogram=HIST)
    v = d.judge(target, "cup", "a red ceramic cup", HIST)
    assert v.is_target
    assert (
        v.sim_sbert == pytest.approx(1.0, abs=1e-6) and v.sim_vlm == 0.9 and v.sim_rgb == pytest.approx(1.0, abs=1e-6)
    )
    assert d.llm.calls == [("a red cup", "a red cup", HIST, HIST)]  # image goal: both histograms


def test_combined_criterion_fails_when_any_one_component_fails():
    target = Target(("a red cup",), color="red", histogram=HIST)
    v = determiner(0.4).judge(target, "cup", "a red ceramic cup", HIST)  # sim_vlm 0.4 < 0.5
    assert not v.is_target and v.sim_vlm == 0.4 and v.sim_sbert == pytest.approx(1.0, abs=1e-6)
    v = determiner(0.9).judge(target, "cup", "a blue ceramic cup", HIST)  # phrase "a blue cup": 0.8 < 0.85
    assert not v.is_target and v.sim_sbert == pytest.approx(0.8, abs=1e-6) and v.sim_rgb == pytest.approx(1.0, abs=1e-6)
    v = determiner(0.9).judge(target, "cup", "a red ceramic cup", HIST_OTHER)  # sim_rgb 0.08 < 0.7
    assert not v.is_target and v.sim_rgb == pytest.approx(0.05 / (math.sqrt(0.5) * math.sqrt(0.82)), abs=1e-6)
    # without the colour in the target the object's colour is left out: "a cup" (0.9 to "a red cup")
    v = determiner(0.9).judge(Target(("a red cup",)), "cup", "a blue ceramic cup", None)
    assert v.is_target and v.sim_sbert == pytest.approx(0.9, abs=1e-6) and v.sim_rgb is None


def test_best_of_several_target_texts():
    d = determiner(0.9)
    v = d.judge(Target(("a blue cup", "a red cup"), color="red"), "cup", "a red ceramic cup", None)
    assert v.sim_sbert == pytest.approx(1.0, abs=1e-6) and v.is_target


def test_without_text_component_no_text_similarity_is_computed():
    d = determiner(0.9, components=("vlm", "rgb"))
    target = Target(("a red cup",), color="red", histogram=HIST)
    v = d.judge(target, "cup", "a blue ceramic cup", HIST)  # would fail sim_sbert
    assert v.is_target and v.sim_sbert is None and v.sim_vlm == 0.9
    assert d.encoder.encoded == []


def test_sim_rgb_applies_only_with_both_histograms():
    d = determiner(0.9)
    for target_hist, obj_hist in ((None, HIST_OTHER), (HIST, None), (None, None)):
        d.llm.calls.clear()
        v = d.judge(Target(("a red cup",), color="red", histogram=target_hist), "cup", "a red ceramic cup", obj_hist)
        assert v.sim_rgb is None and v.is_target  # HIST_OTHER would fail sim_rgb had it applied
        assert d.llm.calls == [("a red cup", "a red cup", None, None)]  # text-to-text comparison
    only_rgb = determiner(0.0, components=("rgb",))
    assert not only_rgb.judge(Target(("a red cup",)), "cup", "a red cup", HIST).is_target  # nothing applies
    assert only_rgb.judge(Target(("a red cup",), histogram=HIST), "cup", "a red cup", HIST).is_target


def test_named_carrier_with_dissimilar_carrier_label_fails_sim_sbert():
    target = Target(("a red cup",), color="red", carrier="sofa")
    v = determiner(0.9).judge(target, "cup", "a red ceramic cup", None, carrier_label="armchair")
    assert not v.is_target and v.sim_sbert == pytest.approx(0.5, abs=1e-6)
    v = determiner(0.9).judge(target, "cup", "a red ceramic cup", None, carrier_label="sofa")
    assert v.is_target and v.sim_sbert == pytest.approx(1.0, abs=1e-6)


def test_unknown_component_is_rejected():
    with pytest.raises(ValueError, match="clip"):
        determiner(0.9, components=("text", "clip"))


# ============================================================================ CRSG adaptation

E_TABLE, E_CUP, E_BOOK, E_OTHER = unit(1.0), unit(0.0, 1.0), unit(0.0, 0.0, 1.0), unit(0.0, 0.0, 0.0, 1.0)
FEATURES = {
    "a brown wooden table": E_TABLE,
    "a red ceramic cup": E_CUP,
    "a blue paper book": E_BOOK,
    "a grey cereal box": E_OTHER,
    "a brown wooden shelf": unit(0.2, 0.0, 0.0, 0.0, math.sqrt(0.96)),
}

TABLE_A = Box((1.0, -0.6, 0.0), (1.8, 0.6, 0.75), "a brown wooden table", "table", (120, 80, 40))
TABLE_B = Box((1.0, 2.0, 0.0), (1.8, 3.0, 0.75), "a brown wooden table", "table", (120, 80, 40))
CUP_ON_A = Box((1.3, -0.06, 0.75), (1.42, 0.06, 0.87), "a red ceramic cup", "cup", (200, 30, 30))
CUP_ON_B = Box((1.34, 2.44, 0.75), (1.46, 2.56, 0.87), "a red ceramic cup", "cup", (200, 30, 30))
BOOK_ON_A = Box((1.3, 0.3, 0.75), (1.5, 0.55, 0.79), "a blue paper book", "book", (30, 30, 200))
LOOK_A, LOOK_B = Pose2D(0.0, 0.0, 0.0), Pose2D(0.0, 2.5, 0.0)  # each sees only its table


def is_carrier(label: str) -> float:
    return 1.0 if label == "table" else 0.0


def instance(i: int, box: Box, feature: np.ndarray) -> Instance:
    return box_instance(i, box.lo, box.hi, box.caption, box.label, feature, n_views=4, mean_depth=1.5)


ONE_MISS = AdaptParams(misses_to_remove=1)


def live_graph(carried=(CUP_ON_A,), params: AdaptParams = AdaptParams()) -> LiveCRSG:
    """Carriers 0 (table A) and 1 (table B); carried objects 2, 3, ... on table A."""
    instances = [instance(0, TABLE_A, E_TABLE), instance(1, TABLE_B, E_TABLE)]
    instances += [instance(2 + k, box, FEATURES[box.caption]) for k, box in enumerate(carried)]
    g = CRSG("hand", tuple(instances), (), (0, 1), tuple((2 + k, 0) for k in range(len(carried))), ())
    for k in range(len(carried)):
        assert h(instances[0], instances[2 + k])  # the survey's own test agrees
    plan = (PlanRoom("dining", "dining room", (0.0, -1.0, 3.0, 1.0)), PlanRoom("hall", "hallway", (0.0, 1.0, 3.0, 4.0)))
    return LiveCRSG(g, plan, is_carrier, params)


def look(pose: Pose2D, boxes: list[Box]):
    """A rendered frame and its observations through the agent's own front end."""
    frame = render(pose, boxes)
    return frame, frame_observations(frame, 0, CAMERA)


def obs(points: np.ndarray, caption: str, label: str, index: int = 0) -> Observation:
    return Observation(0, index, np.asarray(points, np.float32), caption, label, 0.8, 1.5, len(points))


def test_live_graph_starts_from_the_crsg():
    g = live_graph((CUP_ON_A, BOOK_ON_A))
    assert set(g.carriers) == {0, 1} and g.carried_by(0) == [2, 3] and g.carried_by(1) == []
    assert g.room_of(0) == "dining" and g.room_of(1) == "hall" and g.room_of(2) == "dining"
    assert g.carrier_label(1) == "table"


def test_carrier_observation_on_the_carrier_points_matches_that_carrier():
    g = live_graph()
    frame, observations = look(LOOK_A, [TABLE_A, CUP_ON_A])
    assert sorted(o.label for o in observations) == ["cup", "table"]
    ev = g.adapt(frame, observations, FEATURES, CAMERA)
    assert set(ev.carriers) == {0}
    assert ev.carriers[0].distance == pytest.approx(1.0, abs=0.03)  # the table's front face
    assert set(ev.seen) == {2} and ev.added == [] and ev.removed == []  # the recorded cup, kept
    assert g.carried_by(0) == [2] and g.objects[2].captions == (("a red ceramic cup", 5),)


def test_carrier_matching_needs_carrier_label_similar_caption_heading_and_points():
    g = live_graph()
    frame = render(LOOK_A, [TABLE_A])
    top = box_points(TABLE_A.lo, TABLE_A.hi)
    top = top[top[:, 2] > 0.74]  # the table's top face
    assert set(g.adapt(frame, [obs(top, "a brown wooden table", "table")], FEATURES, CAMERA).carriers) == {0}
    # a thin thing lying on the table (points on the carrier's) whose label is no carrier
    assert g.adapt(frame, [obs(top, "a brown wooden table", "rug")], FEATURES, CAMERA).carriers == {}
    # a caption of another kind (SBERT cosine 0.2 < 0.3)
    assert g.adapt(frame, [obs(top, "a brown wooden shelf", "table")], FEATURES, CAMERA).carriers == {}
    # the same points 1 m above the table: neither in its box nor on its points
    assert (
        g.adapt(frame, [obs(top + [0.0, 0.0, 1.0], "a brown wooden table", "table")], FEATURES, CAMERA).carriers == {}
    )
    # the carrier behind the robot is not in O-bar_sub
    behind = Pose2D(2.0, 0.0, 0.0)  # table A's centre (1.4, 0) is behind
    assert g.adapt(render(behind, []), [obs(top, "a brown wooden table", "table")], FEATURES, CAMERA).carriers == {}


def test_small_object_on_the_carrier_top_is_added_as_carried():
    g = live_graph()
    frame, observations = look(LOOK_A, [TABLE_A, CUP_ON_A, BOOK_ON_A])
    ev = g.adapt(frame, observations, FEATURES, CAMERA)
    assert ev.added == [3] and ev.removed == []  # the first free id after the instances 0..2
    assert set(ev.seen) == {2, 3} and set(g.carried_by(0)) == {2, 3}
    book = g.objects[3]
    assert (
        book.carrier == 0
        and book.caption == "a blue paper book"
        and book.misses == 0
        and book.last_caption == "a blue paper book"
    )
    assert book.box_min[2] == pytest.approx(0.75, abs=0.03) and book.center[1] == pytest.approx(0.425, abs=0.05)
    assert np.allclose(book.text_feature, E_BOOK, atol=1e-6)
    assert book.histogram[[0, 8, 16 + 6]] == pytest.approx([1 / 3] * 3, abs=1e-6)  # its mask: all (30, 30, 200)
    # an observation off every carrier (standing on the floor) is no carried object
    g2 = live_graph()
    floor_box = Box((2.0, -1.56, 0.0), (2.12, -1.44, 0.12), "a red ceramic cup", "cup", (200, 30, 30))
    frame, observations = look(LOOK_A, [TABLE_A, CUP_ON_A, floor_box])
    assert sorted(o.label for o in observations) == ["cup", "cup", "table"]
    ev = g2.adapt(frame, observations, FEATURES, CAMERA)
    assert set(ev.carriers) == {0} and ev.added == [] and g2.carried_by(0) == [2]


def test_without_update_the_graph_is_left_unchanged():
    g = live_graph()
    frame, observations = look(LOOK_A, [TABLE_A, BOOK_ON_A])  # cup gone, book new
    ev = g.adapt(frame, observations, FEATURES, CAMERA, update=False)
    assert set(ev.carriers) == {0} and ev.added == [] and ev.removed == [] and ev.seen == {}
    assert g.carried_by(0) == [2] and set(g.objects) == {2}


def test_after_relocating_one_object_and_looking_at_old_and_new_carriers_the_graph_has_moved_it():
    g = live_graph()
    # the cup was moved from table A to table B; the agent looks at A from 1 m, then at B
    frame, observations = look(LOOK_A, [TABLE_A, TABLE_B, CUP_ON_B])
    assert [o.label for o in observations] == ["table"]  # B and the cup are outside this view
    ev = g.adapt(frame, observations, FEATURES, CAMERA)  # one frame without it: kept (misses_to_remove 2)
    assert set(ev.carriers) == {0} and ev.removed == [] and g.objects[2].misses == 1
    ev = g.adapt(frame, observations, FEATURES, CAMERA)  # a second one: removed
    assert set(ev.carriers) == {0} and ev.removed == [2] and ev.added == []
    assert 2 not in g.objects and g.carried_by(0) == []
    frame, observations = look(LOOK_B, [TABLE_A, TABLE_B, CUP_ON_B])
    assert sorted(o.label for o in observations) == ["cup", "table"]
    ev = g.adapt(frame, observations, FEATURES, CAMERA)
    assert set(ev.carriers) == {1} and ev.added == [3] and ev.removed == []
    assert g.carried_by(1) == [3] and g.carried_by(0) == []
    moved = g.objects[3]
    assert moved.caption == "a red ceramic cup" and moved.carrier == 1
    assert 1.33 <= moved.center[0] <= 1.46 and moved.center[1] == pytest.approx(2.50, abs=0.02)  # its seen faces
    assert g.room_of(3) == "hall"


def test_occluded_recorded_object_is_kept():
    g = live_graph()
    # a cereal box put on the table in front of the cup hides it (the cup's pixel shows the box at 1.1 m)
    cereal = Box((1.1, -0.1, 0.75), (1.2, 0.1, 1.0), "a grey cereal box", "box", (90, 90, 90))
    frame, observations = look(LOOK_A, [TABLE_A, cereal])
    ev = g.adapt(frame, observations, FEATURES, CAMERA)
    assert set(ev.carriers) == {0} and ev.added == [3] and ev.removed == []
    assert g.carried_by(0) == [2, 3] and g.objects[3].caption == "a grey cereal box"
    # the same view without the box shows the table top behind where the cup was: removed
    frame, observations = look(LOOK_A, [TABLE_A])
    assert live_graph(params=ONE_MISS).adapt(frame, observations, FEATURES, CAMERA).removed == [2]


def test_a_recorded_object_seen_again_between_misses_is_kept():
    g = live_graph()
    empty, empty_obs = look(LOOK_A, [TABLE_A])
    seen, seen_obs = look(LOOK_A, [TABLE_A, CUP_ON_A])
    for frame, observations in ((empty, empty_obs), (seen, seen_obs), (empty, empty_obs)):
        assert g.adapt(frame, observations, FEATURES, CAMERA).removed == []
    assert g.objects[2].misses == 1


def test_carrier_beyond_update_range_is_not_updated():
    g = live_graph()
    far = Pose2D(-2.5, 0.0, 0.0)  # 3.5 m from table A's front
    frame, observations = look(far, [TABLE_A])
    ev = g.adapt(frame, observations, FEATURES, CAMERA)
    assert set(ev.carriers) == {0} and ev.carriers[0].distance == pytest.approx(3.5, abs=0.05)
    assert ev.removed == [] and g.carried_by(0) == [2]
    # wider ranges (and a smaller visibility floor: the cup covers ~9 px at 3.8 m) remove it from the same frame
    assert live_graph(params=replace(ONE_MISS, update_range_m=5.0, remove_range_m=5.0, min_visible_px=5.0)).adapt(
        frame, observations, FEATURES, CAMERA
    ).removed == [2]


def test_partial_view_guard_keeps_a_recorded_object_far_from_the_carrier_points_seen():
    # the book at the table's +y end; the table's mask in this frame covers only its -y part
    table = box_points(TABLE_A.lo, TABLE_A.hi)
    seen = table[(table[:, 1] < -0.2) & ((table[:, 2] > 0.74) | (table[:, 0] < 1.01))]  # top and front, y < -0.2
    frame = render(LOOK_A, [TABLE_A])  # no book: its centre's pixel shows the table top behind it
    g = live_graph((BOOK_ON_A,))
    ev = g.adapt(frame, [obs(seen, "a brown wooden table", "table")], FEATURES, CAMERA)
    assert set(ev.carriers) == {0} and ev.removed == [] and g.carried_by(0) == [2]
    # in view and unoccluded: a guard wider than its 0.63 m gap to the seen points removes it
    g = live_graph(
        (BOOK_ON_A,), replace(ONE_MISS, guard_m=1.0, min_visible_px=5.0)
    )  # the flat book at grazing view: ~48 px
    ev = g.adapt(frame, [obs(seen, "a brown wooden table", "table")], FEATURES, CAMERA)
    assert ev.removed == [2] and g.carried_by(0) == []
