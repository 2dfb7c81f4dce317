"""How clean a generated dataset's demos are, measured from what the dataset stores.

Action noise buys corrective labels, but it also makes the expert stray off its plan,
replan, and sometimes let go of an object and grasp it again; on Stack, demos with half
the noise trained markedly more reliable policies. ``datagen_summary.json`` counts some of
this while generating. This module measures it afterwards from the dataset alone (its
``gen/*`` episode columns and its ``action`` and ``executed_action`` columns), so that any
two Optimus datasets compare side by side, including ones made before the summary counted
it. It reads parquet directly: the video, if any, is never decoded.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from optimus_envs import GripperChanges
from optimus_envs.dataset_schema import (
    ACTION_KEY,
    EPISODE_COLUMNS,
    EXECUTED_ACTION_KEY,
    VALIDATION_SPLIT,
)
from optimus_tamp.datagen.config import DATASET_SETTINGS_NAME
from optimus_tamp.errors import DatasetNotFoundError, InvalidInputError

# The episode columns optimus-datagen adds; a dataset without them was made elsewhere.
_EPISODE_COLUMNS = (
    "episode_index",
    "length",
    EPISODE_COLUMNS.split,
    EPISODE_COLUMNS.env_id,
    EPISODE_COLUMNS.replans,
)


@dataclass(frozen=True)
class DemoQuality:
    """One dataset's demos, summarised. Lengths are in control steps."""

    root: str
    env_id: str
    episodes: int
    validation_episodes: int
    # The recorded settings (datagen_config.json); None for datasets made before they were.
    settings: dict[str, Any] | None
    length_mean: float
    length_p90: float
    path_length_mean_m: float
    path_length_max_m: float
    plan_time_median_s: float
    replanned: int
    # Gripper changes (flips of the last action dim's sign) per demo: how many demos made
    # each count, and how many made more than the fewest in the dataset. A clean demo
    # makes two per grasp, so on a dataset with any clean demo those are the re-grasps.
    gripper_changes: dict[int, int]
    gripper_changes_mean: float
    extra_gripper_changes: int
    # The spread of the executed arm actions about their labels, in normalised units:
    # the action noise that was actually applied, over every arm dim and, for
    # ee_delta_pose actions (3 translation, 3 rotation, gripper), on each part. None
    # without an executed_action column (or, for the parts, with joint actions).
    executed_deviation_arm: float | None
    executed_deviation_translation: float | None
    executed_deviation_rotation: float | None

    @property
    def fewest_gripper_changes(self) -> int:
        return min(self.gripper_changes)


def measure_demo_quality(root: Path) -> DemoQuality:
    """Summarise the demos of the Optimus dataset at ``root``."""
    import pandas as pd

    root = Path(root)
    episode_files = sorted((root / "meta" / "episodes").rglob("*.parquet"))
    data_files = sorted((root / "data").rglob("*.parquet"))
    if not (root / "meta" / "info.json").is_file() or not episode_files or not data_files:
        raise DatasetNotFoundError(
            f"{root} is not a LeRobot v3 dataset (it needs meta/info.json, meta/episodes/ and "
            "data/ parquet files); pass the root that optimus-datagen --out wrote."
        )
    episodes = pd.concat([pd.read_parquet(p) for p in episode_files], ignore_index=True)
    missing = [c for c in _EPISODE_COLUMNS if c not in episodes.columns]
    if missing:
        raise InvalidInputError(
            f"{root} lacks the episode columns {missing}: it was not made by optimus-datagen, "
            "whose gen/* columns this report reads."
        )
    episodes = episodes.sort_values("episode_index", ignore_index=True)
    index, actions, executed = _frames(data_files)
    changes = _gripper_changes(index, actions, episodes["episode_index"].to_numpy())
    values, counts = np.unique(changes, return_counts=True)
    histogram = {int(k): int(v) for k, v in zip(values, counts, strict=True)}
    settings_path = root / DATASET_SETTINGS_NAME
    deviation = None if executed is None else executed[:, :-1] - actions[:, :-1]
    task_space = deviation is not None and deviation.shape[1] == 6
    return DemoQuality(
        root=str(root),
        env_id=str(episodes[EPISODE_COLUMNS.env_id].iloc[0]),
        episodes=len(episodes),
        validation_episodes=int((episodes[EPISODE_COLUMNS.split] == VALIDATION_SPLIT).sum()),
        settings=json.loads(settings_path.read_text()) if settings_path.is_file() else None,
        length_mean=float(episodes["length"].mean()),
        length_p90=float(np.percentile(episodes["length"], 90)),
        path_length_mean_m=_column(episodes, EPISODE_COLUMNS.path_length_m, np.mean),
        path_length_max_m=_column(episodes, EPISODE_COLUMNS.path_length_m, np.max),
        plan_time_median_s=_column(episodes, EPISODE_COLUMNS.plan_time_s, np.median),
        replanned=int((episodes[EPISODE_COLUMNS.replans] > 0).sum()),
        gripper_changes=histogram,
        gripper_changes_mean=float(np.mean(changes)),
        extra_gripper_changes=int(np.count_nonzero(changes > changes.min())),
        executed_deviation_arm=None if deviation is None else float(np.std(deviation)),
        executed_deviation_translation=float(np.std(deviation[:, :3])) if task_space else None,
        executed_deviation_rotation=float(np.std(deviation[:, 3:])) if task_space else None,
    )


def _frames(files: list[Path]) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Every frame's episode index, action and (where stored) executed action."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pq.read_schema(files[0])
    names = ["episode_index", ACTION_KEY]
    names += [EXECUTED_ACTION_KEY] if EXECUTED_ACTION_KEY in schema.names else []
    table = pa.concat_tables(pq.read_table(p, columns=names) for p in files)

    def matrix(name: str) -> np.ndarray:
        column = table.column(name).combine_chunks()
        return column.flatten().to_numpy().reshape(len(column), -1)

    executed = matrix(EXECUTED_ACTION_KEY) if EXECUTED_ACTION_KEY in names else None
    return table.column("episode_index").to_numpy(), matrix(ACTION_KEY), executed


def _gripper_changes(index: np.ndarray, actions: np.ndarray, episodes: np.ndarray) -> np.ndarray:
    """Changes of the commanded gripper within each episode (never across two), counted
    from the open gripper every episode starts with."""
    if not np.array_equal(np.unique(index), np.sort(episodes)):
        raise InvalidInputError(
            "The dataset's frames and its episode metadata list different episodes: the "
            "dataset is corrupt or partly written; regenerate it."
        )
    order = np.argsort(index, kind="stable")
    index, actions = index[order], actions[order]
    starts = np.flatnonzero(np.diff(index)) + 1
    counts = {
        int(i[0]): GripperChanges.of(a)
        for i, a in zip(np.split(index, starts), np.split(actions, starts), strict=True)
    }
    return np.array([counts[int(e)] for e in episodes])


def _column(episodes, name: str, reduce) -> float:
    return float(reduce(episodes[name])) if name in episodes.columns else float("nan")
