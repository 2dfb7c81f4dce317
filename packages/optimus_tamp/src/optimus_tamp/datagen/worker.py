"""What one data-generation process does: plan shards and render shards.

Each worker process keeps one state-only env with the TAMP expert and one camera env for
its whole life (importing LeRobot and torch costs seconds), so the per-process runtime is
held in ``_RUNTIME``; it is process-local and set once by :func:`initialise`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import optimus_envs  # noqa: F401  (registers the ids)
from optimus_envs.dataset_schema import ROBOT_TYPE, dataset_features, frame_dict, image_key
from optimus_tamp.datagen.atomic import atomic_directory
from optimus_tamp.datagen.config import DatagenConfig
from optimus_tamp.datagen.episode import EpisodeRecord, replay_episode, run_expert_episode
from optimus_tamp.datagen.hdf5 import DemoArrays, write_demo
from optimus_tamp.datagen.records import save_records
from optimus_tamp.execution.expert import TampExpert
from optimus_tamp.planner.config import SolverConfig

FPS = 20


@dataclass
class Runtime:
    config: DatagenConfig
    expert: TampExpert
    render_env: gym.Env


_RUNTIME: Runtime | None = None


def initialise(config: DatagenConfig) -> None:
    global _RUNTIME
    # The AV1 encoder logs its settings for every file it writes; keep errors only.
    os.environ.setdefault("SVT_LOG", "1")
    expert = TampExpert(
        gym.make(config.env_id, **config.env_kwargs("state")),
        SolverConfig(budget_s=config.plan_budget_s),
        stall_steps=config.stall_steps,
    )
    render_env = gym.make(config.env_id, **config.env_kwargs(config.dataset_obs_type))
    _RUNTIME = Runtime(config, expert, render_env)


def _runtime() -> Runtime:
    if _RUNTIME is None:
        raise RuntimeError("The data-generation worker was not initialised.")
    return _RUNTIME


def plan_shard(seeds: list[int], directory: Path) -> list[dict]:
    """Run the expert on ``seeds`` and commit their records as one plan shard."""
    runtime = _runtime()
    noise = runtime.config.noise
    records = [run_expert_episode(runtime.expert, seed, noise) for seed in seeds]
    with atomic_directory(directory) as temporary:
        save_records(records, temporary)
    return [summarise(r, runtime.config) for r in records]


def summarise(record: EpisodeRecord, config: DatagenConfig) -> dict:
    return {
        "seed": record.seed,
        "success": record.success,
        "failure": record.failure,
        "failure_reason": record.failure_reason,
        "in_workspace": record.in_workspace(config.workspace),
        "path_length": record.path_length,
        "plan_time_s": record.plan_time_s,
        "length": record.length,
        "wall_time_s": record.wall_time_s,
    }


def render_shard(shard: int, records: list[EpisodeRecord], directory: Path) -> list[int]:
    """Replay ``records`` with cameras into a finalised LeRobot shard (and HDF5 part)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    runtime = _runtime()
    env = runtime.render_env
    task = env.unwrapped.task.instruction
    cameras = env.unwrapped.camera_names if runtime.config.camera_names != () else ()
    with atomic_directory(directory) as temporary:
        dataset = LeRobotDataset.create(
            repo_id=f"{runtime.config.dataset_repo_id}-shard{shard:05d}",
            fps=FPS,
            features=dataset_features(env),
            root=temporary / "dataset",
            robot_type=ROBOT_TYPE,
            use_videos=True,
        )
        demos = []
        for record in records:
            frames = list(replay_episode(env, record))
            try:
                for frame in frames:
                    dataset.add_frame(
                        frame_dict(
                            frame.observation,
                            frame.action,
                            frame.executed_action,
                            frame.sim_state,
                            task,
                        )
                    )
                # Spawned workers cannot use LeRobot's parallel encoder (it forks children).
                dataset.save_episode(parallel_encoding=False)
            except BaseException:
                dataset.clear_episode_buffer()
                raise
            if runtime.config.write_hdf5:
                demos.append(_demo_arrays(frames, cameras, record))
        dataset.finalize()
        if runtime.config.write_hdf5:
            import h5py

            with h5py.File(temporary / "demos.hdf5", "w") as handle:
                data = handle.create_group("data")
                for index, demo in enumerate(demos):
                    write_demo(data.create_group(f"demo_{index}"), demo)
        (temporary / "manifest.json").write_text(json.dumps({"seeds": [r.seed for r in records]}))
    return [r.seed for r in records]


def _demo_arrays(frames, cameras: tuple[str, ...], record: EpisodeRecord) -> DemoArrays:
    count = len(frames)
    rewards = np.full(count, -1.0)
    rewards[-1] = 0.0 if record.success else -1.0
    dones = np.zeros(count, dtype=np.int64)
    dones[-1] = 1

    def stacked(observations: list[dict]) -> dict[str, np.ndarray]:
        arrays = {f"{c}_image": np.stack([o["pixels"][c] for o in observations]) for c in cameras}
        arrays["agent_pos"] = np.stack([o["agent_pos"] for o in observations])
        arrays["environment_state"] = np.stack([o["environment_state"] for o in observations])
        return arrays

    obs = stacked([f.observation for f in frames])
    next_obs = stacked([f.next_observation for f in frames])
    return DemoArrays(
        actions=np.stack([f.action for f in frames]),
        executed_actions=np.stack([f.executed_action for f in frames]),
        states=np.stack([f.sim_state for f in frames]),
        rewards=rewards,
        dones=dones,
        obs=obs,
        next_obs=next_obs,
        attrs={"seed": record.seed, "image_keys": json.dumps([image_key(c) for c in cameras])},
    )
