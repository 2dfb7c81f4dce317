"""robomimic-compatible HDF5 (``data/demo_i/{actions, states, obs/...}``), written with h5py.

Layout, as robomimic and MimicGen read it: ``data`` carries ``total`` and ``env_args`` (a
JSON string with ``env_name``, ``type`` and ``env_kwargs``); each ``data/demo_i`` carries
``num_samples`` and holds ``actions``, ``states`` (the full simulator state, for resets),
``rewards``, ``dones``, ``obs/<key>`` and ``next_obs/<key>`` (the observation after each
action, which robomimic's ``SequenceDataset`` loads by default); ``mask/train`` and
``mask/valid`` list demo names.
``executed_actions`` (ours) holds what the env was stepped with: ``actions`` are the
expert's labels, and the two differ when data generation injects action noise.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

# robomimic's type id for non-robosuite environments.
ENV_TYPE_GYM = 2


@dataclass
class DemoArrays:
    actions: np.ndarray
    executed_actions: np.ndarray
    states: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    obs: dict[str, np.ndarray] = field(default_factory=dict)
    next_obs: dict[str, np.ndarray] = field(default_factory=dict)
    attrs: dict[str, object] = field(default_factory=dict)


def write_demo(group: h5py.Group, demo: DemoArrays) -> None:
    group.attrs["num_samples"] = len(demo.actions)
    for key, value in demo.attrs.items():
        group.attrs[key] = value
    group.create_dataset("actions", data=demo.actions)
    group.create_dataset("executed_actions", data=demo.executed_actions)
    group.create_dataset("states", data=demo.states)
    group.create_dataset("rewards", data=demo.rewards)
    group.create_dataset("dones", data=demo.dones)
    for name, arrays in (("obs", demo.obs), ("next_obs", demo.next_obs)):
        observations = group.create_group(name)
        for key, value in arrays.items():
            compressed = value.dtype == np.uint8
            options = {"compression": "gzip", "compression_opts": 4} if compressed else {}
            observations.create_dataset(key, data=value, **options)


def merge_demo_files(
    parts: list[Path],
    output: Path,
    env_name: str,
    env_kwargs: dict,
    validation: set[int],
) -> int:
    """Concatenate per-shard files (each with ``data/demo_k``) into one robomimic file.

    Demos are renumbered ``demo_0 .. demo_{n-1}`` in shard order; ``validation`` holds the
    new indices that go in ``mask/valid``.
    """
    total_samples = 0
    names: list[str] = []
    with h5py.File(output, "w") as out:
        data = out.create_group("data")
        for part in parts:
            with h5py.File(part, "r") as source:
                for name in sorted(source["data"], key=lambda n: int(n.split("_")[1])):
                    new_name = f"demo_{len(names)}"
                    source.copy(source["data"][name], data, name=new_name)
                    total_samples += int(data[new_name].attrs["num_samples"])
                    names.append(new_name)
        data.attrs["total"] = total_samples
        data.attrs["env_args"] = json.dumps(
            {"env_name": env_name, "type": ENV_TYPE_GYM, "env_kwargs": env_kwargs}
        )
        mask = out.create_group("mask")
        valid = [n for i, n in enumerate(names) if i in validation]
        train = [n for i, n in enumerate(names) if i not in validation]
        mask.create_dataset("train", data=np.array(train, dtype="S"))
        mask.create_dataset("valid", data=np.array(valid, dtype="S"))
    return len(names)
