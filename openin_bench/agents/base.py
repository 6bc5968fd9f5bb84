"""The agent protocol and what an agent is told at the start of an episode.

Agents see observations only (DESIGN.md section 8). A privileged reference agent declares
``privileged = True`` and is then handed a ``PrivilegedView`` of the ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..types import CameraConfig


@dataclass(frozen=True)
class EpisodeStart:
    """Facts an agent may know before its first step (no scene contents).

    ``episode_token`` names the episode opaquely: stable within a worker process, it says
    nothing of the suite's episode id (records keep that), so no shipped file can be looked up.
    """

    episode_token: str
    num_goals: int
    camera: CameraConfig
    max_steps_per_goal: int
    success_distance: float
    rng: np.random.Generator
    privileged: Any = None  # a PrivilegedView for privileged agents, else None


@runtime_checkable
class Agent(Protocol):
    """``reset`` at each episode, then ``act`` per step (an action index of ``vocab.ACTIONS``).

    ``privileged`` agents get the ground truth in ``EpisodeStart.privileged``; ``uses_survey``
    agents are ``SurveyAgent``s. ``env.check.check_agent`` checks an agent against this.
    """

    name: str
    privileged: bool
    uses_survey: bool

    def reset(self, start: EpisodeStart) -> None: ...

    def act(self, observation: dict) -> int: ...


@runtime_checkable
class SurveyAgent(Agent, Protocol):
    """An agent with ``uses_survey = True``: ``prepare(survey)`` after ``reset``, with the scene's
    pre-collected tour (frames with poses and detections, the floor plan)."""

    def prepare(self, survey) -> None: ...
