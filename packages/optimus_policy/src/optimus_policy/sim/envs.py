"""The env a dataset was generated in, its episode limit, and episode videos."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import gymnasium as gym

import optimus_envs
from optimus_envs.video import write_mp4
from optimus_policy.episodes import EpisodeResult


def make_env(env_id: str, kwargs: dict, render: bool = False) -> gym.Env:
    """The Optimus env ``env_id`` with ``kwargs`` (a dataset's), rendering frames if asked."""
    return optimus_envs.make(env_id, **kwargs, render_mode="rgb_array" if render else None)


def episode_limit(env_id: str) -> int:
    """The registered episode limit of ``env_id``: a changed limit changes every score."""
    return gym.spec(env_id).max_episode_steps


def write_videos(results: Iterable[EpisodeResult], directory: Path, name: str) -> list[str]:
    """Write each result's frames as ``NAME_episodeE_seedS_{success,failure}.mp4`` in
    ``directory`` and free them; returns the paths written."""
    paths = []
    for result in results:
        if result.frames:
            outcome = "success" if result.success else "failure"
            path = (
                directory / f"{name}_episode{result.episode_index}_seed{result.seed}_{outcome}.mp4"
            )
            paths.append(str(write_mp4(result.frames, path)))
            result.frames.clear()
    return paths
