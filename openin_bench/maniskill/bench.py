"""Step rate of ``OpenINNav-MS-v0`` beside the benchmark's own ``OpenINNav-v0`` (``env.bench.bench_env``).

    python -m openin_bench.maniskill.bench --suite smoke-v0 --steps 100

Both envs run the suite's first episode at its camera resolution, alternating a forward and a
turning action, after a warm-up (the first frame compiles shaders). A ManiSkill step is one
20 Hz control step (``sim_freq`` 100: five physics substeps) that renders the nav camera
(``obs_mode="rgb"``); a benchmark step is one discrete action (0.25 m or 30 deg), which a
ManiSkill policy at top speed needs ``STEPS_PER_MOVE`` steps for.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

from ..env.bench import bench_env
from ..env.suite import load_suite
from .nav_env import STEPS_PER_MOVE

WARMUP = 5


def bench_maniskill(suite: str, steps: int, obs_mode: str = "rgb") -> dict:
    """Control steps per second of ``OpenINNav-MS-v0`` on the suite's first episode."""
    env = gym.make("OpenINNav-MS-v0", suite=suite, obs_mode=obs_mode, render_backend="cpu", max_steps_per_goal=10**6)
    u = env.unwrapped
    env.reset(seed=0)
    actions = (u.make_action(forward=0.5), u.make_action(turn=0.5))
    for i in range(WARMUP):
        env.step(actions[i % 2])
    t0 = time.perf_counter()
    for i in range(steps):
        env.step(actions[i % 2])
    elapsed = time.perf_counter() - t0
    env.close()
    return {"steps": steps, "steps_per_s": steps / elapsed, "moves_per_s": steps / elapsed / STEPS_PER_MOVE}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="smoke-v0")
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args(argv)
    camera = load_suite(args.suite).camera
    ms = bench_maniskill(args.suite, args.steps)
    bench = bench_env(args.suite, camera.width, camera.height, args.steps)
    print(f"{'env':<18}{'steps/s':>9}{'moves/s':>9}   ({args.suite}, {camera.width}x{camera.height})")
    print(f"{'OpenINNav-v0':<18}{bench['env_steps_per_s']:>9.1f}{bench['env_steps_per_s']:>9.1f}   one step = one move")
    print(
        f"{'OpenINNav-MS-v0':<18}{ms['steps_per_s']:>9.1f}{ms['moves_per_s']:>9.1f}   "
        f"one step = 1/20 s of control, {STEPS_PER_MOVE} per move"
    )


if __name__ == "__main__":
    main()
