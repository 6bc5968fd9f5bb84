"""Reference agents: ``oracle`` (privileged shortest paths) and ``random`` (lower bound)."""

from __future__ import annotations

import math

from ..vocab import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT, TURN_STEP_RAD
from .base import EpisodeStart


class OracleAgent:
    """Privileged: follows the fewest-move path of the robot's own action lattice, then stops.

    At each goal it plans on the ground-truth grid (``nav.lattice``: 0.25 m moves along 12
    headings, path-length optimal since turns add no length), turns to each move's heading
    and moves; it stops once inside the goal region.
    """

    name = "oracle"
    privileged = True
    uses_survey = False

    def reset(self, start: EpisodeStart) -> None:
        if start.privileged is None:
            raise ValueError("the oracle agent needs the env's privileged view")
        self.view = start.privileged
        self.goal_index = -1
        self.plan: list[int] = []

    def act(self, observation: dict) -> int:
        if self.view.inside_goal_region():
            return STOP
        if observation["goal_index"] != self.goal_index or not self.plan:
            # a new goal, or the plan ran out a hair outside the region (float rounding at a
            # cell edge): plan again from where the robot stands
            self.goal_index = int(observation["goal_index"])
            self.plan = self.view.plan_moves() or []
            if not self.plan:
                return STOP
        diff = _wrap(self.plan[0] * TURN_STEP_RAD - self.view.pose().yaw)
        if abs(diff) < TURN_STEP_RAD / 2:
            self.plan.pop(0)
            return MOVE_FORWARD
        return TURN_LEFT if diff > 0 else TURN_RIGHT


class RandomAgent:
    """Uniformly random motion; stops with a small probability each step."""

    name = "random"
    privileged = False
    uses_survey = False

    def __init__(self, stop_prob: float = 0.01):
        self.stop_prob = stop_prob

    def reset(self, start: EpisodeStart) -> None:
        self.rng = start.rng

    def act(self, observation: dict) -> int:
        if self.rng.random() < self.stop_prob:
            return STOP
        return int(self.rng.choice((MOVE_FORWARD, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT)))


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi
