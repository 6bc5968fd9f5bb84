"""Results as pandas: ``load(run_dir)`` is a run directory as a DataFrame with one row per goal.

Columns (``runner.results.FRAME_COLUMNS``): suite, suite_version, agent (the label), agent_hash (its
config hash), privileged, scene, episode, goal (1-based), kind, modality, success, spl, path_length,
shortest_length (the geodesic ``l`` of SPL), steps, failure (None on success), package_version,
git_sha. The leaderboard is computed from this frame (``runner.leaderboard.leaderboard_rows``).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .runner.results import FRAME_COLUMNS, goal_frame, load_run

__all__ = ["FRAME_COLUMNS", "load"]


def load(run_dir: str | Path) -> pd.DataFrame:
    """Every goal of the final view of ``run_dir`` (its ``episodes.jsonl``), one row each."""
    return goal_frame(load_run(Path(run_dir)))
