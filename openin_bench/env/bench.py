"""``bench env``: env steps per second against bare rendering frames per second, one run.

Both loops drive the same renderer over the same poses, alternating in blocks so machine
noise hits both alike. The ratio (env / bare) says how much the env adds to rendering.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from ..vocab import MOVE_FORWARD, TURN_LEFT, TURN_STEP_RAD
from .nav_env import OpenINNavEnv
from .suite import load_suite

BLOCK = 20
FLOOR_FRAMES = 5  # frames of ``bare_frame_s``, after every job: ~0.1 s at 320x240 here, ~1 % of a paper-v0 job


def bare_frame_s(env: OpenINNavEnv, frames: int = FLOOR_FRAMES) -> float:
    """Mean seconds of one bare frame (``renderer.render``, as ``bench_env``'s bare loop) of the env's
    current world, at the start and end poses of its last episode's goals turned 30 degrees each frame."""
    poses = [p for r in env.records for p in (r.start, r.end)] or [env.pose]
    renderer = env.w.renderer
    t0 = time.perf_counter()
    for i in range(frames):
        p = poses[i % len(poses)]
        renderer.render(replace(p, yaw=(p.yaw + i * TURN_STEP_RAD) % (2 * math.pi)))
    return (time.perf_counter() - t0) / frames


def bench_env(suite: str, width: int, height: int, steps: int) -> dict:
    config = load_suite(suite)
    camera = config.camera.model_copy(update={"width": width, "height": height})
    env = OpenINNavEnv(config.model_copy(update={"camera": camera, "max_steps_per_goal": 10**6}))
    episode = next(iter(env.episodes.values()))
    env.reset(seed=0, options={"episode": episode})
    renderer = env.w.renderer
    for _ in range(5):  # warm up (shader compile happens on the first frame)
        env.step(TURN_LEFT)
    env_time = bare_time = 0.0
    done = 0
    action = 0
    while done < steps:
        poses = []
        t0 = time.perf_counter()
        for _ in range(BLOCK):
            action = MOVE_FORWARD if action == TURN_LEFT else TURN_LEFT
            env.step(action)
            poses.append(env.pose)
        t1 = time.perf_counter()
        for pose in poses:
            renderer.render(pose)
        t2 = time.perf_counter()
        env_time += t1 - t0
        bare_time += t2 - t1
        done += BLOCK
    env.close()
    return {
        "suite": suite,
        "resolution": f"{width}x{height}",
        "steps": done,
        "env_steps_per_s": done / env_time,
        "render_fps": done / bare_time,
        "ratio": (done / env_time) / (done / bare_time),
    }
