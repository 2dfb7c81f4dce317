"""How many intra-op threads a policy's rollout uses on the CPU.

A policy without cameras steps through matrix products of a few hundred columns at batch
size one: too small to split between threads. With torch's default of one thread per
core, each product waits for its slowest thread, and when another job holds a core that
thread is descheduled: beside a training run or another evaluation, two threads act
several times slower than one, and alone they gain nothing (``benchmarks/
policy_latency.py`` times ``lowdim`` on one thread and on ``--threads``). So its rollouts
run on one thread, as ``optimus train`` trains it; ``OMP_NUM_THREADS``, when set, is kept
instead.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

import torch


def rollout_threads_for(device: str, has_cameras: bool) -> int:
    """The intra-op threads for a rollout on ``device`` of a policy with or without cameras."""
    if str(device).startswith("cpu") and not has_cameras and "OMP_NUM_THREADS" not in os.environ:
        return 1
    return torch.get_num_threads()


@contextmanager
def rollout_threads(device: str, has_cameras: bool) -> Iterator[int]:
    """Use :func:`rollout_threads_for` threads inside the block, and restore torch's after."""
    previous = torch.get_num_threads()
    threads = rollout_threads_for(device, has_cameras)
    torch.set_num_threads(threads)
    try:
        yield threads
    finally:
        torch.set_num_threads(previous)
