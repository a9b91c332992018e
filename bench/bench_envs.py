"""Steps per second of each family's TaskEnv against the raw Gymnasium / Meta-World environment, same run.

The two are measured in alternation (raw, task env, raw, ...) with the same pre-sampled random actions and
the median of the repeats is kept, so load from other processes hits both alike; the ratio is what counts.

    .venv/bin/python bench/bench_envs.py                 # all families, 5 x 2000 steps each
    .venv/bin/python bench/bench_envs.py --steps 500 --repeats 3 --families halfcheetah_vel
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from collections.abc import Callable

import gymnasium
import metaworld  # noqa: F401  (importing it registers the Meta-World/* Gymnasium ids)
import numpy as np
from tqdm import tqdm

from pacman_ros.sim.env import make_env
from pacman_ros.tasks.registry import family_names, get_family

# What a user of each simulator would build without this project.
RAW: dict[str, Callable[[str], gymnasium.Env]] = {
    "halfcheetah_vel": lambda task_id: gymnasium.make("HalfCheetah-v5", max_episode_steps=200),
    "humanoid_dir": lambda task_id: gymnasium.make("Humanoid-v5", max_episode_steps=200),
    "metaworld_mt50": lambda task_id: gymnasium.make("Meta-World/MT1", env_name=task_id, seed=0),
    "metaworld_mt50_phi3": lambda task_id: gymnasium.make("Meta-World/MT1", env_name=task_id, seed=0),
}


def steps_per_second(env: gymnasium.Env, actions: np.ndarray) -> float:
    """Random-action steps per second, resets included (as in training)."""
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def timed(build: Callable[[], gymnasium.Env]) -> tuple[gymnasium.Env, float]:
    start = time.perf_counter()
    env = build()
    return env, time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="TaskEnv vs raw environment throughput")
    parser.add_argument(
        "--families",
        nargs="+",
        default=["halfcheetah_vel", "humanoid_dir", "metaworld_mt50"],
        help=f"families to measure, from: {', '.join(family_names())}",
    )
    parser.add_argument("--steps", type=int, default=2000, help="steps per measurement")
    parser.add_argument("--repeats", type=int, default=5, help="alternating measurements of each env (median kept)")
    args = parser.parse_args(argv)
    unknown = [f for f in args.families if f not in RAW]
    if unknown:
        parser.error(f"unknown families {unknown}; expected from: {', '.join(sorted(RAW))}")
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be at least 1")

    warnings.simplefilter("ignore")  # Meta-World and the env checker's notices would interleave with the table
    rows = []
    for name in args.families:
        family = get_family(name)
        task = family.tasks("train")[0]
        raw, raw_build = timed(lambda: RAW[name](task.task_id))
        wrapped, task_build = timed(lambda: make_env(family, task, seed=0))
        actions = (
            np.random.default_rng(0)
            .uniform(
                wrapped.action_space.low, wrapped.action_space.high, size=(args.steps, *wrapped.action_space.shape)
            )
            .astype(wrapped.action_space.dtype)
        )
        raw_rates, task_rates = [], []
        for _ in tqdm(range(args.repeats), desc=name, file=sys.stderr, leave=False):
            raw_rates.append(steps_per_second(raw, actions))
            task_rates.append(steps_per_second(wrapped, actions))
        other = family.tasks("train")[1]
        start = time.perf_counter()
        needs_reset = wrapped.set_task(other)
        switch = time.perf_counter() - start
        rows.append(
            (
                name,
                task.task_id,
                statistics.median(raw_rates),
                statistics.median(task_rates),
                raw_build,
                task_build,
                switch,
                needs_reset,
            )
        )
        raw.close()
        wrapped.close()

    print(
        f"{'family':20s} {'task':16s} {'raw steps/s':>12s} {'TaskEnv steps/s':>16s} {'ratio':>6s} "
        f"{'raw build s':>11s} {'make_env s':>10s} {'set_task ms':>11s} reset"
    )
    for name, task_id, raw_rate, task_rate, raw_build, task_build, switch, needs_reset in rows:
        print(
            f"{name:20s} {task_id:16s} {raw_rate:12.0f} {task_rate:16.0f} {task_rate / raw_rate:6.2f} "
            f"{raw_build:11.3f} {task_build:10.3f} {switch * 1e3:11.2f} {needs_reset}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
