"""The reward for learners: Habitat's ObjectNav reward, from facts the env already keeps.

Per step: ``slack_reward`` + the decrease of the geodesic distance to the goal region
(``distance_to_goal``, metres) + ``success_reward`` on a ``stop`` inside the region. That is
habitat-lab's ``RLTaskEnv.get_reward`` (``habitat-lab/habitat/core/environments.py``: slack +
the reward measure + the success bonus) with ObjectNav's reward measure
``distance_to_goal_reward`` (``habitat-lab/habitat/config/habitat/task/objectnav.yaml``; the
measure ``DistanceToGoalReward`` in ``habitat-lab/habitat/tasks/nav/nav.py`` is the decrease of
``distance_to_goal``) and the constants of ``TaskConfig`` in
``habitat-lab/habitat/config/default_structured_configs.py`` (success_reward 2.5,
slack_reward -0.01), which the ObjectNav configs keep. A goal's distance is measured to its own
region only, so the jump to the next goal's region is no reward.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ObjectNavReward:
    success_reward: float = 2.5
    slack_reward: float = -0.01

    def __call__(self, distance_before: float, distance_after: float, success: bool) -> float:
        return self.slack_reward + (distance_before - distance_after) + (self.success_reward if success else 0.0)
