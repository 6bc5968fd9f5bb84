"""Agents' pictures of their state in a run: one PNG per goal, for the first episodes of each scene.

An agent with ``state_picture(observation)`` (``agents.pictures``) is asked, when a goal ends,
for the picture of its state after its last action (before it sees the next goal). The worker
encodes it as PNG and returns the bytes with the job's result; the parent writes them
atomically to ``<run dir>/pictures/<agent label>/<episode id, / as _>/<goal index>.png`` before
the job's line is appended, so a resumed run keeps the pictures of finished jobs and rewrites
those of a job it reruns. Pictures never touch the record: drawing only reads the agent, and a
picture that fails to draw is left out (the run reports it as a warning).

Budget: ``DEFAULT_PER_SCENE`` = 1 episode per scene and agent, about 15-40 KB a picture (a 128-colour
palette PNG; openin's CRSG at 480 px: 13 KB); a paper-v0 run (4 scenes, ~4.5 goals, 11 agents with
pictures) writes ~200 pictures, a few MB, well under 10 MB.
"""

from __future__ import annotations

import io
import re
import traceback
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from ..fsutil import write_atomic

PICTURES = "pictures"
DEFAULT_PER_SCENE = 1


def _safe(name: str) -> str:
    return re.sub(r"[^\w.+-]", "_", name)


def picture_dir(run_dir: Path, agent_label: str, episode_id: str) -> Path:
    return Path(run_dir) / PICTURES / _safe(agent_label) / _safe(episode_id.replace("/", "_"))


def picture_path(run_dir: Path, agent_label: str, episode_id: str, goal_index: int) -> Path:
    return picture_dir(run_dir, agent_label, episode_id) / f"{int(goal_index)}.png"


def saved_pictures(run_dir: Path, agent_label: str, episode_id: str) -> dict[int, Path]:
    """goal index -> PNG path of the pictures a run saved for one agent and episode."""
    d = picture_dir(run_dir, agent_label, episode_id)
    if not d.is_dir():
        return {}
    return dict(sorted((int(p.stem), p) for p in d.glob("*.png") if p.stem.isdigit()))


def pictured_episodes(episodes: Iterable, per_scene: int) -> set[str]:
    """Ids of the first ``per_scene`` episodes (by id) of each scene."""
    by_scene: dict[str, list[str]] = {}
    for e in episodes:
        by_scene.setdefault(e.scene_id, []).append(e.id)
    return {i for ids in by_scene.values() for i in sorted(ids)[: max(0, per_scene)]}


def encode_png(image: np.ndarray) -> bytes:
    """An RGB uint8 image as PNG, reduced to a 128-colour palette (plots stay crisp, files small)."""
    from PIL import Image

    image = np.ascontiguousarray(np.asarray(image)[..., :3], dtype=np.uint8)
    buf = io.BytesIO()
    Image.fromarray(image).quantize(128, method=Image.Quantize.FASTOCTREE).save(buf, format="PNG", optimize=True)
    return buf.getvalue()


class GoalPictures:
    """An ``on_step`` callback for ``run_episode``: at each goal's end, the agent's picture of its
    state after acting on the previous observation, as PNG bytes in ``pngs`` (goal index -> bytes).
    ``error``: the last line of the first failure to draw, if any."""

    def __init__(self, agent):
        self.picture = agent.state_picture
        self.pngs: dict[int, bytes] = {}
        self.error: str | None = None
        self._acted_on: dict | None = None

    def __call__(self, env, observation: dict, info: dict) -> None:
        if info.get("goal_ended") and self._acted_on is not None:
            try:
                image = self.picture(self._acted_on)
                if image is not None:
                    self.pngs[int(info["goal_index"])] = encode_png(image)
            except Exception:
                if self.error is None:
                    self.error = traceback.format_exc().strip().splitlines()[-1]
        self._acted_on = observation


def save_pictures(run_dir: Path, agent_label: str, episode_id: str, pngs: Mapping[int, bytes]) -> list[Path]:
    """Write each goal's PNG atomically; returns the paths."""
    paths = []
    for index, data in sorted(pngs.items()):
        path = picture_path(run_dir, agent_label, episode_id, int(index))
        write_atomic(path, data)
        paths.append(path)
    return paths
