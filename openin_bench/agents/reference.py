"""Reference agents: ``oracle`` (privileged shortest paths) and ``random`` (lower bound)."""

from __future__ import annotations

import math

import numpy as np

from .base import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT, TURN_STEP_RAD, EpisodeStart

HEADINGS = 12  # multiples of the 30 deg turn


class OracleAgent:
    """Privileged: descends the ground-truth geodesic field of the current goal, then stops.

    Each step it picks, among the 12 reachable headings, the one whose 0.25 m move lowers the
    distance field most, turns toward it (turns cost steps, not path length) and moves.
    """

    name = "oracle"
    privileged = True
    uses_survey = False

    def reset(self, start: EpisodeStart) -> None:
        if start.privileged is None:
            raise ValueError("the oracle agent needs the env's privileged view")
        self.view = start.privileged

    def act(self, observation: dict) -> int:
        pose = self.view.pose()
        if self.view.inside_goal_region():
            return STOP
        best = self.view.best_heading()
        diff = _wrap(best - pose.yaw)
        if abs(diff) < TURN_STEP_RAD / 2:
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


def heading_angles() -> np.ndarray:
    return np.arange(HEADINGS) * TURN_STEP_RAD
