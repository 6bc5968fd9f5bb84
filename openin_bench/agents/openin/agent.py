"""``openin``: the OpenIN agent (paper, Method), running the MDP of ``policy`` over the CRSG.

- ``prepare(survey)``: the CRSG of the survey (``maps.crsg``) and an occupancy map of its
  depth frames, built once per home, camera and noise in a worker process (cached by the
  survey's opaque token and camera).
- Per goal: an image-only goal is described first (text_1, ``describe_image`` on the goal
  image and its detections); the instruction is parsed (target, colour, named carrier);
  O_target is the best SBERT match among the graph's carried objects (``maps.query``'s
  scoring); S_0 = (L_0, CR_0 = O-bar, CT_0 = {O_target}, F_0 = 0).
- Actions are macro actions carried out with the shared nav tools: Explore(cr) drives to the
  nearest view point within r of the carrier's box and faces it; Goto(ct) to one within reach
  of the candidate and faces it; then target determination looks at the objects the carrier
  carries in that frame. Stop comes after the final approach: within reach of the target,
  facing it.
- While moving, every ``observe_every``-th frame (and every look) goes through instance fusion
  and CRSG adaptation (``maps.adaptation``), giving CR_observed and CT_new.

Variants (``baselines/openin-*.yaml``): ``persist_graph=False`` starts every goal from the
initial CRSG (Fig. 5's w/o-update); ``strategy`` "llm" / "random" explore carriers only, in the
language model's or a random order (Table IV's only-carriers_LLM / only-carriers_Random);
``criteria`` drops a component of target determination (Table III).
"""

from __future__ import annotations

import json
import math
from collections import OrderedDict
from dataclasses import replace

import numpy as np

from ...llm import make_language_model
from ...llm.protocol import ParsedInstruction
from ...maps.adaptation import AdaptParams, FrameEvidence, LiveCRSG
from ...maps.crsg import CRSG, crsg_from_survey
from ...maps.inputs import ObservedDetections, ObservedFrame
from ...maps.instances import FusionParams, frame_observations
from ...maps.query import CRSGQueryParams, match_scores, query_text, Query, target_phrases
from ...nav.follower import MOVING, REACHED, PathFollower
from ...nav.mapping import OccupancyMap
from ...nav.pathdist import DistanceField
from ...nav.pointcloud import as_pose
from ...perception.histogram import rgb_histogram
from ...perception.sbert import cosines, get_encoder
from ...vocab import STOP, TURN_LEFT, TURN_RIGHT, TURN_STEP_RAD
from ..base import EpisodeStart
from . import policy
from .determination import COMPONENTS, DeterminationParams, Determiner, Target

STRATEGIES = ("openin", "llm", "random")
REACH_M = 0.8  # view points of a candidate and the final approach: within this of its centre ...
REACH_RETRY_M = 0.95  # ... or, when no navigable point is that close, this (the goal region reaches 1.0 m)
MIN_VIEW_M = 0.35  # a view point keeps at least this from the object's box (the robot's radius 0.18 m + margin)
CENTRAL_VIEW_WEIGHT = 2.0  # Explore's view point: path metres traded per metre off the carrier's centre
MIN_COVERAGE = 0.5  # a carrier is observed (CR_observed) when the frame's points span this share of its box
FACE_TOLERANCE_RAD = math.radians(15)  # facing an object: its bearing within this of the heading
TASK_STEP_LIMIT = 150  # a macro action not done after this many steps is given up
NAMED_CARRIER_SIM = 0.8  # a carrier whose label is this close (SBERT) to the named one is the named kind
SURVEY_MAP_MARGIN_M = 3.0  # the occupancy map reaches this far beyond the survey's poses (walls are nearer)
_GRAPHS: OrderedDict = OrderedDict()  # (survey token, camera, llm config) -> (CRSG, OccupancyMap); per process
_GRAPH_CACHE_SIZE = 4


def survey_occupancy(survey) -> OccupancyMap:
    """An occupancy map from the survey's depth frames, wide enough for the toured home."""
    poses = [as_pose(f.pose) for f in survey.frames]
    xs, ys = [p.x for p in poses], [p.y for p in poses]
    centre = (0.5 * (min(xs) + max(xs)), 0.5 * (min(ys) + max(ys)), 0.0)
    size = max(max(xs) - min(xs), max(ys) - min(ys)) + 2 * SURVEY_MAP_MARGIN_M
    occ = OccupancyMap(survey.camera, np.array(centre), size=size)
    for frame, pose in zip(survey.frames, poses):
        occ.update(np.asarray(frame.depth), pose)
    return occ


class OpenINAgent:
    """The OpenIN agent and its ablations (see the module docstring)."""

    name = "openin"
    privileged = False
    uses_survey = True

    def __init__(
        self,
        strategy: str = "openin",
        persist_graph: bool = True,
        criteria: list | tuple = COMPONENTS,
        sigma_1: float = 0.6,
        r: float = 1.5,
        observe_every: int = 3,
        llm: dict | None = None,
    ):
        """``sigma_1``: the CT_new threshold on SBERT similarity to the target; ``r``: the radius
        within which a carrier counts as observed and from which Explore views it; every
        ``observe_every``-th frame (and every look) updates the occupancy map and the graph (the
        paper's robot "periodically captures RGB and depth images"; 3 keeps the agent's cost
        near the issue's 10 ms per step). All chosen on smoke-v0 (README, "OpenIN parameters")."""
        if strategy not in STRATEGIES:
            raise ValueError(f"strategy must be one of {', '.join(STRATEGIES)}, got {strategy!r}")
        self.strategy = strategy
        self.persist_graph = bool(persist_graph)
        self.determination = DeterminationParams(components=tuple(criteria))
        self.sigma_1 = float(sigma_1)
        self.r = float(r)
        self.observe_every = max(1, int(observe_every))
        self.llm_config = llm
        self.priority = policy.PriorityParams()
        self.adapt_params = AdaptParams()
        self.fusion = FusionParams()
        self._llm = None

    # ---- protocol ------------------------------------------------------------------------------

    def reset(self, start: EpisodeStart) -> None:
        if self._llm is None:
            self._llm = make_language_model(self.llm_config)
            self.encoder = get_encoder()
            self.determiner = Determiner(self._llm, self.encoder, self.determination)
        self.camera = start.camera
        self.rng = start.rng
        self.goal_index = -1
        self.crsg: CRSG | None = None
        self._carrier_scores: dict[tuple, float] = {}

    def prepare(self, survey) -> None:
        key = (survey.token, survey.camera, json.dumps(self.llm_config, sort_keys=True))  # the graph asks the LLM
        if key not in _GRAPHS:
            _GRAPHS[key] = (crsg_from_survey(survey, self._llm, self.encoder), survey_occupancy(survey))
            while len(_GRAPHS) > _GRAPH_CACHE_SIZE:
                _GRAPHS.popitem(last=False)
        self.crsg, base = _GRAPHS[key]
        self.floor_plan = tuple(survey.floor_plan)
        self.occ = base.copy()  # the agent's frames must not write into the cached survey map
        self.follower = PathFollower(self.occ)
        self.graph = LiveCRSG(self.crsg, self.floor_plan, self._llm.is_carrier, self.adapt_params)

    def act(self, observation: dict) -> int:
        if self.crsg is None:
            raise RuntimeError("openin needs prepare(survey) before act")
        pose = as_pose(observation["pose"])
        if int(observation["goal_index"]) != self.goal_index:
            self._start_goal(observation)
        self.steps += 1
        self._evidence = None
        if self.steps % self.observe_every == 0:
            self._observe(observation)
        for _ in range(4):  # a finished or failed macro action hands over to the next at once
            action = self._continue(observation, pose)
            if action is not None:
                return action
        return STOP

    # ---- per goal ------------------------------------------------------------------------------

    def _start_goal(self, observation: dict) -> None:
        self.goal_index = int(observation["goal_index"])
        self.steps = 0
        if not self.persist_graph:
            self.graph = LiveCRSG(self.crsg, self.floor_plan, self._llm.is_carrier, self.adapt_params)
        self.target, self.parsed = self._goal_target(observation)
        self._target_feats = self.encoder.encode(list(self.target.texts))
        o_target = self._o_target()
        self.target_room = None if o_target is None else self.graph.room_of(o_target)
        CT = {} if o_target is None or self.strategy != "openin" else {o_target: self._candidate(o_target)}
        self.state = policy.State(CR=frozenset(self.graph.carriers), CT=CT)
        self.task: policy.Action | None = None
        self.found: tuple[float, float] | None = None
        self.last_decision: dict = {}  # the action being carried out and its view point
        self.last_ratings: dict[int, float] = {}  # P_R of the candidates at the last decision
        self.verdicts: list = []  # (object id, caption, Verdict) of every determination this goal

    def _goal_target(self, observation: dict) -> tuple[Target, ParsedInstruction]:
        text = str(observation.get("instruction") or "").strip()
        has_image = bool(int(observation.get("has_goal_image", 0)))
        histogram = None
        if has_image:
            image = np.asarray(observation["goal_image"])
            dets = ObservedDetections(observation["goal_detection_labels"], observation["goal_detections"])
            text = query_text(Query(text, image, dets), self._llm)
            histogram = rgb_histogram(image, _goal_mask(image, dets), self.fusion.histogram_bins)
            if not histogram.any():
                histogram = None
        parsed = self._llm.parse_instruction(text or "an object")
        phrases = tuple(target_phrases(parsed))
        return Target(phrases, parsed.color, parsed.carrier, histogram), parsed

    def _o_target(self) -> int | None:
        """O_target: the carried object whose T_F best matches the target (with colour agreement)."""
        objects = list(self.graph.objects.values())
        if not objects:
            return None
        feats = np.stack([o.text_feature for o in objects])
        scores = match_scores(feats, objects, self.parsed, self.encoder, CRSGQueryParams().color_weight)
        return objects[int(np.argmax(scores))].id

    def ss(self, object_id: int) -> float:
        """ss: SBERT similarity of a graph object to the target phrases (best phrase), by its T_F
        or by its latest caption, whichever is higher: a re-observed object the survey's views
        called something else (a look-alike) is a candidate when the latest view says it may be
        the target (on smoke-v0 a laptop fused as a book was otherwise never checked)."""
        o = self.graph.objects[object_id]
        latest = self.encoder.encode([o.last_caption])[0]
        return float(max(cosines(self._target_feats, o.text_feature).max(), cosines(self._target_feats, latest).max()))

    def _candidate(self, object_id: int) -> policy.Candidate:
        o = self.graph.objects[object_id]
        return policy.Candidate(object_id, o.carrier, self.ss(object_id), o.depth, (o.center[0], o.center[1]))

    # ---- observation and adaptation ------------------------------------------------------------

    def _observe(self, observation: dict) -> FrameEvidence:
        """Adapt the graph to this frame and fold CR_observed / CT_new into the state (once per step)."""
        if self._evidence is not None:
            return self._evidence
        self.occ.update(observation["depth"], as_pose(observation["pose"]))  # the survey map, kept current
        frame = ObservedFrame(observation)
        observations = frame_observations(frame, self.steps, self.camera, self.fusion)
        captions = list(dict.fromkeys(o.caption for o in observations))
        features = dict(zip(captions, self.encoder.encode(captions))) if captions else {}
        evidence = self.graph.adapt(frame, observations, features, self.camera)
        CR_observed = {
            c
            for c, view in evidence.carriers.items()
            if view.distance <= self.r
            and view.coverage >= MIN_COVERAGE
            and c in self.state.CR
            and all(self.ss(o) <= self.sigma_1 for o in self.graph.carried_by(c))
        }
        CT_new = (
            {}
            if self.strategy != "openin"
            else {
                o: self._candidate(o)
                for o in evidence.seen
                if o in self.graph.objects and o not in self.state.CT and self.ss(o) > self.sigma_1
            }
        )
        state = policy.observe(self.state, CR_observed, CT_new)
        gone = {k for k in state.CT if k not in self.graph.objects}  # removed from the graph: not there
        self.state = replace(state, CT={k: ct for k, ct in state.CT.items() if k not in gone})
        self._evidence = evidence
        return evidence

    # ---- macro actions -------------------------------------------------------------------------

    def _continue(self, observation: dict, pose) -> int | None:
        if self.found is not None:
            return self._final_approach(pose)
        if self.task is None or self._task_obsolete():
            self.task = self._decide(pose)
            if self.task.kind == "stop":
                return STOP
        self.task_steps += 1
        if self.task_steps > TASK_STEP_LIMIT:
            return self._finish_task(FrameEvidence())
        step = self.follower.step(pose, self.view, radius=0.2)
        if step.status == MOVING:
            return step.action
        if step.status != REACHED:
            return self._finish_task(FrameEvidence())  # unreachable: explored as well as it can be
        turn = _turn_towards(pose, self.face)
        if turn is not None:
            return turn
        evidence = self._observe(observation)  # the look
        return self._finish_task(evidence)

    def state_picture(self, observation: dict) -> np.ndarray | None:
        """The CRSG over the floor plan with CR_t, CT_t, the action's target and P_R (``picture``)."""
        from .picture import draw_openin

        return draw_openin(self, observation["pose"])

    def _task_obsolete(self) -> bool:
        t = self.task
        if t.kind == "explore":
            return t.target not in self.state.CR or (self.strategy == "openin" and bool(self.state.CT))
        return t.target not in self.state.CT

    def _decide(self, pose) -> policy.Action:
        """pi(S_t), with a view point for the chosen action; actions without one are dropped."""
        field = DistanceField(self.occ, (pose.x, pose.y))
        robot_room = self.graph.room_of_point(pose.x, pose.y)
        self.last_ratings = {k: self._rating(ct, field, robot_room) for k, ct in self.state.CT.items()}
        for _ in range(len(self.state.CR) + len(self.state.CT) + 1):
            action = policy.pi(
                self.state, lambda ct: self.last_ratings.get(ct.id, 0.0), lambda CR: self._choose_carrier(CR, field)
            )
            if action.kind == "stop":
                return action
            if action.kind == "explore":
                inst = self.graph.carriers[action.target]
                view = field.view_point(inst.box_min, inst.box_max, MIN_VIEW_M, self.r, CENTRAL_VIEW_WEIGHT)
                face = inst.center
            else:
                o = self.graph.objects[action.target]
                view = field.view_point(o.box_min, o.box_max, MIN_VIEW_M, REACH_M) or field.view_point(
                    o.box_min, o.box_max, MIN_VIEW_M, REACH_RETRY_M
                )
                face = o.center
            if view is not None:
                self.view, self.face, self.task_steps = view, (face[0], face[1]), 0
                self.task_carrier = action.target if action.kind == "explore" else self.state.CT[action.target].carrier
                self.last_decision = {"action": action, "view": view}
                return action
            self.state = self._drop(action)
        return policy.STOP

    def _rating(self, ct: policy.Candidate, field: DistanceField, robot_room: str | None) -> float:
        """P_R(ct) with d its path distance and omega_r from the robot's room (the issue's
        reading of "the two objects belong to the same room")."""
        d = field.at(*ct.xy)
        d = d if math.isfinite(d) else 1e3
        same_room = robot_room is not None and self.graph.room_of(ct.id) == robot_room
        return policy.priority_rating(ct.ss, d, ct.d_tilde, same_room, self.priority)

    def _choose_carrier(self, CR: frozenset[int], field: DistanceField) -> int:
        """The next carrier: the language model's most likely (same-room principle in its question;
        the named carrier kind first, as the instruction tells the LLM), ties by path distance;
        or a random one for the ``random`` strategy."""
        ids = sorted(CR)
        if self.strategy == "random":
            return ids[int(self.rng.integers(len(ids)))]
        scores = self._carrier_scores_of(ids)
        return max(ids, key=lambda c: (round(scores[c], 6), -field.at(*self.graph.carriers[c].center[:2]), -c))

    def _carrier_scores_of(self, ids: list[int]) -> dict[int, float]:
        """Per carrier, the language model's likelihood that the target is on it: one
        ``rank_carriers`` question per room and target category, listing that room's carrier
        labels (labels repeat across rooms, so a question's ``room_of`` must be one room's);
        cached per goal target; +1 for the kind of carrier the instruction names."""
        kinds = {c: (self.graph.carrier_label(c), self.graph.room_of(c)) for c in ids}
        context = (self.parsed.categories, self.target_room, self.parsed.carrier)
        missing: dict[str | None, list[str]] = {}
        for label, room in dict.fromkeys(kinds.values()):
            if (context, label, room) not in self._carrier_scores:
                missing.setdefault(room, []).append(label)
        targets = self.parsed.categories or ("object",)
        for room, labels in missing.items():
            room_of = {label: room for label in labels} if room else {}
            if self.target_room:
                room_of.update({t: self.target_room for t in targets})
            best = np.max([self._llm.rank_carriers(t, labels, room_of) for t in targets], axis=0)
            for label, score in zip(labels, best.tolist()):
                named = (
                    bool(self.parsed.carrier)
                    and self.encoder.similarity(self.parsed.carrier, label) >= NAMED_CARRIER_SIM
                )
                self._carrier_scores[(context, label, room)] = float(score) + (1.0 if named else 0.0)
        return {c: self._carrier_scores[(context, *kinds[c])] for c in ids}

    def _drop(self, action: policy.Action) -> policy.State:
        """An action without a view point: its carrier (or candidate) is given up."""
        if action.kind == "explore":
            return policy.after_explore(self.state, action.target)
        return policy.after_goto(self.state, action.target)

    def _finish_task(self, evidence: FrameEvidence) -> None:
        """Target determination over what the task's carrier carries in the look, then the
        transition; returns None so that the next action is chosen in the same step."""
        task, carrier = self.task, self.task_carrier
        self.task = None
        for object_id, (obs, hist) in evidence.seen.items():
            o = self.graph.objects.get(object_id)
            if o is None or o.carrier != carrier:
                continue
            verdict = self.determiner.judge(
                self.target, obs.label, obs.caption, hist, self.graph.carrier_label(carrier)
            )
            self.verdicts.append((object_id, obs.caption, verdict))
            if verdict.is_target:
                self.found = (o.center[0], o.center[1])
                self.state = replace(self.state, F=True)
                return None
        if task.kind == "explore":
            self.state = policy.after_explore(self.state, task.target)
        else:  # ct may have left CT during the look (its carrier observed empty): cr_1 is explored anyway
            state = policy.after_goto(self.state, task.target)
            self.state = replace(state, CR=state.CR - {carrier})
        return None

    def _final_approach(self, pose) -> int:
        """To within reach of the found target, facing it, then Stop."""
        for radius in (REACH_M, REACH_RETRY_M):
            step = self.follower.step(pose, self.found, radius=radius)
            if step.status == MOVING:
                return step.action
            if step.status == REACHED:
                return _turn_towards(pose, self.found) or STOP
        return STOP


def _turn_towards(pose, point) -> int | None:
    error = math.remainder(math.atan2(point[1] - pose.y, point[0] - pose.x) - pose.yaw, 2 * math.pi)
    if abs(error) <= max(FACE_TOLERANCE_RAD, TURN_STEP_RAD / 2):
        return None
    return TURN_LEFT if error > 0 else TURN_RIGHT


def _goal_mask(image: np.ndarray, detections: ObservedDetections) -> np.ndarray | None:
    """The goal object's pixels: the most confident goal detection's mask, else every pixel that
    is not the studio's neutral grey background."""
    if detections.items:
        best = max(range(len(detections.items)), key=lambda k: (detections.items[k].confidence, -k))
        mask = detections.label_image == best
        if mask.any():
            return mask
    return np.abs(image[..., :3].astype(np.int16) - 128).max(axis=2) > 8
